//! The Greedy planner (paper Eq. 9-11): the feasible action with the largest expected
//! information gain per unit cost, each expectation estimated from `samples` observations
//! sampled from the belief.

use rand::SeedableRng;

use super::{InfoDomain, PlanRng, Planner};

/// One-step lookahead on expected information gain per unit cost.
#[derive(Debug, Clone)]
pub struct GreedyPlanner {
    samples: usize,
    rng: PlanRng,
}

impl GreedyPlanner {
    /// A seeded greedy planner using `samples` sampled observations per action (20 in the paper).
    pub fn new(samples: usize, seed: u64) -> Self {
        Self {
            samples: samples.max(1),
            rng: PlanRng::seed_from_u64(seed),
        }
    }
}

impl<D: InfoDomain> Planner<D> for GreedyPlanner {
    fn plan(&mut self, domain: &D) -> Option<D::Action> {
        let mut sim = domain.new_sim();
        domain.reset(&mut sim);
        let mut actions = Vec::new();
        domain.feasible(&sim, &mut actions);
        let mut best: Option<(D::Action, f64)> = None;
        for &action in &actions {
            let mut total = 0.0;
            for _ in 0..self.samples {
                domain.reset(&mut sim);
                domain.step(&mut sim, action, &mut self.rng);
                total += domain.gain(&mut sim);
            }
            let utility = total / self.samples as f64 / domain.cost(action);
            if best.is_none_or(|(_, u)| utility > u) {
                best = Some((action, utility));
            }
        }
        best.map(|(a, _)| a)
    }
}
