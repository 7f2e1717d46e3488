//! Planning of sensing actions under a budget (paper Sec. V): the interface a study offers its
//! planners ([`InfoDomain`]), the [`Planner`] trait, and the generic planners Random, Greedy
//! (Eq. 9-11), the paper's MCTS (Alg. 2) and informed MCTS (the default of missions, over a
//! domain's [`GainModel`]). Study-specific planners (the Mars study's fixed cycle, the MVP
//! lawnmower) live with their study.
//!
//! [`belief`] holds what the studies' belief maps share: the entropy of a distribution, the
//! recognition score of a map against ground truth, and the spatial kernel that spreads a
//! reading's evidence to the cells around it.
//!
//! Planners only ever see the robot's belief through the domain's simulator: observations in
//! planning are sampled from the belief, never from ground truth.

pub mod belief;
mod greedy;
mod imcts;
mod mcts;
mod random;

pub use greedy::GreedyPlanner;
pub use imcts::{
    Estimate, GainModel, ImctsConfig, ImctsPlanner, ImctsStats, RewardKind, ESTIMATE_CLASSES,
    MAX_THREADS,
};
pub use mcts::{MctsConfig, MctsPlanner, MctsStats};
pub use random::RandomPlanner;

use rand_chacha::ChaCha8Rng;

/// The random number generator of every planner and simulator: seeded, portable, reproducible.
pub type PlanRng = ChaCha8Rng;

/// SplitMix64 of a seed and a list of tags: independent, reproducible streams per map, trial and
/// role, whatever order trials run in.
pub fn derive_seed(seed: u64, parts: &[u64]) -> u64 {
    let mut z = seed;
    for &p in parts {
        z = z.wrapping_add(p.wrapping_add(1).wrapping_mul(0x9E37_79B9_7F4A_7C15));
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
    }
    z
}

/// The most iterations per decision a search may be asked for (with or without a time limit):
/// the paper's MCTS uses 50 to 100 and informed MCTS gains nothing past a few hundred
/// (decision 0008), while a million already takes minutes per decision. Longer searches are
/// asked for by a time limit.
pub const MAX_SEARCH_ITERATIONS: usize = 1_000_000;

/// The largest sensing budget of a mission or a study: a mission spends its budget one action
/// at a time, and 100,000 actions are far more than any map here holds sensible actions for.
pub const MAX_BUDGET: u32 = 100_000;

/// Checks a search's stopping rule: a time limit, when given, is a positive number of seconds
/// (at most a day), and without one the iteration count must be positive; the iteration count
/// is at most [`MAX_SEARCH_ITERATIONS`] either way.
/// `keys` name the iteration and time-limit settings in errors; on error, the key and why.
pub fn check_search_limits(
    iterations: usize,
    time_limit_s: Option<f64>,
    keys: (&'static str, &'static str),
) -> Result<(), (&'static str, String)> {
    let (iterations_key, time_key) = keys;
    if let Some(t) = time_limit_s {
        if !(t.is_finite() && t > 0.0 && t <= 86_400.0) {
            return Err((
                time_key,
                "must be a positive number of seconds, at most a day".into(),
            ));
        }
    }
    if iterations == 0 && time_limit_s.is_none() {
        return Err((
            iterations_key,
            "must be positive unless a time limit is given".into(),
        ));
    }
    if iterations > MAX_SEARCH_ITERATIONS {
        return Err((
            iterations_key,
            format!(
                "{iterations} is above the limit of {MAX_SEARCH_ITERATIONS} (use a time limit for \
                 longer searches)"
            ),
        ));
    }
    Ok(())
}

/// When a search started now must stop under a per-decision limit of `time_limit_s` seconds
/// (none for no limit, or a limit that is not a finite non-negative number).
fn deadline(time_limit_s: Option<f64>) -> Option<std::time::Instant> {
    let started = std::time::Instant::now();
    time_limit_s
        .filter(|s| s.is_finite() && *s >= 0.0)
        .map(|s| started + std::time::Duration::from_secs_f64(s))
}

/// Checks the planner settings a study shares: Greedy's samples, the paper's MCTS and informed
/// MCTS. On error, the key and why.
pub fn check_planners(
    greedy_samples: usize,
    mcts: &MctsConfig,
    imcts: &ImctsConfig,
) -> Result<(), (&'static str, String)> {
    if !(mcts.exploration.is_finite() && mcts.exploration >= 0.0) {
        return Err(("mcts.exploration", "must be finite and non-negative".into()));
    }
    if greedy_samples == 0 || greedy_samples > 10_000 {
        return Err(("greedy_samples", "must be between 1 and 10000".into()));
    }
    check_search_limits(
        mcts.iterations,
        mcts.time_limit_s,
        ("mcts.iterations", "mcts.time_limit_s"),
    )?;
    imcts.validate()
}

/// What a study offers its planners: the current state of the mission (belief, pose, remaining
/// budget) and a simulator that plays sensing actions on a copy of the belief.
pub trait InfoDomain {
    /// A sensing action (a motion and a sensor).
    type Action: Copy + PartialEq + std::fmt::Debug;
    /// Scratch state of one simulated sequence; reused across simulations.
    type Sim;

    /// A fresh simulator scratch.
    fn new_sim(&self) -> Self::Sim;
    /// Resets a simulator to the current mission state, with nothing simulated yet.
    fn reset(&self, sim: &mut Self::Sim);
    /// The actions feasible from the simulator's current state: affordable with its remaining
    /// budget and allowed by the world (map edges, obstacles, goal reachability).
    fn feasible(&self, sim: &Self::Sim, out: &mut Vec<Self::Action>);
    /// Plays one action: moves, samples an observation from the simulated belief, updates the
    /// simulated belief and pays the cost. The action must be feasible.
    fn step(&self, sim: &mut Self::Sim, action: Self::Action, rng: &mut PlanRng);
    /// Information gained in the simulation since the last reset, in nats.
    fn gain(&self, sim: &mut Self::Sim) -> f64;
    /// The cost of an action in budget units.
    fn cost(&self, action: Self::Action) -> f64;
    /// The joint entropy of the latent variables in the current mission state, in nats.
    fn entropy(&self) -> f64;
}

/// A policy that picks the next sensing action.
pub trait Planner<D: InfoDomain> {
    /// Chooses the next action, or `None` when no action is feasible (the budget is spent).
    fn plan(&mut self, domain: &D) -> Option<D::Action>;
}

#[cfg(test)]
mod tests {
    use super::derive_seed;

    #[test]
    fn derived_seeds_differ_per_part_and_repeat() {
        let a = derive_seed(7, &[1, 0]);
        assert_eq!(a, derive_seed(7, &[1, 0]));
        assert_ne!(a, derive_seed(7, &[1, 1]));
        assert_ne!(a, derive_seed(8, &[1, 0]));
        assert_ne!(
            derive_seed(7, &[2, 0, 50, 0]),
            derive_seed(7, &[2, 0, 50, 1])
        );
    }
}
