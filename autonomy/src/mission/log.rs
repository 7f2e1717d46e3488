//! What a mission records: one [`StepRecord`] per action, how the mission ended, where the
//! time went, and the final belief ([`MissionLog`]).

use std::sync::Arc;

use hal::{HalError, Pose2};
use perception::PerceptionError;

use studies::mars::{GridPose, MarsAction, MarsBelief};

/// What happened in one action.
#[derive(Debug, Clone, PartialEq)]
pub struct StepRecord {
    /// The action.
    pub action: MarsAction,
    /// Lattice pose before.
    pub from: GridPose,
    /// Lattice pose after.
    pub to: GridPose,
    /// Localised pose when the observation was taken.
    pub observed_from: Pose2,
    /// Rocks registered from the image (camera actions).
    pub rocks: usize,
    /// The UV level read, 0..3 (UV actions).
    pub uv_level: Option<u8>,
    /// Budget left after the action.
    pub remaining: u32,
    /// A degraded observation or a recovered fault, if any.
    pub note: Option<StepNote>,
}

/// Why a frame gave no observation: perception could not use it.
#[derive(Debug, Clone, thiserror::Error)]
pub enum UnusableFrame {
    /// The camera image could not be segmented.
    #[error("image not usable: {0}")]
    Image(Arc<PerceptionError>),
    /// The UV frame's level could not be read.
    #[error("UV frame not usable: {0}")]
    Uv(Arc<PerceptionError>),
}

impl PartialEq for UnusableFrame {
    /// Two are equal when they are of the same sensor and say the same (perception's errors
    /// carry OpenCV's, which cannot be compared).
    fn eq(&self, other: &Self) -> bool {
        matches!(
            (self, other),
            (Self::Image(_), Self::Image(_)) | (Self::Uv(_), Self::Uv(_))
        ) && self.to_string() == other.to_string()
    }
}

/// What went wrong in one action without ending the mission: the budget is paid, the belief is
/// not updated.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StepNote {
    /// The sensor gave no frame after every attempt (a recoverable hardware fault).
    #[error("no observation: {0}")]
    NoObservation(HalError),
    /// A frame came but perception could not use it.
    #[error(transparent)]
    Unusable(#[from] UnusableFrame),
}

/// The hardware failure that ended a mission; the drive was stopped.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum HardwareFailure {
    /// Localisation reported a pose with a non-finite component.
    #[error("localisation: non-finite pose")]
    NonFinitePose,
    /// Localisation or a sensor failed beyond recovery.
    #[error(transparent)]
    Hal(#[from] HalError),
    /// The drive to the start lattice pose failed.
    #[error("driving to the start pose: {0}")]
    DriveToStart(control::ControlError),
    /// The drive to an action's lattice pose failed.
    #[error(
        "driving to cell ({}, {}) facing {} degrees: {error}",
        to.x,
        to.y,
        u32::from(to.heading) * 45
    )]
    Drive {
        /// Where the rover was going.
        to: GridPose,
        /// Why it did not get there.
        error: control::ControlError,
    },
    /// `max_failed_actions` actions in a row gave no usable observation.
    #[error("{0} actions in a row without a usable observation")]
    NoUsableObservation(u32),
}

/// Why a mission ended.
#[derive(Debug, Clone, PartialEq)]
pub enum MissionEnd {
    /// The budget is spent.
    BudgetSpent,
    /// Budget is left but no safe, affordable action exists.
    NoFeasibleAction,
    /// An unrecoverable hardware failure; the drive was stopped.
    HalFailure(HardwareFailure),
}

/// Where the time went.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct MissionTimings {
    /// Wall time planning, seconds.
    pub planning_s: f64,
    /// Wall time in perception, seconds.
    pub perception_s: f64,
    /// Wall time driving (physics, in simulation), seconds.
    pub drive_s: f64,
    /// Wall time capturing frames (rendering, in simulation), seconds.
    pub capture_s: f64,
    /// Rover clock time of the whole mission, seconds.
    pub rover_s: f64,
    /// Wall time of the whole mission, seconds.
    pub wall_s: f64,
}

/// The record of a mission: what it did and what it learned.
#[derive(Debug, Clone)]
pub struct MissionLog {
    /// The lattice pose the mission started from.
    pub start: GridPose,
    /// Every action taken.
    pub steps: Vec<StepRecord>,
    /// Why it ended.
    pub end: MissionEnd,
    /// The final belief.
    pub belief: MarsBelief,
    /// Entropy of the prior belief, nats.
    pub initial_entropy: f64,
    /// Budget spent.
    pub spent: u32,
    /// Rocks known at the end.
    pub rocks_known: usize,
    /// Where the known rocks are, world metres.
    pub rock_positions: Vec<(f64, f64)>,
    /// Where the time went.
    pub timings: MissionTimings,
}

impl MissionLog {
    /// Information gained, nats.
    pub fn info_gain(&self) -> f64 {
        self.initial_entropy - self.belief.total_entropy()
    }
}
