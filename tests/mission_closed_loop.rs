//! Whole closed-loop missions in the simulated Mars Lab, faults enabled: no collision, no budget
//! overrun, reproducible from the seed, and a clear end when the hardware fails.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::needless_range_loop)]

use autonomy::knowledge::mars_network;
use autonomy::mars::{MarsPolicy, PolicyKind, Sensor};
use autonomy::mission::{run_mission, MissionConfig, MissionEnd, MissionLog, MissionSetup};
use autonomy::occupancy::{KeepOut, SafetyMap};
use autonomy::plan::{derive_seed, PlanRng};
use hal::ArmCamera as _;
use rand::SeedableRng;
use simrover::{MarsLab, SimConfig};

fn faulty() -> SimConfig {
    let mut sim = SimConfig::default();
    sim.faults.dropped_frame_probability = 0.15;
    sim.faults.uv_failure_probability = 0.15;
    sim.faults.localization_jump_probability = 0.02;
    sim.faults.drive_stall_probability = 0.002;
    sim
}

/// Runs one mission; returns its log and the lab's collision count.
fn mission(
    sim: &SimConfig,
    config: &MissionConfig,
    policy: PolicyKind,
    seed: u64,
) -> (MissionLog, usize) {
    let mut lab = MarsLab::new(sim.clone(), seed).unwrap();
    let keep_out = lab
        .rocks()
        .iter()
        .filter(|r| r.valuable)
        .map(|r| KeepOut {
            x_m: r.centre_m.0,
            y_m: r.centre_m.1,
            radius_m: r.radius_m,
        })
        .collect();
    let safety = SafetyMap {
        grid: lab.occupancy().clone(),
        keep_out,
        clearance_m: lab.rover_radius_m() + config.localisation_margin_m,
    };
    let setup = MissionSetup::new(
        config.clone(),
        &mars_network().unwrap(),
        safety,
        lab.model(),
        lab.arena_m(),
        None,
    )
    .unwrap();
    let mut rng = PlanRng::seed_from_u64(derive_seed(seed, &[1]));
    let start = (0..1000)
        .find_map(|_| {
            let pose = lab.sample_free_pose(&mut rng, setup.safety.clearance_m)?;
            let lattice = setup.nearest_safe_pose(pose)?;
            let world = setup.world_pose(lattice);
            lab.check_pose(world).ok().map(|_| world)
        })
        .unwrap();
    lab.teleport(start).unwrap();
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
    let mut ended_early = 0;
    for seed in 0..50 {
        // Each planner, so that the pruning in MCTS's tree and rollouts is held to it too.
        let policy = [PolicyKind::Random, PolicyKind::Greedy, PolicyKind::Mcts][seed as usize % 3];
        let (log, collisions) = mission(&sim, &config, policy, 100 + seed);
        check(&log, collisions, config.budget);
        if log.end != MissionEnd::BudgetSpent {
            ended_early += 1;
        }
    }
    // Recoverable faults (lost frames, a failed lamp, localisation jumps, short stalls) do not
    // end missions.
    assert!(ended_early <= 2, "{ended_early} of 50 missions ended early");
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
        MissionEnd::HalFailure(why) => assert!(!why.is_empty()),
        other => panic!("expected a hardware failure, got {other:?}"),
    }
    assert!(log.spent < config.budget);
}
