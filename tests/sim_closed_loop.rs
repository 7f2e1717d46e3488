//! The simulated rover end to end through the HAL alone, as the mission executive will use it:
//! motion primitives checked against the a-priori occupancy grid, driven by `control::drive_to`,
//! each followed by a capture, with every fault injected. Faults surface as errors or degraded
//! data; the rover never touches an obstacle.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::needless_range_loop)]

use std::f64::consts::{FRAC_1_SQRT_2, FRAC_PI_2, FRAC_PI_4};

use control::{drive_to, ControlError, DriveConfig};
use hal::{body_to_world, HalError, OccupancyGrid, Pose2, Rover};
use rand::{Rng, SeedableRng};
use simrover::{FaultConfig, MarsLab, SimConfig};

/// Forward, diagonal +-45 and rotate +-90, as (forward, left, turn) in the body frame.
const PRIMITIVES: [(f64, f64, f64); 5] = [
    (0.3, 0.0, 0.0),
    (0.3 * FRAC_1_SQRT_2, 0.3 * FRAC_1_SQRT_2, FRAC_PI_4),
    (0.3 * FRAC_1_SQRT_2, -0.3 * FRAC_1_SQRT_2, -FRAC_PI_4),
    (0.0, 0.0, FRAC_PI_2),
    (0.0, 0.0, -FRAC_PI_2),
];

/// Whether the rover's disc of `radius_m` stays on free cells along the straight path.
fn path_is_free(grid: &OccupancyGrid, from: Pose2, to: Pose2, radius_m: f64) -> bool {
    let steps = 12;
    for k in 0..=steps {
        let t = f64::from(k) / f64::from(steps);
        let (x, y) = (
            from.x_m + t * (to.x_m - from.x_m),
            from.y_m + t * (to.y_m - from.y_m),
        );
        let r = (radius_m / grid.resolution_m).ceil() as i64;
        for di in -r..=r {
            for dj in -r..=r {
                let (px, py) = (
                    x + di as f64 * grid.resolution_m,
                    y + dj as f64 * grid.resolution_m,
                );
                if (px - x).hypot(py - y) <= radius_m && grid.is_occupied_at(px, py) {
                    return false;
                }
            }
        }
    }
    true
}

/// Runs `steps` primitives, retrying after recoverable faults; returns (frames, faults seen).
fn mission<R: Rover + ?Sized>(
    rover: &mut R,
    grid: &OccupancyGrid,
    margin_radius_m: f64,
    rng: &mut impl Rng,
    steps: usize,
) -> (usize, usize) {
    let (mut frames, mut faults) = (0, 0);
    for _ in 0..steps {
        let pose = rover.pose().unwrap().value;
        let candidates: Vec<Pose2> = PRIMITIVES
            .iter()
            .map(|&(dx, dy, dtheta)| {
                let (x, y) = body_to_world(pose, dx, dy);
                Pose2::new(x, y, pose.theta_rad + dtheta)
            })
            .filter(|&target| path_is_free(grid, pose, target, margin_radius_m))
            .collect();
        assert!(!candidates.is_empty(), "boxed in at {pose:?}");
        let target = candidates[rng.random_range(0..candidates.len())];
        let mut attempts = 0;
        loop {
            attempts += 1;
            match drive_to(rover, target, &DriveConfig::default()) {
                Ok(_) => break,
                Err(ControlError::Hal(HalError::Fault { .. })) if attempts < 10 => {
                    faults += 1;
                    rover.wait(1.5).unwrap();
                }
                Err(ControlError::Timeout { .. }) if attempts < 10 => faults += 1,
                Err(e) => panic!("{e}"),
            }
        }
        let uv = rng.random_bool(0.3);
        if rover.set_uv(uv).is_err() {
            faults += 1;
        }
        match rover.capture() {
            Ok(frame) => {
                assert_eq!(frame.data.len(), 800 * 600 * 3);
                frames += 1;
            }
            Err(HalError::Timeout { .. }) => faults += 1,
            Err(e) => panic!("{e}"),
        }
    }
    (frames, faults)
}

#[test]
fn a_faulty_mission_of_forty_primitives_has_no_collision() {
    let mut config = SimConfig::default();
    config.slip.enabled = true;
    config.faults = FaultConfig {
        drive_stall_probability: 0.01,
        ..FaultConfig::typical()
    };
    let mut lab = MarsLab::new(config, 31).unwrap();
    let grid = lab.occupancy().clone();
    // Rover radius plus a margin for localisation error and jumps.
    let margin = lab.rover_radius_m() + 0.12;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(31);
    let start = lab.sample_free_pose(&mut rng, 0.6).unwrap();
    lab.teleport(start).unwrap();
    let (frames, faults) = mission(&mut lab, &grid, margin, &mut rng, 40);
    let stats = lab.stats();
    eprintln!("{frames} frames, {faults} faults handled, {stats:?}");
    assert_eq!(lab.collisions(), 0);
    assert!(frames >= 30, "{frames}");
    assert!(faults >= 1, "the faults were injected and seen");
    // 40 primitives of up to 0.3 m or 90 degrees: a few seconds each.
    assert!(
        stats.sim_time_s > 40.0 && stats.sim_time_s < 400.0,
        "{}",
        stats.sim_time_s
    );
}
