//! Poses, actions and sensor footprints on the Mars study's grid.
//!
//! The robot occupies one location cell and faces one of 8 headings in 45 degree steps
//! (heading 0 is +x, heading 2 is +y, counter-clockwise). The camera sees a rectangle of rock
//! cells ahead; the footprint is precomputed per heading as bit masks over the rock cells of each
//! location cell it touches, so marking and counting seen rock cells is a few word operations.

use serde::{Deserialize, Serialize};

use super::config::MarsConfig;

/// A location cell of the grid, row-major: `y * grid_cells + x`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct CellIndex(pub u32);

impl CellIndex {
    /// The index into per-cell tables.
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

impl std::fmt::Display for CellIndex {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "cell {}", self.0)
    }
}

/// A robot pose on the location grid.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct GridPose {
    /// Column of the location cell.
    pub x: i32,
    /// Row of the location cell.
    pub y: i32,
    /// Heading in 45 degree steps, 0..8, counter-clockwise from +x.
    pub heading: u8,
}

impl GridPose {
    /// The cell one step ahead (diagonal for odd headings).
    pub fn ahead(self) -> (i32, i32) {
        let (dx, dy) = HEADING_STEPS[usize::from(self.heading % 8)];
        (self.x + dx, self.y + dy)
    }
}

const HEADING_STEPS: [(i32, i32); 8] = [
    (1, 0),
    (1, 1),
    (0, 1),
    (-1, 1),
    (-1, 0),
    (-1, -1),
    (0, -1),
    (1, -1),
];

/// A motion primitive.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Motion {
    /// One cell in the direction of the heading.
    Forward,
    /// Turn 90 degrees clockwise in place.
    TurnRight90,
    /// Turn 45 degrees clockwise in place.
    TurnRight45,
    /// Turn 45 degrees counter-clockwise in place.
    TurnLeft45,
    /// Turn 90 degrees counter-clockwise in place.
    TurnLeft90,
    /// One cell diagonally, 45 degrees to the left of the heading, keeping the heading.
    DiagonalLeft45,
    /// One cell diagonally, 45 degrees to the right of the heading, keeping the heading.
    DiagonalRight45,
}

impl Motion {
    /// The five motions of the simulation study, in a fixed order.
    pub const ALL: [Motion; 5] = [
        Motion::Forward,
        Motion::TurnRight90,
        Motion::TurnRight45,
        Motion::TurnLeft45,
        Motion::TurnLeft90,
    ];

    /// The five motions of the rover experiment (paper Sec. VI-D): forward, diagonals, rotations.
    pub const ROVER: [Motion; 5] = [
        Motion::Forward,
        Motion::DiagonalRight45,
        Motion::DiagonalLeft45,
        Motion::TurnRight90,
        Motion::TurnLeft90,
    ];

    /// The pose after the motion (which may be off the map for `Forward`).
    pub fn apply(self, pose: GridPose) -> GridPose {
        let turn = |steps: i32| GridPose {
            heading: (i32::from(pose.heading) + steps).rem_euclid(8) as u8,
            ..pose
        };
        match self {
            Motion::Forward => {
                let (x, y) = pose.ahead();
                GridPose { x, y, ..pose }
            }
            Motion::TurnRight90 => turn(-2),
            Motion::TurnRight45 => turn(-1),
            Motion::TurnLeft45 => turn(1),
            Motion::TurnLeft90 => turn(2),
            Motion::DiagonalLeft45 | Motion::DiagonalRight45 => {
                let side = if self == Motion::DiagonalLeft45 { 1 } else { 7 };
                let (dx, dy) = HEADING_STEPS[usize::from((pose.heading + side) % 8)];
                GridPose {
                    x: pose.x + dx,
                    y: pose.y + dy,
                    ..pose
                }
            }
        }
    }

    /// True for motions that change the robot's cell.
    pub fn translates(self) -> bool {
        matches!(
            self,
            Motion::Forward | Motion::DiagonalLeft45 | Motion::DiagonalRight45
        )
    }

    /// A short name for logs and tables.
    pub fn name(self) -> &'static str {
        match self {
            Motion::Forward => "forward",
            Motion::TurnRight90 => "turn-90",
            Motion::TurnRight45 => "turn-45",
            Motion::TurnLeft45 => "turn+45",
            Motion::TurnLeft90 => "turn+90",
            Motion::DiagonalLeft45 => "diagonal+45",
            Motion::DiagonalRight45 => "diagonal-45",
        }
    }
}

/// The sensor an action uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Sensor {
    /// The wide, cheap camera: features of every rock in the footprint.
    Camera,
    /// The narrow, costly UV sensor: the UV reading of the current cell.
    Uv,
}

/// A sensing action: a motion, then an observation with one sensor at the new pose.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct MarsAction {
    /// How the robot moves first.
    pub motion: Motion,
    /// Which sensor it then uses.
    pub sensor: Sensor,
}

/// The rock cells of one location cell inside a footprint.
#[derive(Debug, Clone, PartialEq)]
pub struct FootprintCell {
    /// Column offset from the robot's cell.
    pub dx: i32,
    /// Row offset from the robot's cell.
    pub dy: i32,
    /// Bit `j * side + i` is set when rock cell `(i, j)` of that location cell is inside.
    pub mask: Vec<u64>,
}

/// The camera footprint for each of the 8 headings.
#[derive(Debug, Clone, PartialEq)]
pub struct Footprints {
    /// Words per location cell mask.
    pub words: usize,
    per_heading: Vec<Vec<FootprintCell>>,
    centre: Vec<(i32, i32)>,
}

impl Footprints {
    /// Precomputes the footprints of a configuration. A rock cell is inside when its centre is
    /// between `near` and `near + depth` ahead of the robot's centre and within `width / 2` to
    /// either side.
    pub fn new(config: &MarsConfig) -> Self {
        let side = config.rock_cells_per_cell as i32;
        let words = (config.rock_cells_per_cell.pow(2)).div_ceil(64);
        let near = config.camera_near_rock_cells;
        let far = near + config.camera_depth_rock_cells as f64;
        let half_width = config.camera_width_rock_cells as f64 / 2.0;
        let reach_rock = (far * far + half_width * half_width).sqrt();
        let reach = (reach_rock / f64::from(side)).ceil() as i32 + 1;
        let centre = f64::from(side) / 2.0;
        let mid = (near + far) / 2.0;
        let centre_cells = (0..8)
            .map(|h| {
                let theta = f64::from(h) * std::f64::consts::FRAC_PI_4;
                let px = centre + mid * theta.cos();
                let py = centre + mid * theta.sin();
                (
                    (px / f64::from(side)).floor() as i32,
                    (py / f64::from(side)).floor() as i32,
                )
            })
            .collect();
        let per_heading = (0..8)
            .map(|h| {
                let theta = f64::from(h) * std::f64::consts::FRAC_PI_4;
                let (fx, fy) = (theta.cos(), theta.sin());
                let mut cells = Vec::new();
                for dy in -reach..=reach {
                    for dx in -reach..=reach {
                        let mut mask = vec![0u64; words];
                        let mut any = false;
                        for j in 0..side {
                            for i in 0..side {
                                let px = f64::from(dx * side + i) + 0.5 - centre;
                                let py = f64::from(dy * side + j) + 0.5 - centre;
                                let along = px * fx + py * fy;
                                let across = -px * fy + py * fx;
                                if along >= near && along < far && across.abs() < half_width {
                                    let bit = (j * side + i) as usize;
                                    mask[bit / 64] |= 1 << (bit % 64);
                                    any = true;
                                }
                            }
                        }
                        if any {
                            cells.push(FootprintCell { dx, dy, mask });
                        }
                    }
                }
                cells
            })
            .collect();
        Self {
            words,
            per_heading,
            centre: centre_cells,
        }
    }

    /// The offset, in cells, of the cell under the centre of the footprint.
    pub fn centre_cell(&self, heading: u8) -> (i32, i32) {
        self.centre[usize::from(heading % 8)]
    }

    /// The footprint of a heading.
    pub fn of(&self, heading: u8) -> &[FootprintCell] {
        &self.per_heading[usize::from(heading % 8)]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn motions_turn_and_step() {
        let p = GridPose {
            x: 5,
            y: 5,
            heading: 0,
        };
        assert_eq!(Motion::TurnLeft45.apply(p).heading, 1);
        assert_eq!(Motion::TurnRight90.apply(p).heading, 6);
        let diag = Motion::Forward.apply(Motion::TurnLeft45.apply(p));
        assert_eq!((diag.x, diag.y), (6, 6));
        assert_eq!(Motion::Forward.apply(Motion::TurnRight90.apply(p)).y, 4);
    }

    #[test]
    fn axis_footprint_is_exactly_50_by_40_rock_cells() {
        let fp = Footprints::new(&MarsConfig::default());
        for h in [0u8, 2, 4, 6] {
            let n: u32 = fp
                .of(h)
                .iter()
                .map(|c| c.mask.iter().map(|w| w.count_ones()).sum::<u32>())
                .sum();
            assert_eq!(n, 50 * 40, "heading {h}");
        }
        // Facing +x the footprint starts at the next cell and spans two cells ahead.
        let cols: Vec<i32> = fp.of(0).iter().map(|c| c.dx).collect();
        assert_eq!(cols.iter().min(), Some(&1));
        assert_eq!(cols.iter().max(), Some(&2));
        // Diagonal headings cover the same area up to rasterisation.
        let n: u32 = fp
            .of(1)
            .iter()
            .map(|c| c.mask.iter().map(|w| w.count_ones()).sum::<u32>())
            .sum();
        assert!((1950..=2050).contains(&n), "{n}");
    }
}
