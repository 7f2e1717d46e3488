//! Settings of a closed-loop mission on a rover (paper Sec. VI-D), with the rover experiment's
//! values as defaults. Read from TOML; unknown keys are errors.

use serde::{Deserialize, Serialize};

use planning::belief::KernelConfig;
use planning::{ImctsConfig, MctsConfig};

/// What the rover's perception really delivers, measured on a labelled set of its own frames
/// (`continuum sim labelled-set`, then `continuum perceive eval`, which prints both): the
/// planner's and the belief's camera model. The defaults are the figures of the simulated lab
/// with the built-in learned rock classifier, on a lab it was not trained on
/// (`continuum sim labelled-set --frames 80 --seed 11`; `docs/decisions/0009-mars-lab-scales.md`,
/// `docs/decisions/0010-learned-rock-classifier.md`, and for the 800 x 600 camera
/// `docs/decisions/0013-the-arm-cameras-footprint.md`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CameraModelConfig {
    /// Mean number of whole rocks perception reports per frame (the ones a mission registers);
    /// the planner's prior rock density is this over the footprint's rock cells. None:
    /// `rock_density` as given.
    pub detected_rocks_per_frame: Option<f64>,
    /// `P(detected level | true level)` of each feature in the network's order (circularity,
    /// size, colour), rows low/medium/high: replaces the network's `P(Z_k | F_k)`, mixed with 3%
    /// of uniform so that no reading is impossible. None: the network's tables.
    pub confusion: Option<[[[f64; 3]; 3]; 3]>,
    /// `P(registered | true level)` of each feature (circularity, size, colour), low/medium/high:
    /// of the rocks whose centre the frame shows, the share a mission registers (whole, and
    /// found). Large rocks are cut by the border more often, so the registered rocks are not a
    /// fair sample of the ground's; the network's `P(R | L)` and `P(F_k | R)` are conditioned on
    /// being registered (only the rates' ratios within a feature matter). None: every rock
    /// alike.
    pub detection: Option<[[f64; 3]; 3]>,
}

impl Default for CameraModelConfig {
    fn default() -> Self {
        Self {
            detected_rocks_per_frame: Some(4.46),
            confusion: Some([
                [
                    [0.861, 0.139, 0.000],
                    [0.183, 0.733, 0.084],
                    [0.059, 0.178, 0.763],
                ],
                [
                    [0.957, 0.043, 0.000],
                    [0.144, 0.847, 0.008],
                    [0.000, 0.077, 0.923],
                ],
                [
                    [0.991, 0.009, 0.000],
                    [0.169, 0.731, 0.100],
                    [0.000, 0.149, 0.851],
                ],
            ]),
            // Measured on lab 11 (0.75 to 0.81 per level, `perceive eval`), but conditioning on
            // it scores the lab's rocks no better (decision 0014).
            detection: None,
        }
    }
}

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
    /// Side of a location cell, metres; also the length of a forward step (0.8: a fifth of a
    /// location-type region; `docs/decisions/0009-mars-lab-scales.md`).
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
    /// The spatial kernel of the belief: sigma 2.5 cells (2.0 m), cut off at 5 cells (4.0 m),
    /// the least-squares fit to how the lab's location types correlate with distance
    /// (decision 0014).
    pub kernel: KernelConfig,
    /// Observations sampled per action by Greedy.
    pub greedy_samples: usize,
    /// MCTS: 50 iterations per decision as on the rover, with a wall-clock limit per decision
    /// (planning is anytime).
    pub mcts: MctsConfig,
    /// Informed MCTS (the default planner): 100 iterations per decision, with a wall-clock
    /// limit per decision.
    pub imcts: ImctsConfig,
    /// The camera model: what perception delivers per frame and how it confuses feature levels.
    pub camera_model: CameraModelConfig,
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
            cell_size_m: 0.8,
            rock_cell_m: 0.02,
            rock_density: 0.015,
            localisation_margin_m: 0.05,
            association_radius_m: 0.03,
            capture_attempts: 3,
            max_failed_actions: 3,
            drive_retries: 2,
            drive_retry_wait_s: 1.5,
            kernel: KernelConfig {
                sigma_cells: 2.5,
                cutoff_cells: 5.0,
            },
            greedy_samples: 20,
            mcts: MctsConfig {
                iterations: 50,
                time_limit_s: Some(2.0),
                ..MctsConfig::default()
            },
            imcts: ImctsConfig {
                iterations: 100,
                time_limit_s: Some(2.0),
                ..ImctsConfig::default()
            },
            camera_model: CameraModelConfig::default(),
            drive: control::DriveConfig::default(),
            perception: perception::PerceptionConfig::default(),
        }
    }
}

/// A mission setting that cannot work, by its key below `[mission]`.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("`mission.{key}`: {reason}")]
pub struct MissionConfigError {
    /// The offending key.
    pub key: String,
    /// Why it is refused.
    pub reason: String,
}

impl MissionConfig {
    /// Checks every setting before any work: finite, in range, consistent.
    pub fn validate(&self) -> Result<(), MissionConfigError> {
        let bad = |key: &str, reason: String| {
            Err(MissionConfigError {
                key: key.to_string(),
                reason,
            })
        };
        if self.budget == 0 || self.budget > planning::MAX_BUDGET {
            return bad(
                "budget",
                format!("{} is outside 1..={}", self.budget, planning::MAX_BUDGET),
            );
        }
        for (key, cost) in [("camera_cost", self.camera_cost), ("uv_cost", self.uv_cost)] {
            if cost == 0 {
                return bad(key, "must be positive".to_string());
            }
        }
        // (key, value, lowest, highest); the bounds keep the lab's lattice and maps within a
        // few million cells.
        let ranges = [
            ("cell_size_m", self.cell_size_m, 0.05, 10.0),
            ("rock_cell_m", self.rock_cell_m, 0.005, 1.0),
            ("rock_density", self.rock_density, 0.0, 1.0),
            (
                "localisation_margin_m",
                self.localisation_margin_m,
                0.0,
                2.0,
            ),
            ("association_radius_m", self.association_radius_m, 0.0, 1.0),
            ("drive_retry_wait_s", self.drive_retry_wait_s, 0.0, 60.0),
        ];
        for (key, v, lo, hi) in ranges {
            if !(v.is_finite() && (lo..=hi).contains(&v)) {
                return bad(key, format!("{v} is outside {lo}..={hi}"));
            }
        }
        if self.association_radius_m <= 0.0 {
            return bad("association_radius_m", "must be positive".to_string());
        }
        if self.rock_cell_m > self.cell_size_m {
            return bad(
                "rock_cell_m",
                format!(
                    "{} is larger than a location cell ({} m)",
                    self.rock_cell_m, self.cell_size_m
                ),
            );
        }
        for (key, v) in [
            ("capture_attempts", self.capture_attempts),
            ("max_failed_actions", self.max_failed_actions),
        ] {
            if !(1..=100).contains(&v) {
                return bad(key, format!("{v} is outside 1..=100"));
            }
        }
        if self.drive_retries > 100 {
            return bad(
                "drive_retries",
                format!("{} is outside 0..=100", self.drive_retries),
            );
        }
        planning::belief::SpatialKernel::new(self.kernel).map_err(|e| MissionConfigError {
            key: "kernel".to_string(),
            reason: e.to_string(),
        })?;
        planning::check_planners(self.greedy_samples, &self.mcts, &self.imcts).map_err(
            |(key, reason)| MissionConfigError {
                key: key.to_string(),
                reason,
            },
        )?;
        self.camera_model.validate()?;
        self.drive.validate().map_err(|e| MissionConfigError {
            key: "drive".to_string(),
            reason: e.to_string(),
        })?;
        self.perception.validate().map_err(|e| MissionConfigError {
            key: "perception".to_string(),
            reason: e.to_string(),
        })?;
        Ok(())
    }
}

impl CameraModelConfig {
    /// Checks the camera model's rates and distributions; the key is named below `[mission]`.
    fn validate(&self) -> Result<(), MissionConfigError> {
        let bad = |key: &str, reason: String| {
            Err(MissionConfigError {
                key: key.to_string(),
                reason,
            })
        };
        if let Some(r) = self.detected_rocks_per_frame {
            if !(r.is_finite() && (0.0..=1000.0).contains(&r)) {
                return bad(
                    "camera_model.detected_rocks_per_frame",
                    format!("{r} is outside 0..=1000"),
                );
            }
        }
        if let Some(confusion) = &self.confusion {
            for (f, feature) in confusion.iter().enumerate() {
                for (t, row) in feature.iter().enumerate() {
                    let sum: f64 = row.iter().sum();
                    if row
                        .iter()
                        .any(|p| !(p.is_finite() && (0.0..=1.0).contains(p)))
                        || (sum - 1.0).abs() > 0.01
                    {
                        return bad(
                            "camera_model.confusion",
                            format!(
                                "feature {f}, true level {t}: {row:?} is not a distribution \
                             (probabilities in [0, 1] summing to 1 within 0.01)"
                            ),
                        );
                    }
                }
            }
        }
        if let Some(detection) = &self.detection {
            for (f, rates) in detection.iter().enumerate() {
                if rates
                    .iter()
                    .any(|p| !(p.is_finite() && *p > 0.0 && *p <= 1.0))
                {
                    return bad(
                        "camera_model.detection",
                        format!("feature {f}: {rates:?} are not rates in (0, 1]"),
                    );
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod validation_tests {
    use super::*;

    type Change = Box<dyn Fn(&mut MissionConfig)>;

    #[test]
    fn the_defaults_pass_and_each_bad_value_is_named() {
        MissionConfig::default().validate().unwrap();
        let cases: Vec<(&str, Change)> = vec![
            ("uv_cost", Box::new(|c| c.uv_cost = 0)),
            ("camera_cost", Box::new(|c| c.camera_cost = 0)),
            ("cell_size_m", Box::new(|c| c.cell_size_m = 0.001)),
            (
                "localisation_margin_m",
                Box::new(|c| c.localisation_margin_m = -0.1),
            ),
            (
                "localisation_margin_m",
                Box::new(|c| c.localisation_margin_m = f64::NAN),
            ),
            (
                "localisation_margin_m",
                Box::new(|c| c.localisation_margin_m = 100.0),
            ),
            (
                "association_radius_m",
                Box::new(|c| c.association_radius_m = f64::NAN),
            ),
            (
                "association_radius_m",
                Box::new(|c| c.association_radius_m = -1.0),
            ),
            ("capture_attempts", Box::new(|c| c.capture_attempts = 0)),
            ("max_failed_actions", Box::new(|c| c.max_failed_actions = 0)),
            (
                "drive_retry_wait_s",
                Box::new(|c| c.drive_retry_wait_s = f64::NAN),
            ),
            ("drive", Box::new(|c| c.drive.timeout_s = 0.0)),
            ("drive", Box::new(|c| c.drive.pid.linear.kp = f64::NAN)),
            ("kernel", Box::new(|c| c.kernel.cutoff_cells = 1e9)),
            (
                "camera_model.detection",
                Box::new(|c| c.camera_model.detection = Some([[0.5, 0.0, 0.5]; 3])),
            ),
            (
                "camera_model.detection",
                Box::new(|c| c.camera_model.detection = Some([[0.5, f64::NAN, 0.5]; 3])),
            ),
            (
                "mcts.iterations",
                Box::new(|c| {
                    c.mcts.iterations = 1_000_000_000_000;
                    c.mcts.time_limit_s = None;
                }),
            ),
        ];
        for (key, change) in cases {
            let mut c = MissionConfig::default();
            change(&mut c);
            let e = c.validate().unwrap_err();
            assert!(e.key.starts_with(key), "expected `{key}`, got {e}");
        }
    }
}
