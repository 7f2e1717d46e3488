//! The drive-to-pose loop over the `hal` traits: localise, control, command, wait on the clock.

use hal::Stamped;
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
    /// The oldest pose the drive steers by, seconds on the rover's clock (now minus the pose's
    /// stamp). Before every velocity command the pose's age is checked; an older pose stops the
    /// drive at once (a zero twist) and no motion is commanded until a fresh pose comes.
    pub pose_max_age_s: f64,
    /// How long a stopped drive waits for a fresh pose before it gives up with
    /// `HalError::Timeout` (lost localisation), seconds on the rover's clock; at least
    /// `pose_max_age_s`.
    pub pose_wait_s: f64,
}

impl Default for DriveConfig {
    fn default() -> Self {
        Self {
            pid: PosePidConfig::default(),
            tolerance: Tolerance::default(),
            timeout_s: 30.0,
            period_s: 0.05,
            pose_max_age_s: 0.2,
            pose_wait_s: 1.0,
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
            ("pose_max_age_s", self.pose_max_age_s),
            ("pose_wait_s", self.pose_wait_s),
        ];
        for (name, value) in positive {
            if !(value.is_finite() && value > 0.0) {
                return Err(ControlError::InvalidConfig(format!(
                    "{name} = {value} must be finite and positive"
                )));
            }
        }
        if self.pose_max_age_s > self.pose_wait_s {
            return Err(ControlError::InvalidConfig(format!(
                "pose_max_age_s = {} must be at most pose_wait_s = {}",
                self.pose_max_age_s, self.pose_wait_s
            )));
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
    /// Times the drive stopped because its pose was older than `pose_max_age_s` (and resumed
    /// when a fresh one came).
    pub stale_stops: usize,
}

/// Reads the pose and returns it once it is fresh: no older than `pose_max_age_s` on the
/// rover's clock. A stale pose stops the drive at once (once per stale spell, counted in
/// `stale_stops`), then the pose is polled every `period_s` (the clock advancing meanwhile)
/// for up to `pose_wait_s`; with no fresh pose by then the result is `HalError::Timeout` on
/// the localisation. A stamp in the future (clock offset) counts as age zero; a non-finite
/// age as stale. Errors of the localisation are returned as they came.
fn fresh_pose<R>(
    rover: &mut R,
    config: &DriveConfig,
    stale_stops: &mut usize,
) -> Result<Pose2, ControlError>
where
    R: OmniDrive + Localization + Clock + ?Sized,
{
    let mut stale_since: Option<f64> = None;
    loop {
        let Stamped {
            value: pose,
            stamp_s,
        } = rover.pose()?;
        if !pose.is_finite() {
            return Err(ControlError::Hal(HalError::InvalidData {
                what: "localisation".to_string(),
                detail: "non-finite pose".to_string(),
            }));
        }
        let now_s = rover.now_s();
        let age_s = (now_s - stamp_s).max(0.0);
        if age_s.is_finite() && age_s <= config.pose_max_age_s {
            if let Some(since) = stale_since {
                tracing::info!(
                    "localisation: a fresh pose after {:.2} s without one; driving on",
                    now_s - since
                );
            }
            return Ok(pose);
        }
        match stale_since {
            None => {
                // Never steer by a stale pose: zero velocity before anything else.
                rover.stop()?;
                *stale_stops += 1;
                tracing::warn!(
                    "localisation: pose is {age_s:.3} s old (pose_max_age_s = {} s); \
                     drive stopped, waiting up to {} s for a fresh pose",
                    config.pose_max_age_s,
                    config.pose_wait_s
                );
                stale_since = Some(now_s);
            }
            Some(since) if now_s - since >= config.pose_wait_s => {
                return Err(ControlError::Hal(HalError::Timeout {
                    what: format!(
                        "localisation (no pose younger than pose_max_age_s = {} s; \
                         the last was {age_s:.3} s old)",
                        config.pose_max_age_s
                    ),
                    // Whole milliseconds: the sum of control periods is not exact.
                    after_s: ((now_s - since) * 1000.0).round() / 1000.0,
                }));
            }
            Some(_) => {}
        }
        rover.wait(config.period_s)?;
    }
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
    let mut stale_stops = 0usize;
    let outcome = loop {
        // The pose is checked for age right before the command it steers.
        let pose = match fresh_pose(rover, config, &mut stale_stops) {
            Ok(pose) => pose,
            Err(e) => break Err(e),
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
                stale_stops,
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
        /// Localisation pauses over `[start, end)` seconds: the last pose is repeated with its
        /// old stamp (a localiser that stopped publishing).
        pause: Option<(f64, f64)>,
        /// The last pose and stamp returned.
        last: Stamped<Pose2>,
        /// The largest age of the pose (now minus the stamp last returned) at a non-zero
        /// velocity command, seconds.
        max_age_at_motion_s: f64,
        /// The largest distance from the last fresh pose travelled during the pause, metres.
        max_drift_m: f64,
        /// (time, twist) of every command and stop.
        log: Vec<(f64, Twist2)>,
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
                pause: None,
                last: Stamped::new(pose, 0.0),
                max_age_at_motion_s: 0.0,
                max_drift_m: 0.0,
                log: Vec::new(),
            }
        }
    }

    impl OmniDrive for Ideal {
        fn command(&mut self, twist: Twist2) -> Result<(), HalError> {
            if twist != Twist2::default() {
                self.max_age_at_motion_s =
                    self.max_age_at_motion_s.max(self.t_s - self.last.stamp_s);
            }
            self.twist = twist;
            self.log.push((self.t_s, twist));
            Ok(())
        }
        fn stop(&mut self) -> Result<(), HalError> {
            self.twist = Twist2::default();
            self.stops += 1;
            self.log.push((self.t_s, Twist2::default()));
            Ok(())
        }
    }

    impl Localization for Ideal {
        fn pose(&mut self) -> Result<Stamped<Pose2>, HalError> {
            self.poses_read += 1;
            if self.fail_pose_after.is_some_and(|n| self.poses_read > n) {
                return Err(HalError::Timeout {
                    what: "localisation".to_string(),
                    after_s: 1.0,
                });
            }
            if self
                .pause
                .is_some_and(|(start, end)| self.t_s >= start && self.t_s < end)
            {
                let held = self.last.value;
                let drift = (self.pose.x_m - held.x_m).hypot(self.pose.y_m - held.y_m);
                self.max_drift_m = self.max_drift_m.max(drift);
                return Ok(self.last);
            }
            self.last = Stamped::new(self.pose, self.t_s);
            Ok(self.last)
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

    /// The velocity in effect at `t_s` (the last command or stop at or before it).
    fn commanded_at(log: &[(f64, Twist2)], t_s: f64) -> Twist2 {
        log.iter()
            .take_while(|(t, _)| *t <= t_s + 1e-9)
            .last()
            .map(|(_, tw)| *tw)
            .unwrap_or_default()
    }

    #[test]
    fn a_localisation_pause_stops_the_drive_within_the_pose_age_and_the_drive_resumes() {
        let mut rover = Ideal::at(Pose2::new(0.0, 0.0, 0.0));
        // Two seconds without a pose, one second into a 1.5 m drive (at 0.25 m/s).
        let (start, end) = (1.0, 3.0);
        rover.pause = Some((start, end));
        let config = DriveConfig {
            pose_wait_s: 3.0,
            ..DriveConfig::default()
        };
        let report = drive_to(&mut rover, Pose2::new(1.5, 0.0, 0.0), &config).unwrap();
        assert!(report.position_error_m <= 0.02, "{report:?}");
        assert_eq!(report.stale_stops, 1, "{report:?}");
        // No motion was commanded on a pose older than pose_max_age_s ...
        assert!(
            rover.max_age_at_motion_s <= config.pose_max_age_s + 1e-9,
            "motion commanded on a pose {:.3} s old",
            rover.max_age_at_motion_s
        );
        // ... the drive was at rest 0.25 s into the pause and until it ended ...
        for k in 0..35 {
            let t = start + 0.25 + 0.05 * f64::from(k);
            assert_eq!(
                commanded_at(&rover.log, t),
                Twist2::default(),
                "at {t:.2} s"
            );
        }
        // ... it was moving before, so the stop was the check's doing ...
        assert!(commanded_at(&rover.log, start - 0.01).vx_mps > 0.1);
        // ... and the rover moved less than 10 cm past the last fresh pose.
        assert!(rover.max_drift_m < 0.10, "{:.3} m", rover.max_drift_m);
        assert!(rover.max_drift_m > 0.0);
        // It drove on after the pause.
        assert!(report.elapsed_s > end, "{report:?}");
    }

    #[test]
    fn a_pause_longer_than_pose_wait_s_is_lost_localisation_and_the_drive_is_stopped() {
        let mut rover = Ideal::at(Pose2::new(0.0, 0.0, 0.0));
        rover.pause = Some((1.0, 10.0));
        let err = drive_to(
            &mut rover,
            Pose2::new(1.5, 0.0, 0.0),
            &DriveConfig::default(),
        )
        .unwrap_err();
        match &err {
            ControlError::Hal(HalError::Timeout { what, after_s }) => {
                assert!(what.contains("pose_max_age_s"), "{err}");
                assert!((1.0..1.1).contains(after_s), "{err}");
            }
            other => panic!("expected lost localisation, got {other:?}"),
        }
        assert!(rover.max_age_at_motion_s <= 0.2 + 1e-9);
        assert!(rover.max_drift_m < 0.10, "{:.3} m", rover.max_drift_m);
        assert_eq!(rover.twist, Twist2::default());
        // Stopped when the pose went stale and again at the end.
        assert_eq!(rover.stops, 2);
    }

    #[test]
    fn the_pose_age_settings_are_validated_by_name() {
        for (age, wait, key) in [
            (f64::NAN, 1.0, "pose_max_age_s"),
            (0.0, 1.0, "pose_max_age_s"),
            (0.2, f64::INFINITY, "pose_wait_s"),
            (1.5, 1.0, "pose_max_age_s"),
        ] {
            let config = DriveConfig {
                pose_max_age_s: age,
                pose_wait_s: wait,
                ..DriveConfig::default()
            };
            let err = config.validate().unwrap_err();
            assert!(err.to_string().contains(key), "{age} {wait}: {err}");
        }
        assert!(DriveConfig::default().validate().is_ok());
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
