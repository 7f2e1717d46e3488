//! Settings of the MVP study (paper Sec. VII), with the paper's values as defaults.

use serde::de::Error as _;
use serde::{Deserialize, Deserializer, Serialize};

use planning::belief::KernelConfig;
use planning::{ImctsConfig, MctsConfig};

/// The world, sensors, costs, learning and planners of the MVP study.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MvpConfig {
    /// Cells along each side of the square map (20).
    pub grid_cells: usize,
    /// Voronoi seeds; each seed's region gets one terrain class (12: regions of about 33 cells).
    pub voronoi_seeds: usize,
    /// `P(W = class of T | T)` in the world (0.85; the rest split evenly).
    pub water_correlation: f64,
    /// Probability that the camera reports a wrong terrain class (0.10).
    pub camera_error: f64,
    /// Probability that the neutron spectrometer reports a wrong water class (0.05).
    pub nss_error: f64,
    /// Start cell `[x, y]` (default the corner `[0, 0]`).
    #[serde(deserialize_with = "start_cell")]
    pub start: [usize; 2],
    /// Goal cell `[x, y]` (default the opposite corner).
    #[serde(deserialize_with = "goal_cell")]
    pub goal: Option<[usize; 2]>,
    /// Cost of moving one cell (1).
    pub move_cost: u32,
    /// Cost of staying and reading the neutron spectrometer (5).
    pub nss_cost: u32,
    /// Initial Dirichlet hyper-parameter of every `theta` entry (1).
    pub alpha0: f64,
    /// The spatial kernel for camera terrain evidence.
    pub kernel: KernelConfig,
    /// Observations sampled per action by Greedy (20).
    pub greedy_samples: usize,
    /// Share of the budget the lawnmower spends on its path (0.5; the rest on NSS readings).
    pub lawnmower_path_share: f64,
    /// Whether reading a cell again tells something new (true for noisy simulated sensors; false
    /// for recorded field data, where a cell's image and count are fixed).
    pub repeat_readings_informative: bool,
    /// Which observed cells teach `P(W | T)` (`every_observed_cell`, the paper's update read
    /// literally; `spectrometer_cells`, the cells with a spectrometer reading: decision 0006).
    pub learning: MvpLearning,
    /// The MCTS planner (50 iterations: MCTS-50).
    pub mcts: MctsConfig,
    /// The informed MCTS planner (rollouts of 2 actions over exact one-step expected gains, which
    /// need no calibration: `docs/decisions/0008-informed-mcts.md`).
    pub imcts: ImctsConfig,
}

impl Default for MvpConfig {
    fn default() -> Self {
        Self {
            grid_cells: 20,
            voronoi_seeds: 12,
            water_correlation: 0.85,
            camera_error: 0.10,
            nss_error: 0.05,
            start: [0, 0],
            goal: None,
            move_cost: 1,
            nss_cost: 5,
            alpha0: 1.0,
            kernel: KernelConfig::default(),
            greedy_samples: 20,
            lawnmower_path_share: 0.5,
            repeat_readings_informative: true,
            learning: MvpLearning::EveryObservedCell,
            mcts: MctsConfig {
                iterations: 50,
                ..MctsConfig::default()
            },
            imcts: ImctsConfig {
                iterations: 100,
                horizon: Some(2),
                ..ImctsConfig::default()
            },
        }
    }
}

/// Which observed cells add their family posterior `P(T, W | Z)` to the Dirichlet counts of
/// `P(W | T)` (decision 0006).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MvpLearning {
    /// Every cell the robot has observed, with the camera alone too: the paper's
    /// `alpha += P(W, T | Z)` applied to every observation. A cell the camera alone has seen adds
    /// `P(T | Z_I) E[theta]`, a count in the shape of the current estimate.
    #[default]
    EveryObservedCell,
    /// Only cells with a spectrometer reading. A camera reading says nothing about `theta` (it
    /// depends on `T` alone), so this is the exact Bayesian update's support: camera-only cells
    /// leave the counts as they are.
    SpectrometerCells,
}

/// A cell `[x, y]` for the key `key`. TOML's deserializer fills a fixed-size array from a
/// longer one without a word (`goal = [19, 19, 19]` would be read as `[19, 19]`), so the cell is
/// read as a sequence and its length checked.
fn cell<'de, D: Deserializer<'de>>(d: D, key: &str) -> Result<[usize; 2], D::Error> {
    let values = Vec::<usize>::deserialize(d)?;
    let found = values.len();
    values.try_into().map_err(|_| {
        D::Error::invalid_length(
            found,
            &format!("`{key}` as a cell [x, y] of two whole numbers").as_str(),
        )
    })
}

fn start_cell<'de, D: Deserializer<'de>>(d: D) -> Result<[usize; 2], D::Error> {
    cell(d, "start")
}

fn goal_cell<'de, D: Deserializer<'de>>(d: D) -> Result<Option<[usize; 2]>, D::Error> {
    cell(d, "goal").map(Some)
}

/// A setting that cannot work.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("MVP study setting `{key}`: {reason}")]
pub struct MvpConfigError {
    /// The offending key.
    pub key: &'static str,
    /// Why it is rejected.
    pub reason: String,
}

impl MvpConfig {
    /// The goal cell.
    pub fn goal_cell(&self) -> [usize; 2] {
        self.goal.unwrap_or([
            self.grid_cells.saturating_sub(1),
            self.grid_cells.saturating_sub(1),
        ])
    }

    /// Checks every setting.
    pub fn validate(&self) -> Result<(), MvpConfigError> {
        let bad = |key, reason: &str| {
            Err(MvpConfigError {
                key,
                reason: reason.to_string(),
            })
        };
        if self.grid_cells < 2 || self.grid_cells > 1024 {
            return bad("grid_cells", "must be between 2 and 1024");
        }
        if self.voronoi_seeds == 0 || self.voronoi_seeds > self.grid_cells.pow(2) {
            return bad("voronoi_seeds", "must be between 1 and the number of cells");
        }
        for (key, p) in [
            ("water_correlation", self.water_correlation),
            ("camera_error", self.camera_error),
            ("nss_error", self.nss_error),
            ("lawnmower_path_share", self.lawnmower_path_share),
        ] {
            if !(0.0..=1.0).contains(&p) {
                return bad(key, "must be a probability in [0, 1]");
            }
        }
        let g = self.grid_cells;
        if self.start[0] >= g || self.start[1] >= g {
            return bad("start", "is outside the map");
        }
        let goal = self.goal_cell();
        if goal[0] >= g || goal[1] >= g {
            return bad("goal", "is outside the map");
        }
        if self.move_cost == 0 {
            return bad("move_cost", "must be positive");
        }
        if self.nss_cost == 0 {
            return bad("nss_cost", "must be positive");
        }
        if !(self.alpha0.is_finite()
            && self.alpha0 > 0.0
            && self.alpha0 <= knowledge::MAX_HYPER_PARAMETER)
        {
            return bad("alpha0", "must be positive and at most 1e9");
        }
        planning::check_planners(self.greedy_samples, &self.mcts, &self.imcts)
            .map_err(|(key, reason)| MvpConfigError { key, reason })?;
        planning::belief::SpatialKernel::new(self.kernel).map_err(|e| MvpConfigError {
            key: "kernel",
            reason: e.to_string(),
        })?;
        Ok(())
    }
}
