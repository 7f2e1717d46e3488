//! The drive-to-pose loop over the `hal` traits: localise, control, command, wait on the clock.

use hal::{wrap_angle_rad, Clock, HalError, Localization, OmniDrive, Pose2};
use serde::{Deserialize, Serialize};

use crate::error::ControlError;
use crate::pid::{PosePid, PosePidConfig};

/// How close to the target counts as arrived.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Tolerance {
    /// Largest distance to the target position, metres.
    pub position_m: f64,
    /// Largest absolute heading error, radians.
    pub heading_rad: f64,
}

impl Default for Tolerance {
    /// 2 cm and 2 degrees.
    fn default() -> Self {
        Self {
            position_m: 0.02,
            heading_rad: 2f64.to_radians(),
        }
    }
}

impl Tolerance {
    /// True when `current` is within the tolerance of `target`.
    pub fn contains(&self, current: Pose2, target: Pose2) -> bool {
        let (distance_m, heading_rad) = pose_error(current, target);
        distance_m <= self.position_m && heading_rad <= self.heading_rad
    }
}

/// Everything [`drive_to`] needs besides the rover and the target.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DriveConfig {
    /// The controller's gains and limits.
    pub pid: PosePidConfig,
    /// When the target counts as reached.
    pub tolerance: Tolerance,
    /// Give up after this long on the rover's clock, seconds.
    pub timeout_s: f64,
    /// Control period: the time waited between commands, seconds.
    pub period_s: f64,
}

impl Default for DriveConfig {
    fn default() -> Self {
        Self {
            pid: PosePidConfig::default(),
            tolerance: Tolerance::default(),
            timeout_s: 30.0,
            period_s: 0.05,
        }
    }
}

impl DriveConfig {
    /// Checks gains, tolerance and timing.
    pub fn validate(&self) -> Result<(), ControlError> {
        self.pid.validate()?;
        let positive = [
            ("tolerance.position_m", self.tolerance.position_m),
            ("tolerance.heading_rad", self.tolerance.heading_rad),
            ("timeout_s", self.timeout_s),
            ("period_s", self.period_s),
        ];
        for (name, value) in positive {
            if !(value.is_finite() && value > 0.0) {
                return Err(ControlError::InvalidConfig(format!(
                    "{name} = {value} must be finite and positive"
                )));
            }
        }
        Ok(())
    }
}

/// How a successful drive ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DriveReport {
    /// The last pose the localisation reported (within tolerance of the target).
    pub final_pose: Pose2,
    /// Its distance to the target, metres.
    pub position_error_m: f64,
    /// Its absolute heading error, radians.
    pub heading_error_rad: f64,
    /// Time the drive took on the rover's clock, seconds.
    pub elapsed_s: f64,
    /// Number of velocity commands sent.
    pub commands: usize,
}

/// Distance and absolute wrapped heading difference between two poses.
fn pose_error(current: Pose2, target: Pose2) -> (f64, f64) {
    (
        (target.x_m - current.x_m).hypot(target.y_m - current.y_m),
        wrap_angle_rad(target.theta_rad - current.theta_rad).abs(),
    )
}

/// Drives the rover to `target` (world frame): every `period_s` it reads the pose, steps a fresh
/// [`PosePid`] and commands the twist, then waits on the rover's clock (so a simulation advances
/// its physics), until the reported pose is within the tolerance or `timeout_s` has passed. The
/// drive is stopped at the end in every case; a HAL error is returned as it came (after trying to
/// stop), a timeout as [`ControlError::Timeout`].
pub fn drive_to<R>(
    rover: &mut R,
    target: Pose2,
    config: &DriveConfig,
) -> Result<DriveReport, ControlError>
where
    R: OmniDrive + Localization + Clock + ?Sized,
{
    config.validate()?;
    if !target.is_finite() {
        return Err(ControlError::InvalidTarget(format!(
            "non-finite target pose ({}, {}, {})",
            target.x_m, target.y_m, target.theta_rad
        )));
    }
    let target = Pose2::new(target.x_m, target.y_m, target.theta_rad);
    let mut pid = PosePid::new(config.pid)?;
    let start_s = rover.now_s();
    let mut commands = 0usize;
    let outcome = loop {
        let pose = match rover.pose() {
            Ok((pose, _stamp)) if pose.is_finite() => pose,
            Ok(_) => {
                break Err(ControlError::Hal(HalError::InvalidData {
                    what: "localisation".to_string(),
                    detail: "non-finite pose".to_string(),
                }))
            }
            Err(e) => break Err(e.into()),
        };
        let (position_error_m, heading_error_rad) = pose_error(pose, target);
        let elapsed_s = rover.now_s() - start_s;
        if config.tolerance.contains(pose, target) {
            break Ok(DriveReport {
                final_pose: pose,
                position_error_m,
                heading_error_rad,
                elapsed_s,
                commands,
            });
        }
        if elapsed_s >= config.timeout_s {
            break Err(ControlError::Timeout {
                after_s: elapsed_s,
                position_error_m,
                heading_error_rad,
                last_pose: pose,
            });
        }
        let twist = pid.step(pose, target, config.period_s);
        if let Err(e) = rover.command(twist) {
            break Err(e.into());
        }
        commands += 1;
        if let Err(e) = rover.wait(config.period_s) {
            break Err(e.into());
        }
    };
    let stopped = rover.stop();
    match (&outcome, stopped) {
        (Ok(report), Err(e)) => {
            tracing::warn!(
                ?report,
                "reached the target but the drive did not stop: {e}"
            );
            Err(e.into())
        }
        (Err(e), Err(stop_error)) => {
            tracing::warn!("drive to pose failed ({e}) and so did stopping: {stop_error}");
            outcome
        }
        _ => outcome,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use hal::Twist2;

    /// A perfect omni-directional rover: integrates the commanded body twist exactly.
    struct Ideal {
        pose: Pose2,
        twist: Twist2,
        t_s: f64,
        stops: usize,
        fail_pose_after: Option<usize>,
        poses_read: usize,
    }

    impl Ideal {
        fn at(pose: Pose2) -> Self {
            Self {
                pose,
                twist: Twist2::default(),
                t_s: 0.0,
                stops: 0,
                fail_pose_after: None,
                poses_read: 0,
            }
        }
    }

    impl OmniDrive for Ideal {
        fn command(&mut self, twist: Twist2) -> Result<(), HalError> {
            self.twist = twist;
            Ok(())
        }
        fn stop(&mut self) -> Result<(), HalError> {
            self.twist = Twist2::default();
            self.stops += 1;
            Ok(())
        }
    }

    impl Localization for Ideal {
        fn pose(&mut self) -> Result<(Pose2, f64), HalError> {
            self.poses_read += 1;
            if self.fail_pose_after.is_some_and(|n| self.poses_read > n) {
                return Err(HalError::Timeout {
                    what: "localisation".to_string(),
                    after_s: 1.0,
                });
            }
            Ok((self.pose, self.t_s))
        }
    }

    impl Clock for Ideal {
        fn now_s(&self) -> f64 {
            self.t_s
        }
        fn wait(&mut self, dt_s: f64) -> Result<(), HalError> {
            let n = 10;
            let h = dt_s / n as f64;
            for _ in 0..n {
                let (s, c) = self.pose.theta_rad.sin_cos();
                let t = self.twist;
                self.pose = Pose2::new(
                    self.pose.x_m + h * (c * t.vx_mps - s * t.vy_mps),
                    self.pose.y_m + h * (s * t.vx_mps + c * t.vy_mps),
                    self.pose.theta_rad + h * t.wz_radps,
                );
            }
            self.t_s += dt_s;
            Ok(())
        }
    }

    #[test]
    fn an_ideal_rover_reaches_a_turned_diagonal_target_and_is_stopped() {
        let mut rover = Ideal::at(Pose2::new(1.0, 1.0, 0.3));
        let target = Pose2::new(1.3, 0.8, 0.3 - std::f64::consts::FRAC_PI_4);
        let report = drive_to(&mut rover, target, &DriveConfig::default()).unwrap();
        assert!(report.position_error_m <= 0.02 && report.heading_error_rad <= 2f64.to_radians());
        assert_eq!(rover.stops, 1);
        assert_eq!(rover.twist, Twist2::default());
        // 0.36 m at up to 0.25 m/s, then the exponential approach: a few seconds, not thirty.
        assert!(
            report.elapsed_s > 1.4 && report.elapsed_s < 5.0,
            "{report:?}"
        );
    }

    #[test]
    fn a_short_timeout_is_reported_with_the_remaining_error() {
        let mut rover = Ideal::at(Pose2::new(0.0, 0.0, 0.0));
        let config = DriveConfig {
            timeout_s: 1.0,
            ..DriveConfig::default()
        };
        match drive_to(&mut rover, Pose2::new(2.0, 0.0, 0.0), &config) {
            Err(ControlError::Timeout {
                after_s,
                position_error_m,
                ..
            }) => {
                assert!((after_s - 1.0).abs() < 0.051, "{after_s}");
                // At most 0.25 m/s for one second.
                assert!(position_error_m >= 1.75 - 1e-9, "{position_error_m}");
            }
            other => panic!("expected a timeout, got {other:?}"),
        }
        assert_eq!(rover.stops, 1);
    }

    #[test]
    fn hal_errors_propagate_and_the_drive_is_stopped() {
        let mut rover = Ideal::at(Pose2::new(0.0, 0.0, 0.0));
        rover.fail_pose_after = Some(3);
        let err = drive_to(
            &mut rover,
            Pose2::new(1.0, 0.0, 0.0),
            &DriveConfig::default(),
        )
        .unwrap_err();
        assert!(
            matches!(err, ControlError::Hal(HalError::Timeout { .. })),
            "{err}"
        );
        assert_eq!(rover.stops, 1);
    }

    #[test]
    fn bad_targets_and_configurations_are_errors_before_moving() {
        let mut rover = Ideal::at(Pose2::default());
        let nan = Pose2 {
            x_m: f64::INFINITY,
            y_m: 0.0,
            theta_rad: 0.0,
        };
        assert!(matches!(
            drive_to(&mut rover, nan, &DriveConfig::default()),
            Err(ControlError::InvalidTarget(_))
        ));
        let config = DriveConfig {
            period_s: 0.0,
            ..DriveConfig::default()
        };
        let err = drive_to(&mut rover, Pose2::new(1.0, 0.0, 0.0), &config).unwrap_err();
        assert!(err.to_string().contains("period_s"), "{err}");
        assert_eq!(rover.poses_read, 0);
    }
}
