//! The Random baseline: a feasible action, uniformly.

use rand::Rng;
use rand::SeedableRng;

use super::{InfoDomain, PlanRng, Planner};

/// Picks a feasible action uniformly at random (paper: "random sampling").
#[derive(Debug, Clone)]
pub struct RandomPlanner {
    rng: PlanRng,
}

impl RandomPlanner {
    /// A seeded random planner.
    pub fn new(seed: u64) -> Self {
        Self {
            rng: PlanRng::seed_from_u64(seed),
        }
    }
}

impl<D: InfoDomain> Planner<D> for RandomPlanner {
    fn plan(&mut self, domain: &D) -> Option<D::Action> {
        let mut sim = domain.new_sim();
        domain.reset(&mut sim);
        let mut actions = Vec::new();
        domain.feasible(&sim, &mut actions);
        if actions.is_empty() {
            return None;
        }
        Some(actions[self.rng.random_range(0..actions.len())])
    }
}
