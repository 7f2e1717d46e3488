//! Settings of the Mars exploration study (paper Sec. VI-C), with the paper's values as defaults.
//! Read from TOML; unknown keys are errors.

use serde::{Deserialize, Serialize};

use super::geometry::Motion;
use super::rooms::WorldKind;
use planning::belief::KernelConfig;
use planning::{ImctsConfig, MctsConfig};

/// The most location cells of a map (1024 x 1024): the belief, the world and every planner's
/// simulator hold arrays per cell.
pub const MAX_LOCATION_CELLS: usize = 1 << 20;

/// The most rock cells of a map (location cells times `rock_cells_per_cell` squared, 2^28): the
/// world and the beliefs hold a bit per rock cell, several times over (32 MiB each).
pub const MAX_ROCK_CELLS: usize = 1 << 28;

/// The farthest the camera footprint reaches, in rock cells (its width, depth and near edge):
/// footprints are precomputed over every rock cell within that reach.
pub const MAX_FOOTPRINT_ROCK_CELLS: usize = 1024;

/// The world, the sensors, the belief kernel and the planners of the Mars study.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MarsConfig {
    /// Location cells along x (32).
    pub grid_cells: usize,
    /// Location cells along y (default: as many as along x, a square map).
    pub grid_rows: Option<usize>,
    /// Side of a homogeneous region, in location cells (8: a 32x32 map has 16 regions).
    pub region_cells: usize,
    /// The kind of world: `open` (the paper's) or `rooms` (ridges with one-cell doors).
    pub world: WorldKind,
    /// Side of a room of the rooms world, ridge included, in location cells (8).
    pub room_cells: usize,
    /// Rock cells along each side of a location cell (20: a 640x640 rock grid).
    pub rock_cells_per_cell: usize,
    /// Probability that a rock cell holds a rock (0.015).
    pub rock_density: f64,
    /// Camera footprint across the heading, in rock cells (50).
    pub camera_width_rock_cells: usize,
    /// Camera footprint along the heading, in rock cells (40).
    pub camera_depth_rock_cells: usize,
    /// Distance from the robot's centre to the near edge of the footprint, in rock cells (10:
    /// the footprint starts at the front edge of the robot's cell).
    pub camera_near_rock_cells: f64,
    /// Cost of a camera action (1).
    pub camera_cost: u32,
    /// Cost of a UV action (8).
    pub uv_cost: u32,
    /// The motion primitives (the simulation study's five: forward and turns of -90, -45, +45,
    /// +90 degrees).
    pub motions: Vec<Motion>,
    /// Where the UV sensor reads: false for the robot's own cell (the simulation study), true for
    /// the cell under the centre of the camera footprint (a lamp on the arm, as on the rover).
    pub uv_reads_footprint: bool,
    /// The spatial kernel of the belief.
    pub kernel: KernelConfig,
    /// Observations sampled per action by the Greedy planner (20).
    pub greedy_samples: usize,
    /// The paper's MCTS planner.
    pub mcts: MctsConfig,
    /// The informed MCTS planner (40 iterations per decision, uncalibrated estimates).
    pub imcts: ImctsConfig,
    /// Whether informed MCTS's estimate lets every sketched reading claim its share of the
    /// entropy around it, so that readings whose kernels overlap are worth less together than
    /// apart. Off in the study, whose kernel reaches 13 cells, where the claims cost up to 3 nats
    /// on the open map and 3 to 7 in the rooms world; on in the Mars Lab, whose kernel reaches 49
    /// (decision 0008).
    pub overlap_claims: bool,
}

impl Default for MarsConfig {
    fn default() -> Self {
        Self {
            grid_cells: 32,
            grid_rows: None,
            region_cells: 8,
            world: WorldKind::Open,
            room_cells: 8,
            rock_cells_per_cell: 20,
            rock_density: 0.015,
            camera_width_rock_cells: 50,
            camera_depth_rock_cells: 40,
            camera_near_rock_cells: 10.0,
            camera_cost: 1,
            uv_cost: 8,
            motions: Motion::ALL.to_vec(),
            uv_reads_footprint: false,
            kernel: KernelConfig::default(),
            greedy_samples: 20,
            mcts: MctsConfig::default(),
            imcts: ImctsConfig::default(),
            overlap_claims: false,
        }
    }
}

/// A setting that cannot work.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("Mars study setting `{key}`: {reason}")]
pub struct ConfigError {
    /// The offending key.
    pub key: &'static str,
    /// Why it is rejected.
    pub reason: String,
}

impl MarsConfig {
    /// Location cells along y.
    pub fn rows(&self) -> usize {
        self.grid_rows.unwrap_or(self.grid_cells)
    }

    /// The number of location cells.
    pub fn cells(&self) -> usize {
        self.grid_cells * self.rows()
    }

    /// Checks that every setting is usable.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let bad = |key, reason: &str| {
            Err(ConfigError {
                key,
                reason: reason.to_string(),
            })
        };
        if self.grid_cells == 0 || self.grid_cells > 4096 {
            return bad("grid_cells", "must be between 1 and 4096");
        }
        if self.rows() == 0 || self.rows() > 4096 {
            return bad("grid_rows", "must be between 1 and 4096");
        }
        if self.cells() > MAX_LOCATION_CELLS {
            return Err(ConfigError {
                key: "grid_cells",
                reason: format!(
                    "{} x {} location cells are more than the limit of {MAX_LOCATION_CELLS}",
                    self.grid_cells,
                    self.rows()
                ),
            });
        }
        if self.region_cells == 0 || self.region_cells > self.grid_cells.max(self.rows()) {
            return bad("region_cells", "must be between 1 and the map size");
        }
        if self.room_cells < 3 || self.room_cells > 4096 {
            return bad("room_cells", "must be between 3 and 4096");
        }
        if self.motions.is_empty() || self.motions.len() > 8 {
            return bad("motions", "give between one and eight motion primitives");
        }
        if self.rock_cells_per_cell == 0 || self.rock_cells_per_cell > 64 {
            return bad("rock_cells_per_cell", "must be between 1 and 64");
        }
        // Within the bounds above, the product cannot overflow.
        let rock_cells = self.cells() * self.rock_cells_per_cell.pow(2);
        if rock_cells > MAX_ROCK_CELLS {
            return Err(ConfigError {
                key: "rock_cells_per_cell",
                reason: format!(
                    "{} per side over {} location cells make {rock_cells} rock cells, more than \
                     the limit of {MAX_ROCK_CELLS}",
                    self.rock_cells_per_cell,
                    self.cells()
                ),
            });
        }
        if !(0.0..=1.0).contains(&self.rock_density) {
            return bad("rock_density", "must be a probability in [0, 1]");
        }
        for (key, v) in [
            ("camera_width_rock_cells", self.camera_width_rock_cells),
            ("camera_depth_rock_cells", self.camera_depth_rock_cells),
        ] {
            if v == 0 || v > MAX_FOOTPRINT_ROCK_CELLS {
                return bad(key, "must be between 1 and 1024 rock cells");
            }
        }
        if !(self.camera_near_rock_cells.is_finite()
            && (0.0..=MAX_FOOTPRINT_ROCK_CELLS as f64).contains(&self.camera_near_rock_cells))
        {
            return bad(
                "camera_near_rock_cells",
                "must be between 0 and 1024 rock cells",
            );
        }
        for (key, cost) in [("camera_cost", self.camera_cost), ("uv_cost", self.uv_cost)] {
            if cost == 0 {
                return bad(key, "must be positive");
            }
        }
        planning::check_planners(self.greedy_samples, &self.mcts, &self.imcts)
            .map_err(|(key, reason)| ConfigError { key, reason })?;
        planning::belief::SpatialKernel::new(self.kernel).map_err(|e| ConfigError {
            key: "kernel",
            reason: e.to_string(),
        })?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_search_limits_are_checked_and_a_time_limit_alone_is_enough() {
        let mut c = MarsConfig::default();
        assert!(c.validate().is_ok());
        c.mcts.iterations = 0;
        assert_eq!(c.validate().unwrap_err().key, "mcts.iterations");
        c.mcts.time_limit_s = Some(0.5);
        assert!(c.validate().is_ok());
        for bad in [f64::NAN, -1.0, 0.0, f64::INFINITY, 1e20] {
            c.mcts.time_limit_s = Some(bad);
            assert_eq!(c.validate().unwrap_err().key, "mcts.time_limit_s", "{bad}");
        }
    }

    type Change = Box<dyn Fn(&mut MarsConfig)>;

    #[test]
    fn each_bad_value_is_named_by_its_own_key() {
        let cases: Vec<(&str, Change)> = vec![
            // These used to report `camera_cost` and `camera_width_rock_cells`.
            ("uv_cost", Box::new(|c| c.uv_cost = 0)),
            ("camera_cost", Box::new(|c| c.camera_cost = 0)),
            (
                "camera_depth_rock_cells",
                Box::new(|c| c.camera_depth_rock_cells = 0),
            ),
            // 4096 x 4096 cells of 64 x 64 rock cells aborted on an 8 GiB allocation, and a
            // footprint of 10^9 rock cells never finished precomputing.
            (
                "grid_cells",
                Box::new(|c| {
                    c.grid_cells = 4096;
                    c.grid_rows = Some(4096);
                }),
            ),
            (
                "rock_cells_per_cell",
                Box::new(|c| {
                    c.grid_cells = 1024;
                    c.rock_cells_per_cell = 64;
                }),
            ),
            (
                "camera_width_rock_cells",
                Box::new(|c| c.camera_width_rock_cells = 1_000_000_000),
            ),
            (
                "camera_near_rock_cells",
                Box::new(|c| c.camera_near_rock_cells = 1e300),
            ),
        ];
        for (key, change) in cases {
            let mut c = MarsConfig::default();
            change(&mut c);
            assert_eq!(c.validate().unwrap_err().key, key);
        }
    }
}
