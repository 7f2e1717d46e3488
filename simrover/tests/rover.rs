//! The hal traits on the simulated rover: drive dynamics, collisions, the clock, localisation
//! noise, bad commands and injected faults.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::needless_range_loop)]

use hal::Stamped;
use hal::{ArmCamera, Clock, HalError, Localization, OmniDrive, Pose2, Twist2, UvLamp};
use rand::SeedableRng;
use simrover::{FaultConfig, MarsLab, SimConfig, SimError};

fn open_lab(config: SimConfig, seed: u64, clearance_m: f64) -> MarsLab {
    let mut lab = MarsLab::new(config, seed).unwrap();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let pose = lab.sample_free_pose(&mut rng, clearance_m).unwrap();
    lab.teleport(pose).unwrap();
    lab
}

#[test]
fn a_forward_command_moves_the_rover_by_speed_times_time_less_the_acceleration_ramp() {
    let mut lab = open_lab(SimConfig::default(), 1, 1.0);
    let start = lab.true_pose();
    lab.command(Twist2 {
        vx_mps: 0.2,
        vy_mps: 0.0,
        wz_radps: 0.0,
    })
    .unwrap();
    lab.wait(2.0).unwrap();
    let end = lab.true_pose();
    let d = (end.x_m - start.x_m).hypot(end.y_m - start.y_m);
    // 0.2 m/s for 2 s, less the ramp at 1 m/s^2 (0.2^2 / 2), plus half a 0.01 s step of the
    // explicit velocity update: 0.4 - 0.02 + 0.001 = 0.381 m.
    assert!((d - 0.381).abs() < 0.001, "{d}");
    // Along the heading.
    let along = (end.x_m - start.x_m) * start.theta_rad.cos()
        + (end.y_m - start.y_m) * start.theta_rad.sin();
    assert!((along - d).abs() < 1e-3);
    assert!((lab.now_s() - 2.0).abs() < 1e-12);
    assert_eq!(lab.collisions(), 0);
}

#[test]
fn sideways_and_turning_commands_follow_rep103_and_the_limits() {
    let mut lab = open_lab(SimConfig::default(), 2, 1.0);
    let start = lab.true_pose();
    // Left, at more than the top speed and yaw rate: saturated to 0.35 m/s and 1.2 rad/s.
    lab.command(Twist2 {
        vx_mps: 0.0,
        vy_mps: 1.0,
        wz_radps: 0.0,
    })
    .unwrap();
    lab.wait(1.0).unwrap();
    let p = lab.true_pose();
    let (s, c) = start.theta_rad.sin_cos();
    let left = -(p.x_m - start.x_m) * s + (p.y_m - start.y_m) * c;
    let expected = 0.35 - 0.35 * 0.35 / 2.0 + 0.35 * 0.005;
    assert!((left - expected).abs() < 0.001, "{left} vs {expected}");
    lab.stop().unwrap();
    lab.wait(1.0).unwrap();
    let before = lab.true_pose().theta_rad;
    lab.command(Twist2 {
        vx_mps: 0.0,
        vy_mps: 0.0,
        wz_radps: 5.0,
    })
    .unwrap();
    lab.wait(1.0).unwrap();
    let turned = hal::wrap_angle_rad(lab.true_pose().theta_rad - before);
    // 1.2 rad/s for 1 s, less the ramp at 4 rad/s^2 (1.2^2 / 8), plus half a 0.01 s step of
    // the explicit velocity update: 1.2 - 0.18 + 0.006 = 1.026 rad.
    assert!((turned - 1.026).abs() < 0.001, "{turned}");
}

#[test]
fn driving_into_a_wall_is_one_collision_and_the_wall_holds() {
    let mut lab = MarsLab::new(SimConfig::default(), 3).unwrap();
    // Near the west wall (x = 0.1 m), facing it.
    let mut placed = None;
    for y10 in 10..60 {
        let pose = Pose2::new(0.8, f64::from(y10) / 10.0, std::f64::consts::PI);
        if lab.teleport(pose).is_ok() && lab.clearance_m(pose) > 0.3 {
            placed = Some(pose);
            break;
        }
    }
    assert!(placed.is_some());
    assert_eq!(lab.collisions(), 0);
    lab.command(Twist2 {
        vx_mps: 0.3,
        vy_mps: 0.0,
        wz_radps: 0.0,
    })
    .unwrap();
    lab.wait(5.0).unwrap();
    assert_eq!(lab.collisions(), 1);
    assert!(lab.stats().contact_steps > 100);
    // The body's back edge is 0.3 m behind its centre; the wall's face is at x = 0.1 m.
    let x = lab.true_pose().x_m;
    assert!(x > 0.1 + 0.3 - 0.01 && x < 0.1 + 0.3 + 0.01, "{x}");
}

#[test]
fn waiting_advances_simulated_time_exactly_and_rejects_bad_durations() {
    let mut lab = MarsLab::new(SimConfig::default(), 4).unwrap();
    for _ in 0..7 {
        lab.wait(0.013).unwrap();
    }
    assert!((lab.now_s() - 0.091).abs() < 1e-12);
    // 0.091 s of 0.01 s steps: 9 steps taken, the remainder carried over.
    assert_eq!(lab.stats().physics_steps, 9);
    for bad in [f64::NAN, -1.0, f64::INFINITY, 1.0e6] {
        assert!(
            matches!(lab.wait(bad), Err(HalError::InvalidCommand { .. })),
            "{bad}"
        );
    }
}

#[test]
fn a_non_finite_command_is_an_invalid_command_and_changes_nothing() {
    let mut lab = open_lab(SimConfig::default(), 5, 1.0);
    let start = lab.true_pose();
    let err = lab
        .command(Twist2 {
            vx_mps: f64::NAN,
            vy_mps: 0.0,
            wz_radps: 0.0,
        })
        .unwrap_err();
    assert!(matches!(err, HalError::InvalidCommand { .. }), "{err}");
    lab.wait(1.0).unwrap();
    assert_eq!(lab.true_pose(), start);
}

#[test]
fn poses_outside_the_arena_or_in_an_obstacle_are_rejected() {
    let mut lab = MarsLab::new(SimConfig::default(), 6).unwrap();
    let outside = lab.teleport(Pose2::new(25.0, 3.0, 0.0)).unwrap_err();
    assert!(matches!(outside, SimError::InvalidPose(_)));
    assert!(outside.to_string().contains("arena"), "{outside}");
    // The support structure at (4.0, 2.3).
    let inside = lab.teleport(Pose2::new(4.0, 2.3, 0.0)).unwrap_err();
    assert!(inside.to_string().contains("support"), "{inside}");
    let nan = lab.teleport(Pose2::new(f64::NAN, 1.0, 0.0)).unwrap_err();
    assert!(nan.to_string().contains("finite"), "{nan}");
}

#[test]
fn localisation_noise_has_the_configured_standard_deviation() {
    let mut config = SimConfig::default();
    config.localization.position_std_m = 0.01;
    config.localization.heading_std_rad = 0.02;
    let mut lab = open_lab(config, 7, 0.5);
    let truth = lab.true_pose();
    let n = 4000;
    let (mut sx, mut sxx, mut stt) = (0.0, 0.0, 0.0);
    for _ in 0..n {
        let Stamped {
            value: p,
            stamp_s: stamp,
        } = lab.pose().unwrap();
        assert_eq!(stamp, lab.now_s());
        let ex = p.x_m - truth.x_m;
        sx += ex;
        sxx += ex * ex;
        stt += hal::wrap_angle_rad(p.theta_rad - truth.theta_rad).powi(2);
    }
    let mean = sx / n as f64;
    let sd = (sxx / n as f64 - mean * mean).sqrt();
    let sd_theta = (stt / n as f64).sqrt();
    assert!(mean.abs() < 0.0005, "{mean}");
    assert!((sd - 0.01).abs() < 0.0006, "{sd}");
    assert!((sd_theta - 0.02).abs() < 0.0012, "{sd_theta}");
}

#[test]
fn the_same_seed_gives_the_same_run() {
    let run = || {
        let mut config = SimConfig::default();
        config.slip.enabled = true;
        config.faults = FaultConfig::typical();
        let mut lab = open_lab(config, 8, 1.0);
        let mut trace = Vec::new();
        for k in 0..20 {
            let _ = lab.command(Twist2 {
                vx_mps: 0.1,
                vy_mps: 0.05 * f64::from(k % 3),
                wz_radps: 0.2,
            });
            lab.wait(0.1).unwrap();
            trace.push(lab.pose().unwrap().value);
        }
        let _ = lab.set_uv(true);
        let frame = lab.capture().ok().map(|f| f.data);
        (trace, lab.true_pose(), frame)
    };
    assert_eq!(run(), run());
}

#[test]
fn dropped_frames_time_out_at_the_configured_rate_and_cost_time() {
    let mut config = SimConfig::default();
    config.faults.dropped_frame_probability = 0.3;
    config.faults.frame_timeout_s = 0.25;
    config.camera.width = 64;
    config.camera.height = 48;
    let mut lab = MarsLab::new(config, 9).unwrap();
    let n = 400;
    let mut dropped = 0;
    for _ in 0..n {
        match lab.capture() {
            Ok(frame) => assert_eq!((frame.width, frame.height), (64, 48)),
            Err(HalError::Timeout { after_s, .. }) => {
                assert_eq!(after_s, 0.25);
                dropped += 1;
            }
            Err(e) => panic!("{e}"),
        }
    }
    let rate = f64::from(dropped) / f64::from(n);
    assert!((rate - 0.3).abs() < 0.07, "{rate}");
    assert!((lab.now_s() - 0.25 * f64::from(dropped)).abs() < 1e-9);
    assert_eq!(lab.stats().dropped_frames, u64::from(dropped as u32));
}

#[test]
fn a_failed_uv_lamp_is_a_fault_and_stays_dark() {
    let mut config = SimConfig::default();
    config.faults.uv_failure_probability = 1.0;
    let mut lab = MarsLab::new(config, 10).unwrap();
    let err = lab.set_uv(true).unwrap_err();
    assert!(matches!(err, HalError::Fault { .. }), "{err}");
    assert!(!lab.uv_on());
    lab.capture().unwrap();
    assert!(!lab.last_frame_truth().unwrap().uv_on);
    // Switching off always works.
    lab.set_uv(false).unwrap();
}

#[test]
fn a_stalled_drive_is_a_fault_and_the_rover_stands_until_it_recovers() {
    let mut config = SimConfig::default();
    config.faults.drive_stall_probability = 1.0;
    config.faults.stall_duration_s = 2.0;
    let mut lab = open_lab(config, 11, 1.0);
    let start = lab.true_pose();
    let forward = Twist2 {
        vx_mps: 0.2,
        vy_mps: 0.0,
        wz_radps: 0.0,
    };
    let err = lab.command(forward).unwrap_err();
    assert!(matches!(err, HalError::Fault { .. }), "{err}");
    lab.wait(1.0).unwrap();
    assert!(matches!(lab.command(forward), Err(HalError::Fault { .. })));
    assert_eq!(lab.true_pose(), start);
    assert_eq!(lab.stats().drive_stalls, 1);
    lab.stop().unwrap();
}

#[test]
fn localisation_jumps_are_degraded_data_not_errors() {
    let mut config = SimConfig::default();
    config.localization.position_std_m = 0.0;
    config.localization.heading_std_rad = 0.0;
    config.faults.localization_jump_probability = 1.0;
    config.faults.jump_position_std_m = 0.2;
    config.faults.jump_duration_s = 1.0;
    let mut lab = open_lab(config, 12, 0.5);
    let truth = lab.true_pose();
    let a = lab.pose().unwrap().value;
    let offset = (a.x_m - truth.x_m).hypot(a.y_m - truth.y_m);
    assert!(offset > 1e-3, "{offset}");
    // The same offset for the jump's duration.
    lab.wait(0.5).unwrap();
    let b = lab.pose().unwrap().value;
    assert!((b.x_m - a.x_m).abs() < 1e-12 && (b.y_m - a.y_m).abs() < 1e-12);
    lab.wait(0.6).unwrap();
    let c = lab.pose().unwrap().value;
    assert!(
        (c.x_m - a.x_m).abs() > 1e-9,
        "a new jump after the first ended"
    );
    assert_eq!(lab.stats().localization_jumps, 2);
}
