//! Offline evaluation of a recorded run: every recorded frame goes through the executive's
//! perception, registration and belief update (no planning), from the pose recorded with it.

use std::time::Instant;

use autonomy::mission::{perceive_frame, MissionSetup, RockRegistry, UnusableFrame};
use hal::{Pose2, Stamped};
use studies::mars::{GridPose, MarsBelief, Sensor};

use crate::replay::Replay;

/// What happened to one recorded frame.
#[derive(Debug, Clone, PartialEq)]
pub struct EvalStep {
    /// The frame's stamp, seconds.
    pub stamp_s: f64,
    /// The sensor it stands for (UV when the lamp was on).
    pub sensor: Sensor,
    /// The recorded pose it was taken from, if any.
    pub pose: Option<Pose2>,
    /// Rocks registered from it.
    pub rocks: usize,
    /// The UV level read.
    pub uv_level: Option<u8>,
    /// Whether it updated the belief.
    pub used: bool,
    /// Why not, if it did not.
    pub note: Option<EvalNote>,
}

/// Why a recorded frame did not update the belief.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EvalNote {
    /// The log has no pose before the frame.
    #[error("no pose recorded before the frame")]
    NoPose,
    /// The recorded pose lies outside the mission's map.
    #[error("pose ({x_m:.3} m, {y_m:.3} m) is off the map")]
    OffMap {
        /// Recorded x, metres.
        x_m: f64,
        /// Recorded y, metres.
        y_m: f64,
    },
    /// Perception could not use the frame.
    #[error(transparent)]
    Unusable(#[from] UnusableFrame),
}

/// The result of evaluating a recorded run.
#[derive(Debug, Clone)]
pub struct EvalReport {
    /// Every frame in order.
    pub steps: Vec<EvalStep>,
    /// The belief rebuilt from the frames.
    pub belief: MarsBelief,
    /// Entropy of the prior belief, nats.
    pub initial_entropy: f64,
    /// Rocks known at the end.
    pub rocks_registered: usize,
    /// Wall time of the evaluation, seconds.
    pub wall_s: f64,
}

impl EvalReport {
    /// Frames that updated the belief.
    pub fn frames_used(&self) -> usize {
        self.steps.iter().filter(|s| s.used).count()
    }

    /// Information gained, nats.
    pub fn info_gain(&self) -> f64 {
        self.initial_entropy - self.belief.total_entropy()
    }
}

/// The lattice pose that contains a world pose, if it is on the map.
pub fn lattice_of(setup: &MissionSetup, pose: Pose2) -> Option<GridPose> {
    let c = setup.config.cell_size_m;
    let (x, y) = ((pose.x_m / c).floor(), (pose.y_m / c).floor());
    let (g, h) = (
        setup.setting.config.grid_cells as f64,
        setup.setting.config.rows() as f64,
    );
    if !(x >= 0.0 && y >= 0.0 && x < g && y < h) {
        return None;
    }
    let heading =
        ((pose.theta_rad / std::f64::consts::FRAC_PI_4).round() as i32).rem_euclid(8) as u8;
    Some(GridPose {
        x: x as i32,
        y: y as i32,
        heading,
    })
}

/// Feeds every remaining frame of `replay` through perception and the belief update.
pub fn evaluate(replay: &mut Replay, setup: &MissionSetup) -> EvalReport {
    let wall = Instant::now();
    let mut belief = setup.setting.prior_belief();
    let initial_entropy = belief.total_entropy();
    let mut registry = RockRegistry::new();
    let mut steps = Vec::new();
    while let Some(rec) = replay.next_recorded() {
        let sensor = if rec.uv_on {
            Sensor::Uv
        } else {
            Sensor::Camera
        };
        let mut step = EvalStep {
            stamp_s: rec.frame.stamp_s,
            sensor,
            pose: rec.pose.map(|p| p.value),
            rocks: 0,
            uv_level: None,
            used: false,
            note: None,
        };
        let Some(Stamped { value: pose, .. }) = rec.pose else {
            step.note = Some(EvalNote::NoPose);
            steps.push(step);
            continue;
        };
        let Some(lattice) = lattice_of(setup, pose) else {
            step.note = Some(EvalNote::OffMap {
                x_m: pose.x_m,
                y_m: pose.y_m,
            });
            steps.push(step);
            continue;
        };
        match perceive_frame(setup, &mut registry, sensor, &rec.frame, pose, lattice) {
            Ok(p) => {
                step.rocks = p.rocks;
                step.uv_level = p.uv_level;
                if let Some(obs) = p.observation {
                    belief.update(&obs, &setup.setting.model, &setup.setting.footprints);
                    step.used = true;
                }
            }
            Err(unusable) => step.note = Some(unusable.into()),
        }
        steps.push(step);
    }
    EvalReport {
        steps,
        belief,
        initial_entropy,
        rocks_registered: registry.len(),
        wall_s: wall.elapsed().as_secs_f64(),
    }
}
