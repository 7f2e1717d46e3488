//! Settings of a closed-loop mission on a rover (paper Sec. VI-D), with the rover experiment's
//! values as defaults. Read from TOML; unknown keys are errors.

use serde::{Deserialize, Serialize};

use crate::belief::KernelConfig;
use crate::plan::{ImctsConfig, MctsConfig};

/// Budget, costs, map resolution, planner, drive and perception settings of a mission.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MissionConfig {
    /// Sensing budget (30 in the rover experiment).
    pub budget: u32,
    /// Cost of a camera action (1).
    pub camera_cost: u32,
    /// Cost of a UV action (5).
    pub uv_cost: u32,
    /// Side of a location cell, metres; also the length of a forward step (0.4).
    pub cell_size_m: f64,
    /// Side of a rock cell, metres (0.02: rocks are registered at 2 cm).
    pub rock_cell_m: f64,
    /// The planner's prior probability that an unseen rock cell holds a rock (0.015, an
    /// approximate count of the lab: about 40 rocks per square metre at 2 cm cells gives 0.016).
    pub rock_density: f64,
    /// Localisation margin added to the rover's radius when checking footprints, metres.
    pub localisation_margin_m: f64,
    /// Detections within this distance of a known rock are the same rock, metres.
    pub association_radius_m: f64,
    /// Attempts to capture a frame before an action's observation is given up.
    pub capture_attempts: u32,
    /// Consecutive actions without a usable observation after which the mission stops.
    pub max_failed_actions: u32,
    /// Times a drive that failed with a device fault (a stalled drive) is retried, after
    /// stopping and waiting `drive_retry_wait_s`, before the fault ends the mission.
    pub drive_retries: u32,
    /// How long to wait before retrying a faulted drive, seconds on the rover's clock.
    pub drive_retry_wait_s: f64,
    /// The spatial kernel of the belief.
    pub kernel: KernelConfig,
    /// Observations sampled per action by Greedy.
    pub greedy_samples: usize,
    /// MCTS: 50 iterations per decision as on the rover, with a wall-clock limit per decision
    /// (planning is anytime).
    pub mcts: MctsConfig,
    /// Informed MCTS (the default planner): 100 iterations per decision, with a wall-clock
    /// limit per decision.
    pub imcts: ImctsConfig,
    /// The pose controller and its tolerance.
    pub drive: control::DriveConfig,
    /// Rock segmentation and feature thresholds.
    pub perception: perception::PerceptionConfig,
}

impl Default for MissionConfig {
    fn default() -> Self {
        Self {
            budget: 30,
            camera_cost: 1,
            uv_cost: 5,
            cell_size_m: 0.4,
            rock_cell_m: 0.02,
            rock_density: 0.015,
            localisation_margin_m: 0.05,
            association_radius_m: 0.03,
            capture_attempts: 3,
            max_failed_actions: 3,
            drive_retries: 2,
            drive_retry_wait_s: 1.5,
            kernel: KernelConfig::default(),
            greedy_samples: 20,
            mcts: MctsConfig {
                iterations: 50,
                time_limit_s: Some(2.0),
                ..MctsConfig::default()
            },
            imcts: ImctsConfig {
                time_limit_s: Some(2.0),
                ..ImctsConfig::default()
            },
            drive: control::DriveConfig::default(),
            perception: perception::PerceptionConfig::default(),
        }
    }
}
