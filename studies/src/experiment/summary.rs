//! The figures of a study per budget: each policy's mean and spread, and each baseline against
//! the reference policy, paired map by map.

use super::driver::{StudyPlan, StudyPolicy, Trial};
use crate::stats::{paired_comparison, summary, PairedComparison, StatsError, Summary};

/// A figure every trial measures.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Metric {
    /// Information gain, nats.
    InfoGain,
    /// Recognition score.
    Recognition,
}

impl Metric {
    /// The metric of one trial.
    pub fn of<P, D>(self, trial: &Trial<P, D>) -> f64 {
        match self {
            Metric::InfoGain => trial.outcome.info_gain,
            Metric::Recognition => trial.outcome.recognition,
        }
    }
}

/// The metric of every trial of `policy` at `budget`, ordered by map: the pairs of a paired
/// comparison are the same maps.
pub fn metric_by_map<P: StudyPolicy, D>(
    trials: &[Trial<P, D>],
    budget: u32,
    policy: P,
    metric: Metric,
) -> Vec<f64> {
    let mut rows: Vec<&Trial<P, D>> = trials
        .iter()
        .filter(|t| t.budget == budget && t.policy == policy)
        .collect();
    rows.sort_by_key(|t| t.map);
    rows.into_iter().map(|t| metric.of(t)).collect()
}

/// The policy every other is compared with: the strongest of [`StudyPolicy::REFERENCES`] that
/// ran (informed MCTS when it ran, else the paper's MCTS).
pub fn reference_policy<P: StudyPolicy>(policies: &[P]) -> Option<P> {
    P::REFERENCES
        .iter()
        .rev()
        .copied()
        .find(|p| policies.contains(p))
}

/// Mean and standard deviation of each metric for one policy at one budget.
#[derive(Debug, Clone, PartialEq)]
pub struct PolicyFigures<P> {
    /// The policy.
    pub policy: P,
    /// Information gain.
    pub info_gain: Summary,
    /// Recognition score.
    pub recognition: Summary,
}

impl<P> PolicyFigures<P> {
    /// The summary of one metric.
    pub fn get(&self, metric: Metric) -> &Summary {
        match metric {
            Metric::InfoGain => &self.info_gain,
            Metric::Recognition => &self.recognition,
        }
    }
}

/// One baseline against the reference policy at one budget; a test that cannot be computed
/// (fewer than two maps, a non-finite value) says why.
#[derive(Debug, Clone, PartialEq)]
pub struct BaselineComparison<P> {
    /// The baseline.
    pub policy: P,
    /// Paired test on information gain (baseline minus reference).
    pub info_gain: Result<PairedComparison, StatsError>,
    /// Paired test on recognition.
    pub recognition: Result<PairedComparison, StatsError>,
}

impl<P> BaselineComparison<P> {
    /// The test of one metric.
    pub fn get(&self, metric: Metric) -> &Result<PairedComparison, StatsError> {
        match metric {
            Metric::InfoGain => &self.info_gain,
            Metric::Recognition => &self.recognition,
        }
    }
}

/// The figures of one budget.
#[derive(Debug, Clone, PartialEq)]
pub struct BudgetSummary<P> {
    /// The budget.
    pub budget: u32,
    /// Per policy, in plan order.
    pub policies: Vec<PolicyFigures<P>>,
    /// Each other policy against the reference, in plan order (empty without a reference).
    pub comparisons: Vec<BaselineComparison<P>>,
}

impl<P: StudyPolicy> BudgetSummary<P> {
    /// The figures of one policy.
    pub fn figures(&self, policy: P) -> Option<&PolicyFigures<P>> {
        self.policies.iter().find(|f| f.policy == policy)
    }
}

/// Summarises the trials per budget; every other policy is compared with `reference` on the
/// same maps.
pub fn summarize<P: StudyPolicy, D>(
    trials: &[Trial<P, D>],
    plan: &StudyPlan<P>,
    reference: Option<P>,
) -> Vec<BudgetSummary<P>> {
    plan.budgets
        .iter()
        .map(|&budget| {
            let of = |p, m| metric_by_map(trials, budget, p, m);
            let policies = plan
                .policies
                .iter()
                .map(|&policy| PolicyFigures {
                    policy,
                    info_gain: summary(&of(policy, Metric::InfoGain)),
                    recognition: summary(&of(policy, Metric::Recognition)),
                })
                .collect();
            let comparisons = reference
                .map(|r| {
                    let test = |p, m| paired_comparison(&of(p, m), &of(r, m));
                    plan.policies
                        .iter()
                        .filter(|p| **p != r)
                        .map(|&policy| BaselineComparison {
                            policy,
                            info_gain: test(policy, Metric::InfoGain),
                            recognition: test(policy, Metric::Recognition),
                        })
                        .collect()
                })
                .unwrap_or_default();
            BudgetSummary {
                budget,
                policies,
                comparisons,
            }
        })
        .collect()
}
