//! The errors of pose control.

use hal::{HalError, Pose2};

/// What can go wrong driving to a pose.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ControlError {
    /// The rover's hardware (or simulation) failed; the drive was stopped.
    #[error("drive to pose: {0}")]
    Hal(#[from] HalError),
    /// The target was not reached within the allowed time; the drive was stopped.
    #[error(
        "drive to pose: not within tolerance after {after_s:.2} s \
         (still {position_error_m:.3} m and {heading_error_rad:.3} rad away)"
    )]
    Timeout {
        /// Time spent driving, seconds on the rover's clock.
        after_s: f64,
        /// Distance to the target at the end, metres.
        position_error_m: f64,
        /// Absolute heading error at the end, radians.
        heading_error_rad: f64,
        /// The last pose the localisation reported.
        last_pose: Pose2,
    },
    /// The target pose has a non-finite component.
    #[error("drive to pose: invalid target: {0}")]
    InvalidTarget(String),
    /// Gains, limits, tolerance or timing that cannot work (negative, zero or non-finite).
    #[error("pose controller: invalid configuration: {0}")]
    InvalidConfig(String),
}
