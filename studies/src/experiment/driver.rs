//! The driver every study shares: every policy on the same maps at every budget, trials in
//! parallel on the current rayon pool, each seeded from the study's seed and its place in the
//! plan, so that the records do not depend on how the trials were scheduled.

use std::fmt::Debug;

use rayon::prelude::*;

use planning::derive_seed;

/// A policy (a kind of planner) that a study compares.
pub trait StudyPolicy: Copy + Eq + Debug + Send + Sync + 'static {
    /// Every policy of the study, in the order of the paper's tables. A policy's place here tags
    /// its planner's seeds, so its trials do not depend on which other policies run.
    const ALL: &'static [Self];
    /// The policies that can be the reference of the paired comparisons, weakest first: the
    /// strongest of them that ran is the reference ([`reference_policy`](super::reference_policy)).
    const REFERENCES: &'static [Self];

    /// The name on the command line, in `trials.csv` and in the plots.
    fn name(self) -> &'static str;
    /// The name in the tables.
    fn title(self) -> &'static str;
}

/// What to run: every policy on every map at every budget.
#[derive(Debug, Clone, PartialEq)]
pub struct StudyPlan<P> {
    /// Number of random maps; every policy and budget runs on each.
    pub maps: usize,
    /// Sensing budgets, in cost units.
    pub budgets: Vec<u32>,
    /// Policies to compare.
    pub policies: Vec<P>,
    /// Seed of everything random in the study.
    pub seed: u64,
}

impl<P: StudyPolicy> StudyPlan<P> {
    /// Number of trials: maps times budgets times policies.
    pub fn trials(&self) -> usize {
        self.maps * self.budgets.len() * self.policies.len()
    }

    /// The budgets as the summaries list them: `50, 75, 100`.
    pub fn budget_list(&self) -> String {
        let budgets: Vec<String> = self.budgets.iter().map(u32::to_string).collect();
        budgets.join(", ")
    }

    /// Every trial of the plan, ordered by map, budget, then policy.
    pub fn keys(&self) -> Vec<TrialKey<P>> {
        let mut keys = Vec::with_capacity(self.trials());
        for map in 0..self.maps {
            for &budget in &self.budgets {
                for (slot, &policy) in self.policies.iter().enumerate() {
                    keys.push(TrialKey {
                        map,
                        budget,
                        policy,
                        slot,
                        seed: self.seed,
                    });
                }
            }
        }
        keys
    }
}

/// Which trial to run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TrialKey<P> {
    /// Map index.
    pub map: usize,
    /// Sensing budget.
    pub budget: u32,
    /// The policy.
    pub policy: P,
    /// The policy's place in the plan.
    pub slot: usize,
    /// The study's seed.
    pub seed: u64,
}

impl<P: StudyPolicy> TrialKey<P> {
    /// The seed of the trial's planner: the study's `stream`, the map, the budget and the policy's
    /// place in [`StudyPolicy::ALL`].
    pub fn planner_seed(&self, stream: u64) -> u64 {
        let tag = P::ALL.iter().position(|p| *p == self.policy).unwrap_or(0) as u64;
        derive_seed(
            self.seed,
            &[stream, self.map as u64, u64::from(self.budget), tag],
        )
    }

    /// The seed of the trial's observation noise: the study's `stream`, the map and the budget,
    /// the same for every policy, so that policies are compared on the same luck.
    pub fn noise_seed(&self, stream: u64) -> u64 {
        derive_seed(
            self.seed,
            &[stream, self.map as u64, u64::from(self.budget)],
        )
    }
}

/// What one trial measured.
#[derive(Debug, Clone, PartialEq)]
pub struct Outcome<D> {
    /// Information gain over the map, nats.
    pub info_gain: f64,
    /// Recognition score: the mean final belief in the true class.
    pub recognition: f64,
    /// Budget spent, in cost units.
    pub spent: u32,
    /// Wall time spent planning, seconds (the one figure that depends on the machine).
    pub planning_time_s: f64,
    /// What the study records beyond these.
    pub detail: D,
}

/// One trial: one policy on one map at one budget.
#[derive(Debug, Clone, PartialEq)]
pub struct Trial<P, D> {
    /// Map index.
    pub map: usize,
    /// Sensing budget.
    pub budget: u32,
    /// The policy.
    pub policy: P,
    /// What it measured.
    pub outcome: Outcome<D>,
}

/// A simulation study: its maps, its policies and what one trial measures. [`run_trials`] runs
/// it.
pub trait Study: Sync {
    /// The policies it compares.
    type Policy: StudyPolicy;
    /// One map: the world and whatever else every trial on it shares (a start pose, walls).
    type Map: Send + Sync;
    /// What a trial records beyond the shared [`Outcome`] figures.
    type Detail: Send + 'static;
    /// Why a plan, a map or a trial cannot be run.
    type Error: Send;

    /// Checks a plan before any work.
    fn check(&self, plan: &StudyPlan<Self::Policy>) -> Result<(), Self::Error> {
        let _ = plan;
        Ok(())
    }
    /// Map `index` of a study seeded with `seed`.
    fn map(&self, seed: u64, index: usize) -> Result<Self::Map, Self::Error>;
    /// Runs one trial on its map.
    fn trial(
        &self,
        map: &Self::Map,
        key: &TrialKey<Self::Policy>,
    ) -> Result<Outcome<Self::Detail>, Self::Error>;
}

/// A trial of study `S`.
pub type StudyTrial<S> = Trial<<S as Study>::Policy, <S as Study>::Detail>;

/// Runs every trial of the plan on the current rayon pool; `progress` is called once per trial.
/// Each map is built once and shared by every policy and budget. Records come back ordered by
/// map, budget, then policy, whatever the scheduling.
///
/// # Errors
///
/// The study's error for a plan it refuses, a map or a trial that failed.
pub fn run_trials<S: Study>(
    study: &S,
    plan: &StudyPlan<S::Policy>,
    progress: &(dyn Fn() + Sync),
) -> Result<Vec<StudyTrial<S>>, S::Error> {
    study.check(plan)?;
    let maps: Vec<S::Map> = (0..plan.maps)
        .into_par_iter()
        .map(|m| study.map(plan.seed, m))
        .collect::<Result<_, _>>()?;
    plan.keys()
        .into_par_iter()
        .map(|key| {
            let outcome = study.trial(&maps[key.map], &key)?;
            progress();
            Ok(Trial {
                map: key.map,
                budget: key.budget,
                policy: key.policy,
                outcome,
            })
        })
        .collect()
}
