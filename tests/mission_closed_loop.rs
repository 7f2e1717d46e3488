//! Whole closed-loop missions in the simulated Mars Lab, faults enabled: no collision, no budget
//! overrun, reproducible from the seed, and a clear end when the hardware fails.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::needless_range_loop)]

use autonomy::mission::{
    run_mission, HardwareFailure, MissionConfig, MissionEnd, MissionLog, MissionSetup,
};
use hal::Stamped;
use hal::{
    ArmCamera, CameraModel, Clock, Frame, HalError, Localization, OmniDrive, Pose2, Twist2, UvLamp,
};
use rayon::prelude::*;
use simrover::{MarsLab, SimConfig};
use studies::mars::{MarsPolicy, PolicyKind, Sensor};

fn faulty() -> SimConfig {
    let mut sim = SimConfig::default();
    sim.faults.dropped_frame_probability = 0.15;
    sim.faults.uv_failure_probability = 0.15;
    sim.faults.localization_jump_probability = 0.02;
    sim.faults.drive_stall_probability = 0.002;
    sim
}

/// A lab for `seed` and a mission set up on it, the rover teleported to a safe lattice pose:
/// the builder every lab mission uses.
fn prepare(sim: &SimConfig, config: &MissionConfig, seed: u64) -> (MarsLab, MissionSetup) {
    let m = marslab::LabMission::prepare(config, sim, seed, seed).unwrap();
    (m.lab, m.setup)
}

/// Runs one mission; returns its log and the lab's collision count.
fn mission(
    sim: &SimConfig,
    config: &MissionConfig,
    policy: PolicyKind,
    seed: u64,
) -> (MissionLog, usize) {
    let (mut lab, setup) = prepare(sim, config, seed);
    let mut planner = MarsPolicy::new(policy, &setup.setting, seed);
    let log = run_mission(&mut lab, &setup, &mut planner);
    (log, lab.collisions())
}

fn check(log: &MissionLog, collisions: usize, budget: u32) {
    assert_eq!(collisions, 0, "the rover touched an obstacle");
    assert!(log.spent <= budget, "spent {} of {budget}", log.spent);
    let paid: u32 = log
        .steps
        .iter()
        .map(|s| if s.action.sensor == Sensor::Uv { 5 } else { 1 })
        .sum();
    assert_eq!(paid, log.spent);
}

#[test]
fn an_mcts_mission_with_faults_completes_safely_and_learns() {
    let config = MissionConfig::default();
    let (log, collisions) = mission(&faulty(), &config, PolicyKind::Mcts, 3);
    check(&log, collisions, 30);
    assert_eq!(log.end, MissionEnd::BudgetSpent, "{:?}", log.end);
    assert_eq!(log.spent, 30);
    assert!(
        log.info_gain() > 1.0,
        "learned only {} nats",
        log.info_gain()
    );
}

#[test]
fn the_same_seed_gives_the_same_mission() {
    let config = MissionConfig::default();
    let (a, _) = mission(&faulty(), &config, PolicyKind::Greedy, 11);
    let (b, _) = mission(&faulty(), &config, PolicyKind::Greedy, 11);
    assert_eq!(a.steps, b.steps);
    assert_eq!(a.info_gain(), b.info_gain());
    let (c, _) = mission(&faulty(), &config, PolicyKind::Greedy, 12);
    assert_ne!(a.steps, c.steps);
}

#[test]
fn fifty_seeded_missions_with_faults_never_collide_or_overspend() {
    let config = MissionConfig::default();
    let sim = faulty();
    // Each planner, so that the pruning in MCTS's tree and rollouts is held to it too. The
    // missions are independent (each seeds its own lab and planner), so they run side by side.
    let missions: Vec<(u64, MissionLog, usize)> = (0..50u64)
        .into_par_iter()
        .map(|seed| {
            let policy =
                [PolicyKind::Random, PolicyKind::Greedy, PolicyKind::Mcts][seed as usize % 3];
            let (log, collisions) = mission(&sim, &config, policy, 100 + seed);
            (seed, log, collisions)
        })
        .collect();
    let mut ended_early = 0;
    for (seed, log, collisions) in missions {
        check(&log, collisions, config.budget);
        match &log.end {
            MissionEnd::BudgetSpent => {}
            // Recoverable faults end a mission only by piling up: `max_failed_actions` actions
            // in a row without an observation (each with its note), or a stall longer than the
            // drive's retries.
            MissionEnd::HalFailure(HardwareFailure::NoUsableObservation(n)) => {
                let n = *n as usize;
                assert_eq!(n, config.max_failed_actions as usize);
                assert!(log.steps.len() >= n);
                assert!(
                    log.steps[log.steps.len() - n..]
                        .iter()
                        .all(|s| s.note.is_some()),
                    "seed {}: {:?}",
                    100 + seed,
                    log.steps
                );
                ended_early += 1;
            }
            MissionEnd::HalFailure(HardwareFailure::Drive { error, .. }) => {
                assert!(error.to_string().contains("stalled"), "{error}");
                ended_early += 1;
            }
            other => panic!("seed {}: ended with {other:?}", 100 + seed),
        }
    }
    // At 15% lost lamps and frames, three failures in a row or a long stall end about one
    // mission in twenty-five; far more would mean faults that should be recovered end missions.
    assert!(ended_early <= 5, "{ended_early} of 50 missions ended early");
}

#[test]
fn a_stalled_drive_ends_the_mission_with_a_report_and_keeps_what_was_learned() {
    let mut sim = SimConfig::default();
    sim.faults.drive_stall_probability = 1.0;
    sim.faults.stall_duration_s = 1e6;
    let mut config = MissionConfig::default();
    config.drive.timeout_s = 5.0;
    let (log, collisions) = mission(&sim, &config, PolicyKind::Random, 5);
    assert_eq!(collisions, 0);
    match &log.end {
        // A stalled drive fails driving to an action's cell (or to the start): the drive reports
        // the stall as a fault, or times out.
        MissionEnd::HalFailure(
            HardwareFailure::Drive { error, .. } | HardwareFailure::DriveToStart(error),
        ) => assert!(
            matches!(
                error,
                control::ControlError::Timeout { .. }
                    | control::ControlError::Hal(hal::HalError::Fault { .. })
            ),
            "{error}"
        ),
        other => panic!("expected a hardware failure, got {other:?}"),
    }
    assert!(log.spent < config.budget);
}

/// The lab with its localisation paused over `[start, end)` seconds of simulated time (the last
/// pose repeated with its old stamp), counting motion commanded on a pose older than 0.2 s and
/// the true distance driven while the pose was stale.
struct PausedLocalisation {
    lab: MarsLab,
    pause: (f64, f64),
    last: Option<Stamped<Pose2>>,
    last_fresh_truth: Option<Pose2>,
    stale_motion_commands: usize,
    max_drift_m: f64,
}

impl PausedLocalisation {
    fn paused(&self) -> bool {
        let t = self.lab.now_s();
        t >= self.pause.0 && t < self.pause.1
    }
}

impl ArmCamera for PausedLocalisation {
    fn capture(&mut self) -> Result<Frame, HalError> {
        self.lab.capture()
    }
    fn model(&self) -> CameraModel {
        self.lab.model()
    }
}

impl UvLamp for PausedLocalisation {
    fn set_uv(&mut self, on: bool) -> Result<(), HalError> {
        self.lab.set_uv(on)
    }
}

impl Localization for PausedLocalisation {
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

impl OmniDrive for PausedLocalisation {
    fn command(&mut self, twist: Twist2) -> Result<(), HalError> {
        let age = self.last.map_or(0.0, |p| p.age_s(self.lab.now_s()));
        if twist != Twist2::default() && age > 0.2 + 1e-9 {
            self.stale_motion_commands += 1;
        }
        self.lab.command(twist)
    }
    fn stop(&mut self) -> Result<(), HalError> {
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
            if let Some(from) = self.last_fresh_truth {
                let truth = self.lab.true_pose();
                let d = (truth.x_m - from.x_m).hypot(truth.y_m - from.y_m);
                self.max_drift_m = self.max_drift_m.max(d);
            }
        }
        Ok(())
    }
}

/// A mission whose localisation pauses for `length_s` from `after_s` seconds into it.
fn paused_mission(
    config: &MissionConfig,
    seed: u64,
    after_s: f64,
    length_s: f64,
) -> (MissionLog, PausedLocalisation) {
    let (lab, setup) = prepare(&SimConfig::default(), config, seed);
    let t0 = lab.now_s();
    let mut rover = PausedLocalisation {
        lab,
        pause: (t0 + after_s, t0 + after_s + length_s),
        last: None,
        last_fresh_truth: None,
        stale_motion_commands: 0,
        max_drift_m: 0.0,
    };
    let mut planner = MarsPolicy::new(PolicyKind::Greedy, &setup.setting, seed);
    let log = run_mission(&mut rover, &setup, &mut planner);
    (log, rover)
}

#[test]
fn a_two_second_localisation_pause_mid_mission_stops_the_drive_and_the_mission_goes_on() {
    let mut config = MissionConfig::default();
    config.drive.pose_wait_s = 3.0;
    let (log, rover) = paused_mission(&config, 7, 6.0, 2.0);
    eprintln!(
        "2 s pause: {} stale motion commands, {:.3} m past the last fresh pose, {:?}",
        rover.stale_motion_commands, rover.max_drift_m, log.end
    );
    assert_eq!(rover.stale_motion_commands, 0);
    assert!(rover.max_drift_m < 0.10, "{:.3} m", rover.max_drift_m);
    assert_eq!(rover.lab.collisions(), 0);
    assert_eq!(log.end, MissionEnd::BudgetSpent, "{:?}", log.end);
    // The pause fell in a drive (the rover was moving when it began).
    assert!(
        rover.max_drift_m > 0.0,
        "the pause did not catch the rover driving"
    );
}

#[test]
fn a_localisation_outage_ends_the_mission_as_a_hardware_failure_with_its_summary() {
    let config = MissionConfig::default();
    let (log, rover) = paused_mission(&config, 7, 6.0, 1e6);
    eprintln!(
        "outage: {} stale motion commands, {:.3} m past the last fresh pose, {:?}, {} steps",
        rover.stale_motion_commands,
        rover.max_drift_m,
        log.end,
        log.steps.len()
    );
    assert_eq!(rover.stale_motion_commands, 0);
    assert!(rover.max_drift_m < 0.10, "{:.3} m", rover.max_drift_m);
    match &log.end {
        MissionEnd::HalFailure(why) => assert!(why.to_string().contains("pose_max_age_s"), "{why}"),
        other => panic!("expected a hardware failure, got {other:?}"),
    }
    assert!(log.spent < config.budget);
    assert!(log.timings.rover_s > 6.0);
    let t = rover.lab.true_twist();
    assert_eq!(t.vx_mps.hypot(t.vy_mps), 0.0);
}
