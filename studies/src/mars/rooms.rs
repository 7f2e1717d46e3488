//! The Mars study's "rooms" world, where myopia costs something: ridges the rover cannot cross
//! divide the map into rooms joined by one-cell doors, as the walls, supports and large rocks
//! divide the paper's Mars Lab into bays joined by narrow passages.
//!
//! Ridges lie on every `room_cells`-th row and column (the last row and column of each region
//! when rooms and regions have the same size, so each room is one location type). Each ridge
//! segment between two neighbouring rooms has one door at a random place. The rover cannot enter
//! a ridge cell, nor cut the corner of one with a diagonal step; its camera sees over ridges (they
//! are low), so a room's ground can be glimpsed from the next room but only reached through a
//! door. A planner that looks one step ahead sees its own room run out of unseen ground and falls
//! back on the costly UV sensor; one that looks further walks to the door.

use rand::Rng;
use serde::{Deserialize, Serialize};

use super::config::MarsConfig;
use super::geometry::{GridPose, Motion};
use planning::PlanRng;

/// The kind of world the Mars study samples.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum WorldKind {
    /// The paper's open map: every cell reachable by every motion.
    #[default]
    Open,
    /// Rooms of `room_cells` cells joined by one-cell doors (this module).
    Rooms,
}

impl WorldKind {
    /// The command-line name.
    pub fn name(self) -> &'static str {
        match self {
            WorldKind::Open => "open",
            WorldKind::Rooms => "rooms",
        }
    }

    /// Parses a command-line name.
    pub fn parse(name: &str) -> Option<Self> {
        [WorldKind::Open, WorldKind::Rooms]
            .into_iter()
            .find(|w| w.name() == name)
    }
}

/// Which cells of a map are ridges.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Walls {
    grid: usize,
    rows: usize,
    blocked: Vec<bool>,
}

impl Walls {
    /// The rooms of a configuration, with doors drawn from `rng`.
    pub fn rooms(config: &MarsConfig, rng: &mut PlanRng) -> Self {
        let (grid, rows, room) = (config.grid_cells, config.rows(), config.room_cells.max(2));
        let ridge = |v: usize, n: usize| v % room == room - 1 && v + 1 < n;
        let mut blocked = vec![false; grid * rows];
        for y in 0..rows {
            for x in 0..grid {
                blocked[y * grid + x] = ridge(x, grid) || ridge(y, rows);
            }
        }
        // One door per ridge segment between two rooms: vertical ridges (constant x) first,
        // then horizontal ones, each segment along the room's free span.
        let span = |start: usize, n: usize| {
            let end = (start + room - 1).min(n);
            (start, end)
        };
        for x in (0..grid).filter(|&x| ridge(x, grid)) {
            for y0 in (0..rows).step_by(room) {
                let (a, b) = span(y0, rows);
                if a < b {
                    let y = rng.random_range(a..b);
                    blocked[y * grid + x] = false;
                }
            }
        }
        for y in (0..rows).filter(|&y| ridge(y, rows)) {
            for x0 in (0..grid).step_by(room) {
                let (a, b) = span(x0, grid);
                if a < b {
                    let x = rng.random_range(a..b);
                    blocked[y * grid + x] = false;
                }
            }
        }
        Self {
            grid,
            rows,
            blocked,
        }
    }

    /// True when `(x, y)` is on the map and not a ridge.
    pub fn free(&self, x: i32, y: i32) -> bool {
        (0..self.grid as i32).contains(&x)
            && (0..self.rows as i32).contains(&y)
            && !self.blocked[y as usize * self.grid + x as usize]
    }

    /// The number of ridge cells.
    pub fn ridge_cells(&self) -> usize {
        self.blocked.iter().filter(|b| **b).count()
    }

    /// True when the rover may take `motion` from `pose`: it stays on free cells and a diagonal
    /// step does not cut the corner of a ridge.
    pub fn allows(&self, pose: GridPose, motion: Motion) -> bool {
        let next = motion.apply(pose);
        if !self.free(next.x, next.y) {
            return false;
        }
        let (dx, dy) = (next.x - pose.x, next.y - pose.y);
        if dx != 0 && dy != 0 {
            return self.free(pose.x + dx, pose.y) && self.free(pose.x, pose.y + dy);
        }
        true
    }

    /// A free start pose drawn from `rng`.
    pub fn start_pose(&self, rng: &mut PlanRng) -> GridPose {
        loop {
            let pose = GridPose {
                x: rng.random_range(0..self.grid as i32),
                y: rng.random_range(0..self.rows as i32),
                heading: rng.random_range(0..8),
            };
            if self.free(pose.x, pose.y) {
                return pose;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    fn reachable(walls: &Walls) -> usize {
        let g = walls.grid as i32;
        let mut seen = vec![false; walls.blocked.len()];
        let mut stack = vec![(0, 0)];
        seen[0] = true;
        while let Some((x, y)) = stack.pop() {
            for (dx, dy) in [(1, 0), (-1, 0), (0, 1), (0, -1)] {
                let (nx, ny) = (x + dx, y + dy);
                if walls.free(nx, ny) && !seen[(ny * g + nx) as usize] {
                    seen[(ny * g + nx) as usize] = true;
                    stack.push((nx, ny));
                }
            }
        }
        seen.iter().filter(|s| **s).count()
    }

    #[test]
    fn sixteen_rooms_with_doors_connect_every_free_cell() {
        let config = MarsConfig::default();
        for seed in 0..5 {
            let walls = Walls::rooms(&config, &mut PlanRng::seed_from_u64(seed));
            // 3 vertical and 3 horizontal ridges of 32 cells, 9 crossings, 24 doors.
            assert_eq!(walls.ridge_cells(), 6 * 32 - 9 - 24, "seed {seed}");
            let free = walls.blocked.iter().filter(|b| !**b).count();
            assert_eq!(reachable(&walls), free, "seed {seed}");
        }
    }

    #[test]
    fn ridges_stop_motion_and_corner_cutting() {
        let config = MarsConfig::default();
        let walls = Walls::rooms(&config, &mut PlanRng::seed_from_u64(3));
        // Facing +x from (6, y) the next cell (7, y) is a ridge unless it is the door.
        for y in 0..7 {
            let pose = GridPose {
                x: 6,
                y,
                heading: 0,
            };
            assert_eq!(
                walls.allows(pose, Motion::Forward),
                walls.free(7, y),
                "y {y}"
            );
        }
        // A diagonal step from (6, 6) to (7, 7) crosses the ridge corner at (7, 7).
        let pose = GridPose {
            x: 6,
            y: 6,
            heading: 1,
        };
        assert!(!walls.allows(pose, Motion::Forward));
        // Turning in place is always allowed on a free cell.
        assert!(walls.allows(
            GridPose {
                x: 3,
                y: 3,
                heading: 0
            },
            Motion::TurnLeft90
        ));
    }
}
