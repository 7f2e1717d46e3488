//! `control::drive_to` on the simulated rover: every motion primitive of the rover experiment
//! (forward step, diagonal +-45, rotate +-90), with and without wheel slip, and the error paths.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::needless_range_loop)]

use std::f64::consts::{FRAC_1_SQRT_2, FRAC_PI_2, FRAC_PI_4};

use control::{drive_to, ControlError, DriveConfig};
use hal::Stamped;
use hal::{body_to_world, wrap_angle_rad, Clock, HalError, Pose2};
use rand::SeedableRng;
use simrover::{MarsLab, SimConfig};

/// A motion primitive: the target relative to the start pose (forward, left, turn).
const PRIMITIVES: [(&str, f64, f64, f64); 5] = [
    ("forward", 0.3, 0.0, 0.0),
    (
        "diagonal +45",
        0.3 * FRAC_1_SQRT_2,
        0.3 * FRAC_1_SQRT_2,
        FRAC_PI_4,
    ),
    (
        "diagonal -45",
        0.3 * FRAC_1_SQRT_2,
        -0.3 * FRAC_1_SQRT_2,
        -FRAC_PI_4,
    ),
    ("rotate +90", 0.0, 0.0, FRAC_PI_2),
    ("rotate -90", 0.0, 0.0, -FRAC_PI_2),
];

fn target_of(start: Pose2, (dx, dy, dtheta): (f64, f64, f64)) -> Pose2 {
    let (x, y) = body_to_world(start, dx, dy);
    Pose2::new(x, y, start.theta_rad + dtheta)
}

fn run_primitives(slip: bool, seed: u64) -> f64 {
    let mut config = SimConfig::default();
    config.slip.enabled = slip;
    let mut lab = MarsLab::new(config, seed).unwrap();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let drive = DriveConfig::default();
    let mut slowest_s: f64 = 0.0;
    for trial in 0..4 {
        for &(name, dx, dy, dtheta) in &PRIMITIVES {
            let start = lab.sample_free_pose(&mut rng, 0.8).unwrap();
            lab.teleport(start).unwrap();
            let target = target_of(start, (dx, dy, dtheta));
            let t0 = lab.now_s();
            let report = drive_to(&mut lab, target, &drive)
                .unwrap_or_else(|e| panic!("{name}, trial {trial}, slip {slip}: {e}"));
            // Let the stopped rover come to rest, then compare the TRUE pose with the target:
            // localisation noise (3 mm, 0.17 degrees) and the braking distance come on top of
            // the 2 cm / 2 degree tolerance the controller saw.
            lab.wait(0.5).unwrap();
            let truth = lab.true_pose();
            let position_error = (truth.x_m - target.x_m).hypot(truth.y_m - target.y_m);
            let heading_error = wrap_angle_rad(truth.theta_rad - target.theta_rad).abs();
            assert!(
                position_error < 0.03,
                "{name}, trial {trial}, slip {slip}: {position_error} m"
            );
            assert!(
                heading_error < 3f64.to_radians(),
                "{name}, trial {trial}, slip {slip}: {heading_error} rad"
            );
            assert!(
                report.position_error_m <= 0.02 && report.heading_error_rad <= 2f64.to_radians()
            );
            assert!(report.elapsed_s < 8.0, "{name}: {report:?}");
            assert!((lab.now_s() - t0 - report.elapsed_s - 0.5).abs() < 1e-9);
            slowest_s = slowest_s.max(report.elapsed_s);
        }
    }
    assert_eq!(lab.collisions(), 0);
    slowest_s
}

#[test]
fn every_motion_primitive_reaches_its_target_without_slip() {
    let slowest = run_primitives(false, 21);
    eprintln!("slowest primitive without slip: {slowest:.2} s");
}

#[test]
fn every_motion_primitive_reaches_its_target_with_slip() {
    let slowest = run_primitives(true, 22);
    eprintln!("slowest primitive with slip: {slowest:.2} s");
}

#[test]
fn slip_makes_the_open_loop_motion_fall_short_and_the_loop_makes_up_for_it() {
    // Open loop: one second at 0.2 m/s falls short by the slip factor (0.8 to 1.0).
    let mut config = SimConfig::default();
    config.slip.enabled = true;
    config.slip.scale = [0.8, 0.8];
    config.slip.drift_std = 0.0;
    let mut lab = MarsLab::new(config, 23).unwrap();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(23);
    let start = lab.sample_free_pose(&mut rng, 1.0).unwrap();
    lab.teleport(start).unwrap();
    use hal::OmniDrive;
    lab.command(hal::Twist2 {
        vx_mps: 0.2,
        vy_mps: 0.0,
        wz_radps: 0.0,
    })
    .unwrap();
    lab.wait(2.0).unwrap();
    lab.stop().unwrap();
    let p = lab.true_pose();
    let d = (p.x_m - start.x_m).hypot(p.y_m - start.y_m);
    assert!((d - 0.8 * 0.381).abs() < 0.002, "{d}");
    // Closed loop: the same slip, the target reached.
    let start = lab.sample_free_pose(&mut rng, 1.0).unwrap();
    lab.teleport(start).unwrap();
    let target = target_of(start, (0.3, 0.0, 0.0));
    drive_to(&mut lab, target, &DriveConfig::default()).unwrap();
    let p = lab.true_pose();
    assert!((p.x_m - target.x_m).hypot(p.y_m - target.y_m) < 0.03);
}

#[test]
fn a_stalled_drive_surfaces_as_a_hal_fault_and_the_rover_is_stopped() {
    let mut config = SimConfig::default();
    config.faults.drive_stall_probability = 0.05;
    let mut lab = MarsLab::new(config, 24).unwrap();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(24);
    let start = lab.sample_free_pose(&mut rng, 1.0).unwrap();
    lab.teleport(start).unwrap();
    let err = drive_to(
        &mut lab,
        target_of(start, (0.3, 0.0, 0.0)),
        &DriveConfig::default(),
    )
    .unwrap_err();
    assert!(
        matches!(err, ControlError::Hal(HalError::Fault { .. })),
        "{err}"
    );
    lab.wait(1.0).unwrap();
    let t = lab.true_twist();
    assert_eq!((t.vx_mps, t.vy_mps, t.wz_radps), (0.0, 0.0, 0.0));
}

#[test]
fn a_target_behind_a_wall_times_out_with_the_remaining_error() {
    let mut lab = MarsLab::new(SimConfig::default(), 25).unwrap();
    let mut placed = None;
    for y10 in 10..60 {
        let pose = Pose2::new(0.9, f64::from(y10) / 10.0, 0.0);
        if lab.teleport(pose).is_ok() && lab.clearance_m(pose) > 0.4 {
            placed = Some(pose);
            break;
        }
    }
    let start = placed.unwrap();
    let config = DriveConfig {
        timeout_s: 6.0,
        ..DriveConfig::default()
    };
    let err = drive_to(&mut lab, Pose2::new(-0.5, start.y_m, 0.0), &config).unwrap_err();
    match err {
        ControlError::Timeout {
            after_s,
            position_error_m,
            ..
        } => {
            assert!((6.0..6.1).contains(&after_s), "{after_s}");
            // Held at x = 0.4 m by the wall, 0.9 m short of the target.
            assert!((position_error_m - 0.9).abs() < 0.03, "{position_error_m}");
        }
        other => panic!("{other}"),
    }
    assert_eq!(lab.collisions(), 1);
}

/// The simulated rover with its localisation paused over `[start, end)` seconds of simulated
/// time: the last pose is repeated with its old stamp, as from a localiser that stopped
/// publishing. It watches the true motion while the pose is stale.
struct PausedLocalisation {
    lab: MarsLab,
    pause: (f64, f64),
    last: Option<Stamped<Pose2>>,
    /// The true pose when the last fresh pose was read.
    last_fresh_truth: Option<Pose2>,
    /// The largest distance the rover truly travelled from there while the pose was stale.
    max_drift_m: f64,
    /// The twist last commanded.
    commanded: hal::Twist2,
    /// (time, commanded planar speed, true planar speed) after every wait during the pause.
    speeds: Vec<(f64, f64, f64)>,
    /// Non-zero commands issued on a pose older than 0.2 s.
    stale_motion_commands: usize,
}

impl PausedLocalisation {
    fn paused(&self) -> bool {
        let t = self.lab.now_s();
        t >= self.pause.0 && t < self.pause.1
    }
}

impl hal::Localization for PausedLocalisation {
    fn pose(&mut self) -> Result<Stamped<Pose2>, HalError> {
        if self.paused() {
            if let Some(last) = self.last {
                return Ok(last);
            }
        }
        let fresh = self.lab.pose()?;
        self.last = Some(fresh);
        self.last_fresh_truth = Some(self.lab.true_pose());
        Ok(fresh)
    }
}

impl hal::OmniDrive for PausedLocalisation {
    fn command(&mut self, twist: hal::Twist2) -> Result<(), HalError> {
        let age = self.last.map_or(0.0, |p| p.age_s(self.lab.now_s()));
        if twist != hal::Twist2::default() && age > 0.2 + 1e-9 {
            self.stale_motion_commands += 1;
        }
        self.commanded = twist;
        self.lab.command(twist)
    }
    fn stop(&mut self) -> Result<(), HalError> {
        self.commanded = hal::Twist2::default();
        self.lab.stop()
    }
}

impl Clock for PausedLocalisation {
    fn now_s(&self) -> f64 {
        self.lab.now_s()
    }
    fn wait(&mut self, dt_s: f64) -> Result<(), HalError> {
        self.lab.wait(dt_s)?;
        if self.paused() {
            let truth = self.lab.true_pose();
            if let Some(from) = self.last_fresh_truth {
                let d = (truth.x_m - from.x_m).hypot(truth.y_m - from.y_m);
                self.max_drift_m = self.max_drift_m.max(d);
            }
            let v = self.lab.true_twist();
            let c = self.commanded;
            self.speeds.push((
                self.lab.now_s(),
                c.vx_mps.hypot(c.vy_mps),
                v.vx_mps.hypot(v.vy_mps),
            ));
        }
        Ok(())
    }
}

#[test]
fn a_two_second_localisation_pause_stops_the_simulated_rover_and_the_drive_resumes() {
    let mut lab = MarsLab::new(SimConfig::default(), 26).unwrap();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(26);
    let start = lab.sample_free_pose(&mut rng, 1.0).unwrap();
    lab.teleport(start).unwrap();
    let t0 = lab.now_s();
    // Half a second into a 0.6 m drive, localisation pauses for two seconds.
    let pause = (t0 + 0.5, t0 + 2.5);
    let mut rover = PausedLocalisation {
        lab,
        pause,
        last: None,
        last_fresh_truth: None,
        max_drift_m: 0.0,
        commanded: hal::Twist2::default(),
        speeds: Vec::new(),
        stale_motion_commands: 0,
    };
    let config = DriveConfig {
        pose_wait_s: 3.0,
        ..DriveConfig::default()
    };
    let target = target_of(start, (0.6, 0.0, 0.0));
    let report = drive_to(&mut rover, target, &config).unwrap();
    assert_eq!(report.stale_stops, 1, "{report:?}");
    assert_eq!(rover.stale_motion_commands, 0);
    // Moving when the pause began; zero velocity commanded from 0.25 s into it, and the rover
    // at rest once it braked, until the pause ended.
    assert!(
        rover
            .speeds
            .first()
            .is_some_and(|&(_, c, v)| c > 0.1 && v > 0.1),
        "{:?}",
        rover.speeds
    );
    for &(t, commanded, truth) in &rover.speeds {
        if t >= pause.0 + 0.25 - 1e-9 {
            assert_eq!(
                commanded,
                0.0,
                "commanded at {:.2} s into the pause",
                t - pause.0
            );
        }
        if t >= pause.0 + 1.0 {
            assert!(
                truth < 1e-6,
                "{truth} m/s at {:.2} s into the pause",
                t - pause.0
            );
        }
    }
    eprintln!(
        "pause: moved {:.3} m past the last fresh pose; {report:?}",
        rover.max_drift_m
    );
    assert!(
        rover.max_drift_m < 0.10,
        "moved {:.3} m past the last fresh pose",
        rover.max_drift_m
    );
    assert!(
        report.elapsed_s > 2.5 && report.position_error_m <= 0.02,
        "{report:?}"
    );
}

#[test]
fn a_localisation_pause_longer_than_pose_wait_s_ends_the_drive_as_lost_localisation() {
    let mut lab = MarsLab::new(SimConfig::default(), 27).unwrap();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(27);
    let start = lab.sample_free_pose(&mut rng, 1.0).unwrap();
    lab.teleport(start).unwrap();
    let t0 = lab.now_s();
    let mut rover = PausedLocalisation {
        lab,
        pause: (t0 + 0.5, t0 + 100.0),
        last: None,
        last_fresh_truth: None,
        max_drift_m: 0.0,
        commanded: hal::Twist2::default(),
        speeds: Vec::new(),
        stale_motion_commands: 0,
    };
    let err = drive_to(
        &mut rover,
        target_of(start, (0.6, 0.0, 0.0)),
        &DriveConfig::default(),
    )
    .unwrap_err();
    assert!(
        matches!(&err, ControlError::Hal(HalError::Timeout { what, .. }) if what.contains("pose_max_age_s")),
        "{err}"
    );
    assert_eq!(rover.stale_motion_commands, 0);
    assert!(rover.max_drift_m < 0.10, "{:.3} m", rover.max_drift_m);
    rover.lab.wait(0.5).unwrap();
    let t = rover.lab.true_twist();
    assert_eq!((t.vx_mps, t.vy_mps, t.wz_radps), (0.0, 0.0, 0.0));
}
