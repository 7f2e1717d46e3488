//! Informed MCTS: non-myopia on a toy corridor whose best first step is known, determinism, the
//! search limits, and on the Mars study (open and rooms worlds) more information than Greedy on
//! the same maps.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use knowledge::mars_network;
use planning::{
    Estimate, GainModel, GreedyPlanner, ImctsConfig, ImctsPlanner, InfoDomain, PlanRng, Planner,
    RewardKind,
};
use studies::mars::{
    run_mission, study_map_with_walls, GridPose, MarsAction, MarsConfig, MarsDomain, MarsModel,
    MarsPolicy, MarsSetting, Motion, PolicyKind, Sensor, WorldKind,
};

/// A corridor of cells, each worth `value[i]` nats the first time the robot stands on it. The
/// robot starts at `start` and steps left or right at cost 1. Greedy takes the better neighbour;
/// the best sequence may start the other way.
struct Corridor {
    value: Vec<f64>,
    start: usize,
    budget: u32,
}

#[derive(Clone, Debug)]
struct Walk {
    at: usize,
    remaining: u32,
    visited: Vec<bool>,
    gained: f64,
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Step {
    Left,
    Right,
}

impl Corridor {
    fn walk(&self) -> Walk {
        let mut visited = vec![false; self.value.len()];
        visited[self.start] = true;
        Walk {
            at: self.start,
            remaining: self.budget,
            visited,
            gained: 0.0,
        }
    }
    fn next(&self, at: usize, s: Step) -> Option<usize> {
        match s {
            Step::Left => at.checked_sub(1),
            Step::Right => (at + 1 < self.value.len()).then_some(at + 1),
        }
    }
    fn feasible_from(&self, w: &Walk, out: &mut Vec<Step>) {
        out.clear();
        if w.remaining == 0 {
            return;
        }
        out.extend(
            [Step::Left, Step::Right]
                .into_iter()
                .filter(|s| self.next(w.at, *s).is_some()),
        );
    }
    fn take(&self, w: &mut Walk, s: Step) {
        if let Some(n) = self.next(w.at, s) {
            w.at = n;
            w.remaining -= 1;
            if !w.visited[n] {
                w.visited[n] = true;
                w.gained += self.value[n];
            }
        }
    }
}

impl InfoDomain for Corridor {
    type Action = Step;
    type Sim = Walk;
    fn new_sim(&self) -> Walk {
        self.walk()
    }
    fn reset(&self, sim: &mut Walk) {
        *sim = self.walk();
    }
    fn feasible(&self, sim: &Walk, out: &mut Vec<Step>) {
        self.feasible_from(sim, out);
    }
    fn step(&self, sim: &mut Walk, action: Step, _rng: &mut PlanRng) {
        self.take(sim, action);
    }
    fn gain(&self, sim: &mut Walk) -> f64 {
        sim.gained
    }
    fn cost(&self, _action: Step) -> f64 {
        1.0
    }
    fn entropy(&self) -> f64 {
        self.value.iter().sum()
    }
}

impl GainModel for Corridor {
    type Sketch = Walk;
    fn new_sketch(&self) -> Walk {
        self.walk()
    }
    fn reset_sketch(&self, sketch: &mut Walk) {
        *sketch = self.walk();
    }
    fn sketch_feasible(&self, sketch: &Walk, out: &mut Vec<Step>) {
        self.feasible_from(sketch, out);
    }
    fn estimate(&self, sketch: &Walk, action: Step) -> Estimate {
        let value = self
            .next(sketch.at, action)
            .filter(|n| !sketch.visited[*n])
            .map_or(0.0, |n| self.value[n]);
        Estimate { value, class: 0 }
    }
    fn advance(&self, sketch: &mut Walk, action: Step) {
        self.take(sketch, action);
    }
    fn budget_left(&self) -> f64 {
        f64::from(self.budget)
    }
}

/// Left of the start a little at once and nothing more; right a little less at once, then a
/// lot behind two empty cells.
fn trap() -> Corridor {
    Corridor {
        value: vec![0.0, 0.0, 0.0, 0.3, 0.0, 0.2, 0.0, 0.0, 5.0, 5.0, 5.0],
        start: 4,
        budget: 7,
    }
}

#[test]
fn imcts_walks_past_empty_ground_that_greedy_will_not_cross() {
    let corridor = trap();
    assert_eq!(GreedyPlanner::new(5, 1).plan(&corridor), Some(Step::Left));
    let mut imcts = ImctsPlanner::new(
        ImctsConfig {
            iterations: 200,
            calibration_samples: 20,
            ..ImctsConfig::default()
        },
        1,
    );
    assert_eq!(imcts.plan(&corridor), Some(Step::Right));
    let stats = imcts.stats();
    assert_eq!(stats.iterations, 200);
    // Calibration against the (exact) sampled gains finds the estimates already right.
    assert!((stats.calibration[0] - 1.0).abs() < 1e-9, "{stats:?}");
    // The best sequence gains 0.2 + 15 nats over the budget of 7, relative to the best
    // one-step rate of 0.3 nats per unit.
    let expected = (0.2 + 15.0) / 7.0 / 0.3;
    assert!((stats.best_value - expected).abs() < 1e-9, "{stats:?}");
}

#[test]
fn sampled_rewards_find_the_same_first_step() {
    let mut imcts = ImctsPlanner::new(
        ImctsConfig {
            iterations: 200,
            reward: RewardKind::Sampled,
            ..ImctsConfig::default()
        },
        1,
    );
    assert_eq!(imcts.plan(&trap()), Some(Step::Right));
}

#[test]
fn a_horizon_too_short_to_see_the_prize_makes_it_myopic() {
    // Two iterations expand both first steps; one rollout step after each cannot reach the
    // prize, so the better neighbour wins, as for Greedy.
    let mut imcts = ImctsPlanner::new(
        ImctsConfig {
            iterations: 2,
            horizon: Some(1),
            ..ImctsConfig::default()
        },
        1,
    );
    assert_eq!(imcts.plan(&trap()), Some(Step::Left));
    assert_eq!(imcts.stats().nodes, 3);
}

#[test]
fn root_parallel_trees_find_the_prize_whichever_tree_holds_it() {
    // One tree per root action (more threads than actions are clamped): the tree holding the
    // step away from the prize must lose to the one holding the step towards it.
    for threads in [2, 8] {
        let mut imcts = ImctsPlanner::new(
            ImctsConfig {
                iterations: 200,
                threads,
                ..ImctsConfig::default()
            },
            1,
        );
        assert_eq!(imcts.plan(&trap()), Some(Step::Right), "{threads} threads");
        let stats = imcts.stats();
        assert_eq!(stats.iterations, 400, "two trees of 200 iterations");
        let expected = (0.2 + 15.0) / 7.0 / 0.3;
        assert!((stats.best_value - expected).abs() < 1e-9, "{stats:?}");
    }
    // One iteration per root action: one tree of two iterations expands each first step once,
    // and so do two trees of one; the answers and their values agree.
    let plan = |iterations, threads| {
        let mut imcts = ImctsPlanner::new(
            ImctsConfig {
                iterations,
                threads,
                ..ImctsConfig::default()
            },
            1,
        );
        let action = imcts.plan(&trap());
        (action, imcts.stats())
    };
    let (one, one_stats) = plan(2, 1);
    let (two, two_stats) = plan(1, 2);
    assert_eq!(one, two);
    assert_eq!(
        one_stats.best_value.to_bits(),
        two_stats.best_value.to_bits()
    );
    assert_eq!(
        (one_stats.nodes, two_stats.nodes),
        (3, 3),
        "the root and one node per tree"
    );
}

#[test]
fn root_parallel_answers_do_not_depend_on_the_threads_schedule() {
    // Sampled rewards draw random numbers in every tree: each tree has its own stream from the
    // planner's seed, so repeated decisions agree to the bit.
    let s = mars(WorldKind::Rooms);
    let (world, start, walls) = study_map_with_walls(&s, 5, 1);
    let mut walled = s.clone();
    if let Some(walls) = &walls {
        walled.restrict_motions(|pose, motion| walls.allows(pose, motion));
    }
    let mut config = ImctsConfig {
        threads: 3,
        iterations: 30,
        ..ImctsConfig::default()
    };
    for reward in [RewardKind::Estimated, RewardKind::Sampled] {
        config.reward = reward;
        walled.config.imcts = config;
        let run = || {
            let mut policy = MarsPolicy::new(PolicyKind::Imcts, &walled, 9);
            let out = run_mission(&walled, &world, start, 30, &mut policy, 3);
            (out.path, out.info_gain.to_bits())
        };
        let first = run();
        for _ in 0..4 {
            assert_eq!(run(), first, "{reward:?}");
        }
    }
}

#[test]
fn nothing_affordable_means_no_action() {
    let corridor = Corridor {
        budget: 0,
        ..trap()
    };
    let mut imcts = ImctsPlanner::new(ImctsConfig::default(), 1);
    assert_eq!(imcts.plan(&corridor), None);
}

#[test]
fn bad_settings_are_named() {
    let key = |c: ImctsConfig| c.validate().unwrap_err().0;
    let base = ImctsConfig::default();
    assert!(base.validate().is_ok());
    assert_eq!(
        key(ImctsConfig {
            iterations: 0,
            ..base
        }),
        "imcts.iterations"
    );
    assert_eq!(
        key(ImctsConfig {
            time_limit_s: Some(f64::NAN),
            ..base
        }),
        "imcts.time_limit_s"
    );
    assert_eq!(
        key(ImctsConfig {
            exploration: -1.0,
            ..base
        }),
        "imcts.exploration"
    );
    assert_eq!(
        key(ImctsConfig {
            horizon: Some(0),
            ..base
        }),
        "imcts.horizon"
    );
    for threads in [0, planning::MAX_THREADS + 1] {
        assert_eq!(
            key(ImctsConfig { threads, ..base }),
            "imcts.threads",
            "{threads} threads"
        );
    }
    // Trees cut short by a horizon cannot be compared with each other.
    let horizon = ImctsConfig {
        horizon: Some(2),
        ..base
    };
    assert!(horizon.validate().is_ok());
    assert_eq!(
        key(ImctsConfig {
            threads: 2,
            ..horizon
        }),
        "imcts.threads"
    );
    // Root actions scored by their sampled gains need samples to score them with.
    assert_eq!(
        key(ImctsConfig {
            root_sampled: true,
            ..base
        }),
        "imcts.root_sampled"
    );
    assert!(ImctsConfig {
        root_sampled: true,
        calibration_samples: 20,
        ..base
    }
    .validate()
    .is_ok());
    // A time limit alone is a valid stopping rule.
    assert!(ImctsConfig {
        iterations: 0,
        time_limit_s: Some(0.01),
        ..base
    }
    .validate()
    .is_ok());
}

#[test]
fn overlap_claims_make_a_reading_beside_a_sketched_one_worth_less() {
    let uv = |motion| MarsAction {
        motion,
        sensor: Sensor::Uv,
    };
    let mut worth = Vec::new();
    for overlap_claims in [false, true] {
        let config = MarsConfig {
            overlap_claims,
            ..MarsConfig::default()
        };
        let model = MarsModel::new(&mars_network().unwrap()).unwrap();
        let setting = MarsSetting::new(config, model).unwrap();
        let belief = setting.prior_belief();
        let domain = MarsDomain {
            setting: &setting,
            belief: &belief,
            pose: GridPose {
                x: 16,
                y: 16,
                heading: 0,
            },
            remaining: 100,
        };
        let mut sketch = domain.new_sketch();
        domain.reset_sketch(&mut sketch);
        // A UV reading of the next cell, from the start and after two readings of the start
        // cell (turning away and back), whose kernel overlaps the next cell's.
        let fresh = domain.estimate(&sketch, uv(Motion::Forward)).value;
        domain.advance(&mut sketch, uv(Motion::TurnLeft90));
        domain.advance(&mut sketch, uv(Motion::TurnRight90));
        let beside = domain.estimate(&sketch, uv(Motion::Forward)).value;
        assert!(fresh > 0.0);
        worth.push(beside / fresh);
    }
    assert_eq!(
        worth[0], 1.0,
        "without claims the neighbour's reading keeps its worth"
    );
    assert!(
        worth[1] < 0.9,
        "with claims two readings beside it take a share of its worth: {}",
        worth[1]
    );
}

fn mars(world: WorldKind) -> MarsSetting {
    let config = MarsConfig {
        world,
        greedy_samples: 20,
        imcts: ImctsConfig {
            iterations: 60,
            ..ImctsConfig::default()
        },
        ..MarsConfig::default()
    };
    MarsSetting::new(config, MarsModel::new(&mars_network().unwrap()).unwrap()).unwrap()
}

/// Mean information gain of a policy over the first `maps` maps of a study seeded 5.
fn mean_gain(setting: &MarsSetting, kind: PolicyKind, maps: usize, budget: u32) -> f64 {
    let mut total = 0.0;
    for m in 0..maps {
        let (world, start, walls) = study_map_with_walls(setting, 5, m);
        let mut walled = setting.clone();
        if let Some(walls) = &walls {
            walled.restrict_motions(|pose, motion| walls.allows(pose, motion));
        }
        let mut policy = MarsPolicy::new(kind, &walled, 11 + m as u64);
        let out = run_mission(&walled, &world, start, budget, &mut policy, 17 + m as u64);
        assert_eq!(out.spent, budget, "{kind:?} map {m}");
        if let Some(walls) = &walls {
            for (pose, _) in &out.path {
                assert!(
                    walls.free(pose.x, pose.y),
                    "{kind:?} on a ridge at {pose:?}"
                );
            }
        }
        total += out.info_gain;
    }
    total / maps as f64
}

#[test]
fn on_the_mars_study_imcts_gains_more_than_greedy_in_both_worlds() {
    // Short missions on a few maps: the study itself (100 maps, `docs/studies/mars.md`) shows
    // the full margin; here the ordering must already hold by a clear gap.
    for world in [WorldKind::Open, WorldKind::Rooms] {
        let s = mars(world);
        let greedy = mean_gain(&s, PolicyKind::Greedy, 6, 40);
        let imcts = mean_gain(&s, PolicyKind::Imcts, 6, 40);
        assert!(
            imcts > 1.1 * greedy,
            "{world:?}: imcts {imcts:.1} nats against greedy {greedy:.1}"
        );
    }
}

#[test]
fn a_mission_repeats_exactly_for_a_seed() {
    let s = mars(WorldKind::Open);
    let (world, start, _) = study_map_with_walls(&s, 5, 2);
    let run = |seed| {
        let mut policy = MarsPolicy::new(PolicyKind::Imcts, &s, seed);
        let out = run_mission(&s, &world, start, 25, &mut policy, 3);
        (out.path, out.info_gain)
    };
    let (a, ga) = run(4);
    let (b, gb) = run(4);
    assert_eq!(a, b);
    assert_eq!(ga.to_bits(), gb.to_bits());
}
