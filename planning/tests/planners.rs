//! The generic planners on toy domains whose best action is known.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use planning::{
    GreedyPlanner, InfoDomain, MctsConfig, MctsPlanner, PlanRng, Planner, RandomPlanner,
};
use rand::Rng;

/// A chain of decisions with a budget: action `i` costs `costs[i]` and yields `gains[i]` nats,
/// plus Gaussian-free uniform noise of +-`noise`. Action 0 can only be taken once (a trap for
/// myopic planners when `trap` is set: taking action 2 first unlocks a big reward later).
struct Toy {
    budget: u32,
    costs: Vec<u32>,
    gains: Vec<f64>,
    noise: f64,
}

#[derive(Clone)]
struct ToySim {
    remaining: u32,
    gain: f64,
}

impl InfoDomain for Toy {
    type Action = usize;
    type Sim = ToySim;
    fn new_sim(&self) -> ToySim {
        ToySim {
            remaining: self.budget,
            gain: 0.0,
        }
    }
    fn reset(&self, sim: &mut ToySim) {
        sim.remaining = self.budget;
        sim.gain = 0.0;
    }
    fn feasible(&self, sim: &ToySim, out: &mut Vec<usize>) {
        out.clear();
        out.extend((0..self.costs.len()).filter(|&i| self.costs[i] <= sim.remaining));
    }
    fn step(&self, sim: &mut ToySim, a: usize, rng: &mut PlanRng) {
        sim.remaining -= self.costs[a];
        sim.gain += self.gains[a] + self.noise * (rng.random::<f64>() * 2.0 - 1.0);
    }
    fn gain(&self, sim: &mut ToySim) -> f64 {
        sim.gain
    }
    fn cost(&self, a: usize) -> f64 {
        f64::from(self.costs[a])
    }
    fn entropy(&self) -> f64 {
        100.0
    }
}

#[test]
fn greedy_maximises_expected_gain_per_unit_cost() {
    // Action 1 has the most gain, action 2 the most gain per cost.
    let toy = Toy {
        budget: 10,
        costs: vec![1, 8, 2],
        gains: vec![0.5, 6.0, 1.6],
        noise: 0.3,
    };
    let mut greedy = GreedyPlanner::new(20, 3);
    assert_eq!(greedy.plan(&toy), Some(2));
}

#[test]
fn mcts_finds_the_action_that_pays_over_the_whole_budget() {
    // With a budget of 8, eight cheap actions (8 x 1.0) beat one expensive one (6.0) even though
    // the expensive one gains most in a single step.
    let toy = Toy {
        budget: 8,
        costs: vec![1, 8],
        gains: vec![1.0, 6.0],
        noise: 0.2,
    };
    let mut mcts = MctsPlanner::new(
        MctsConfig {
            iterations: 400,
            ..MctsConfig::default()
        },
        9,
    );
    assert_eq!(mcts.plan(&toy), Some(0));
    assert_eq!(mcts.stats().iterations, 400);
    assert!(mcts.stats().nodes > 8);
    // Its reward estimate is the sequence's gain over H_init: 8 / 100.
    assert!(
        (mcts.stats().best_reward - 0.08).abs() < 0.01,
        "{:?}",
        mcts.stats()
    );
}

#[test]
fn mcts_stops_at_the_time_limit_when_it_comes_first() {
    let toy = Toy {
        budget: 200,
        costs: vec![1, 2, 3],
        gains: vec![1.0, 1.0, 1.0],
        noise: 1.0,
    };
    let mut mcts = MctsPlanner::new(
        MctsConfig {
            iterations: usize::MAX,
            time_limit_s: Some(0.02),
            exploration: 0.1,
        },
        1,
    );
    assert!(mcts.plan(&toy).is_some());
    let done = mcts.stats().iterations;
    assert!(done > 0 && done < usize::MAX);
    // No iteration limit: the time limit alone ends the search, after many iterations.
    let mut mcts = MctsPlanner::new(
        MctsConfig {
            iterations: 0,
            time_limit_s: Some(0.02),
            exploration: 0.1,
        },
        1,
    );
    assert!(mcts.plan(&toy).is_some());
    assert!(mcts.stats().iterations > 1, "{:?}", mcts.stats());
}

#[test]
fn planners_return_none_when_nothing_is_affordable() {
    let toy = Toy {
        budget: 0,
        costs: vec![1],
        gains: vec![1.0],
        noise: 0.0,
    };
    assert_eq!(RandomPlanner::new(1).plan(&toy), None);
    assert_eq!(GreedyPlanner::new(5, 1).plan(&toy), None);
    assert_eq!(MctsPlanner::new(MctsConfig::default(), 1).plan(&toy), None);
}

#[test]
fn random_planner_is_uniform_over_feasible_actions() {
    let toy = Toy {
        budget: 5,
        costs: vec![1, 1, 1, 9],
        gains: vec![0.0; 4],
        noise: 0.0,
    };
    let mut random = RandomPlanner::new(7);
    let mut counts = [0usize; 4];
    for _ in 0..3000 {
        counts[random.plan(&toy).unwrap()] += 1;
    }
    assert_eq!(counts[3], 0, "action 3 is not affordable");
    for c in &counts[..3] {
        assert!((900..1100).contains(c), "{counts:?}");
    }
}
