//! The a-priori occupancy map the robot is given, and the safety checks that remove actions
//! before planning: the rover's footprint (a disc of its radius plus a localisation margin) swept
//! along a motion must meet no occupied cell and no rock flagged valuable. Swept footprints are
//! capsules tested against the occupied cells' squares with parry2d.

use parry2d::math::{Pose, Vector};
use parry2d::query::intersection_test;
use parry2d::shape::{Ball, Capsule, Cuboid, Shape};

/// Why an occupancy map is rejected.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum OccupancyError {
    /// Sizes or resolution that cannot describe a map.
    #[error("occupancy map: {0}")]
    Shape(String),
}

/// A grid of occupied and free cells in the world frame.
#[derive(Debug, Clone, PartialEq)]
pub struct OccupancyGrid {
    resolution_m: f64,
    origin_x_m: f64,
    origin_y_m: f64,
    width: usize,
    height: usize,
    occupied: Vec<bool>,
}

impl OccupancyGrid {
    /// A map of `width x height` cells of `resolution_m`, cell `(0, 0)` with its lower-left corner
    /// at the origin, `occupied` row-major from the bottom row.
    pub fn new(
        resolution_m: f64,
        origin_m: (f64, f64),
        width: usize,
        height: usize,
        occupied: Vec<bool>,
    ) -> Result<Self, OccupancyError> {
        if !(resolution_m.is_finite() && resolution_m > 0.0) {
            return Err(OccupancyError::Shape(format!(
                "resolution {resolution_m} m must be positive"
            )));
        }
        if width == 0 || height == 0 || occupied.len() != width * height {
            return Err(OccupancyError::Shape(format!(
                "{} cells given for a {width} x {height} map",
                occupied.len()
            )));
        }
        if !(origin_m.0.is_finite() && origin_m.1.is_finite()) {
            return Err(OccupancyError::Shape("non-finite origin".to_string()));
        }
        Ok(Self {
            resolution_m,
            origin_x_m: origin_m.0,
            origin_y_m: origin_m.1,
            width,
            height,
            occupied,
        })
    }

    /// Cell size, metres.
    pub fn resolution_m(&self) -> f64 {
        self.resolution_m
    }

    /// Cells along x.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Cells along y.
    pub fn height(&self) -> usize {
        self.height
    }

    /// The world position of the lower-left corner of cell `(0, 0)`.
    pub fn origin_m(&self) -> (f64, f64) {
        (self.origin_x_m, self.origin_y_m)
    }

    /// Whether a cell is occupied; cells off the map count as occupied.
    pub fn occupied(&self, ix: i64, iy: i64) -> bool {
        if ix < 0 || iy < 0 || ix >= self.width as i64 || iy >= self.height as i64 {
            return true;
        }
        self.occupied[iy as usize * self.width + ix as usize]
    }

    /// The cell holding a world point (which may be off the map).
    pub fn cell_of(&self, x_m: f64, y_m: f64) -> (i64, i64) {
        (
            ((x_m - self.origin_x_m) / self.resolution_m).floor() as i64,
            ((y_m - self.origin_y_m) / self.resolution_m).floor() as i64,
        )
    }

    /// Whether the cell holding a world point is occupied.
    pub fn occupied_at(&self, x_m: f64, y_m: f64) -> bool {
        let (ix, iy) = self.cell_of(x_m, y_m);
        self.occupied(ix, iy)
    }

    /// The map with every occupied cell grown by `radius_m`: a cell is occupied when its centre is
    /// within `radius_m` of an occupied cell's square.
    pub fn dilated(&self, radius_m: f64) -> OccupancyGrid {
        let r = radius_m.max(0.0);
        let reach = (r / self.resolution_m).ceil() as i64;
        let mut out = self.occupied.clone();
        for iy in 0..self.height as i64 {
            for ix in 0..self.width as i64 {
                if !self.occupied(ix, iy) {
                    continue;
                }
                for dy in -reach..=reach {
                    for dx in -reach..=reach {
                        let (nx, ny) = (ix + dx, iy + dy);
                        if nx < 0 || ny < 0 || nx >= self.width as i64 || ny >= self.height as i64 {
                            continue;
                        }
                        // Distance from the neighbour's centre to the occupied square.
                        let gap = |d: i64| ((d.abs() as f64) - 0.5).max(0.0) * self.resolution_m;
                        if gap(dx).hypot(gap(dy)) <= r {
                            out[ny as usize * self.width + nx as usize] = true;
                        }
                    }
                }
            }
        }
        OccupancyGrid {
            occupied: out,
            ..self.clone()
        }
    }

    /// True when a disc of `radius_m` swept from `from` to `to` (world metres) touches no occupied
    /// cell and stays on the map.
    pub fn swept_disc_is_free(&self, from: (f64, f64), to: (f64, f64), radius_m: f64) -> bool {
        let (min_x, max_x) = (from.0.min(to.0) - radius_m, from.0.max(to.0) + radius_m);
        let (min_y, max_y) = (from.1.min(to.1) - radius_m, from.1.max(to.1) + radius_m);
        let (x0, y0) = self.cell_of(min_x, min_y);
        let (x1, y1) = self.cell_of(max_x, max_y);
        let sweep = sweep_shape(from, to, radius_m);
        let identity = Pose::IDENTITY;
        let half = (self.resolution_m / 2.0) as f32;
        let cell = Cuboid::new(Vector::new(half, half));
        for iy in y0..=y1 {
            for ix in x0..=x1 {
                if !self.occupied(ix, iy) {
                    continue;
                }
                let cx = self.origin_x_m + (ix as f64 + 0.5) * self.resolution_m;
                let cy = self.origin_y_m + (iy as f64 + 0.5) * self.resolution_m;
                let pose = Pose::from_translation(Vector::new(cx as f32, cy as f32));
                let hit = intersection_test(&identity, sweep.as_ref(), &pose, &cell)
                    .map(|r| r.intersecting)
                    .unwrap_or(true);
                if hit {
                    return false;
                }
            }
        }
        true
    }
}

/// The disc swept along a segment: a capsule (for a rotation in place, around a vanishing
/// segment, which parry2d treats as a ball).
fn sweep_shape(from: (f64, f64), to: (f64, f64), radius_m: f64) -> Box<dyn Shape> {
    let r = radius_m.max(1e-6) as f32;
    let a = Vector::new(from.0 as f32, from.1 as f32);
    let mut b = Vector::new(to.0 as f32, to.1 as f32);
    if (from.0 - to.0).hypot(from.1 - to.1) < 1e-6 {
        b = a + Vector::new(0.0, 1e-6);
    }
    Box::new(Capsule::new(a, b, r))
}

/// A disc the rover must not drive over (a rock flagged valuable), world metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KeepOut {
    /// Centre x.
    pub x_m: f64,
    /// Centre y.
    pub y_m: f64,
    /// Radius.
    pub radius_m: f64,
}

/// What the robot knows a priori about where it may drive.
#[derive(Debug, Clone, PartialEq)]
pub struct SafetyMap {
    /// The occupancy map as given.
    pub grid: OccupancyGrid,
    /// Valuable rocks.
    pub keep_out: Vec<KeepOut>,
    /// Rover radius plus localisation margin, metres.
    pub clearance_m: f64,
}

impl SafetyMap {
    /// The occupancy map dilated by the clearance, as a picture of where the rover's centre may go.
    pub fn dilated(&self) -> OccupancyGrid {
        self.grid.dilated(self.clearance_m)
    }

    /// True when the rover's footprint swept from `from` to `to` meets no obstacle and no
    /// valuable rock.
    pub fn motion_is_safe(&self, from: (f64, f64), to: (f64, f64)) -> bool {
        if !self.grid.swept_disc_is_free(from, to, self.clearance_m) {
            return false;
        }
        let sweep = sweep_shape(from, to, self.clearance_m);
        self.keep_out.iter().all(|k| {
            let pose = Pose::from_translation(Vector::new(k.x_m as f32, k.y_m as f32));
            let ball = Ball::new(k.radius_m.max(1e-6) as f32);
            !intersection_test(&Pose::IDENTITY, sweep.as_ref(), &pose, &ball)
                .map(|r| r.intersecting)
                .unwrap_or(true)
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 4 m x 3 m map at 10 cm with a wall at x in [2.0, 2.1), y in [0, 1.5).
    fn walled() -> OccupancyGrid {
        let (w, h) = (40, 30);
        let mut occ = vec![false; w * h];
        for iy in 0..15 {
            occ[iy * w + 20] = true;
        }
        OccupancyGrid::new(0.1, (0.0, 0.0), w, h, occ).unwrap()
    }

    #[test]
    fn a_sweep_through_the_wall_is_blocked_and_one_past_its_end_is_not() {
        let g = walled();
        assert!(!g.swept_disc_is_free((1.5, 0.5), (2.5, 0.5), 0.1));
        assert!(g.swept_disc_is_free((1.5, 1.8), (2.5, 1.8), 0.1));
        // Grazing: the wall ends at y = 1.5; a disc of 0.25 at y = 1.8 reaches down to 1.55.
        assert!(g.swept_disc_is_free((1.5, 1.8), (2.5, 1.8), 0.25));
        assert!(!g.swept_disc_is_free((1.5, 1.8), (2.5, 1.8), 0.35));
        // Rotating in place next to the wall: a ball.
        assert!(g.swept_disc_is_free((1.8, 0.5), (1.8, 0.5), 0.15));
        assert!(!g.swept_disc_is_free((1.8, 0.5), (1.8, 0.5), 0.25));
        // Leaving the map is not free.
        assert!(!g.swept_disc_is_free((0.2, 0.5), (-0.5, 0.5), 0.1));
    }

    #[test]
    fn dilation_grows_obstacles_by_the_radius() {
        let g = walled().dilated(0.3);
        assert!(g.occupied_at(1.75, 0.5));
        assert!(!g.occupied_at(1.65, 0.5));
        assert!(g.occupied_at(2.35, 0.5));
        assert!(!g.occupied_at(2.5, 0.5));
        assert!(g.occupied_at(2.05, 1.75) && !g.occupied_at(2.05, 1.85));
    }

    #[test]
    fn valuable_rocks_are_kept_out() {
        let map = SafetyMap {
            grid: walled(),
            keep_out: vec![KeepOut {
                x_m: 1.0,
                y_m: 1.0,
                radius_m: 0.05,
            }],
            clearance_m: 0.2,
        };
        assert!(!map.motion_is_safe((0.5, 1.0), (1.5, 1.0)));
        assert!(map.motion_is_safe((0.5, 1.4), (1.5, 1.4)));
        assert!(!map.motion_is_safe((0.5, 1.24), (1.5, 1.24)));
    }

    #[test]
    fn bad_maps_are_rejected() {
        assert!(OccupancyGrid::new(0.0, (0.0, 0.0), 2, 2, vec![false; 4]).is_err());
        assert!(OccupancyGrid::new(0.1, (0.0, 0.0), 2, 2, vec![false; 3]).is_err());
    }
}
