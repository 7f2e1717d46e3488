//! The errors of pose control.

use hal::{HalError, Pose2};

/// What can go wrong driving to a pose.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ControlError {
    /// The rover's hardware (or simulation) failed; the drive was stopped.
    #[error("drive to pose: {0}")]
    Hal(HalError),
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

// Not `#[from]`: that would also make the HAL error the variant's `source`, and a report of the
// whole chain would then print its message twice.
impl From<HalError> for ControlError {
    fn from(e: HalError) -> Self {
        Self::Hal(e)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::error::Error as _;

    #[test]
    fn a_hal_failure_is_told_once_in_the_message_and_not_again_as_its_source() {
        let e = ControlError::from(HalError::Timeout {
            what: "localisation".into(),
            after_s: 0.5,
        });
        assert_eq!(
            e.to_string(),
            "drive to pose: localisation: nothing received within 0.5 s"
        );
        assert!(e.source().is_none());
    }
}
