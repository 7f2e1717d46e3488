//! Safety checks on the a-priori occupancy map the robot is given (`hal::OccupancyGrid`), which
//! remove actions before planning: the rover's footprint (a disc of its radius plus a localisation margin) swept
//! along a motion must meet no occupied cell and no rock flagged valuable. Swept footprints are
//! capsules tested against the occupied cells' squares with parry2d.

use hal::OccupancyGrid;
use parry2d::math::{Pose, Vector};
use parry2d::query::intersection_test;
use parry2d::shape::{Ball, Capsule, Cuboid, Shape};

/// The map with every occupied cell grown by `radius_m`: a cell becomes occupied when its centre
/// is within `radius_m` of an occupied cell's square.
pub fn dilate(grid: &OccupancyGrid, radius_m: f64) -> OccupancyGrid {
    let r = radius_m.max(0.0);
    let reach = (r / grid.resolution_m).ceil() as i64;
    let (w, h) = (grid.width as i64, grid.height as i64);
    let mut out = grid.occupied.clone();
    for iy in 0..h {
        for ix in 0..w {
            if !grid.is_occupied(ix as usize, iy as usize) {
                continue;
            }
            for dy in -reach..=reach {
                for dx in -reach..=reach {
                    let (nx, ny) = (ix + dx, iy + dy);
                    if nx < 0 || ny < 0 || nx >= w || ny >= h {
                        continue;
                    }
                    // Distance from the neighbour's centre to the occupied square.
                    let gap = |d: i64| ((d.abs() as f64) - 0.5).max(0.0) * grid.resolution_m;
                    if gap(dx).hypot(gap(dy)) <= r {
                        out[(ny * w + nx) as usize] = true;
                    }
                }
            }
        }
    }
    OccupancyGrid {
        occupied: out,
        ..grid.clone()
    }
}

/// True when a disc of `radius_m` swept from `from` to `to` (world metres) touches no occupied
/// cell and stays on the map.
pub fn swept_disc_is_free(
    grid: &OccupancyGrid,
    from: (f64, f64),
    to: (f64, f64),
    radius_m: f64,
) -> bool {
    let res = grid.resolution_m;
    let index = |x: f64, y: f64| {
        (
            ((x - grid.origin_x_m) / res).floor() as i64,
            ((y - grid.origin_y_m) / res).floor() as i64,
        )
    };
    let (x0, y0) = index(from.0.min(to.0) - radius_m, from.1.min(to.1) - radius_m);
    let (x1, y1) = index(from.0.max(to.0) + radius_m, from.1.max(to.1) + radius_m);
    let sweep = sweep_shape(from, to, radius_m);
    let half = (res / 2.0) as f32;
    let cell = Cuboid::new(Vector::new(half, half));
    for iy in y0..=y1 {
        for ix in x0..=x1 {
            let off_map = ix < 0 || iy < 0 || ix >= grid.width as i64 || iy >= grid.height as i64;
            if !off_map && !grid.is_occupied(ix as usize, iy as usize) {
                continue;
            }
            let cx = grid.origin_x_m + (ix as f64 + 0.5) * res;
            let cy = grid.origin_y_m + (iy as f64 + 0.5) * res;
            let pose = Pose::from_translation(Vector::new(cx as f32, cy as f32));
            let hit = intersection_test(&Pose::IDENTITY, sweep.as_ref(), &pose, &cell)
                .map(|r| r.intersecting)
                .unwrap_or(true);
            if hit {
                return false;
            }
        }
    }
    true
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
        dilate(&self.grid, self.clearance_m)
    }

    /// True when the rover's footprint swept from `from` to `to` meets no obstacle and no
    /// valuable rock.
    pub fn motion_is_safe(&self, from: (f64, f64), to: (f64, f64)) -> bool {
        if !swept_disc_is_free(&self.grid, from, to, self.clearance_m) {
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
        OccupancyGrid::new(0.1, 0.0, 0.0, w, h, occ).unwrap()
    }

    #[test]
    fn a_sweep_through_the_wall_is_blocked_and_one_past_its_end_is_not() {
        let g = walled();
        let free = |a, b, r| swept_disc_is_free(&g, a, b, r);
        assert!(!free((1.5, 0.5), (2.5, 0.5), 0.1));
        assert!(free((1.5, 1.8), (2.5, 1.8), 0.1));
        // Grazing: the wall ends at y = 1.5; a disc of 0.25 at y = 1.8 reaches down to 1.55.
        assert!(free((1.5, 1.8), (2.5, 1.8), 0.25));
        assert!(!free((1.5, 1.8), (2.5, 1.8), 0.35));
        // Rotating in place next to the wall: a ball.
        assert!(free((1.8, 0.5), (1.8, 0.5), 0.15));
        assert!(!free((1.8, 0.5), (1.8, 0.5), 0.25));
        // Leaving the map is not free.
        assert!(!free((0.2, 0.5), (-0.5, 0.5), 0.1));
    }

    #[test]
    fn dilation_grows_obstacles_by_the_radius() {
        let g = dilate(&walled(), 0.3);
        assert!(g.is_occupied_at(1.75, 0.5));
        assert!(!g.is_occupied_at(1.65, 0.5));
        assert!(g.is_occupied_at(2.35, 0.5));
        assert!(!g.is_occupied_at(2.5, 0.5));
        assert!(g.is_occupied_at(2.05, 1.75) && !g.is_occupied_at(2.05, 1.85));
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
}
