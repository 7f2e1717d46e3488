//! What the studies' experiments share: the driver that runs every policy on the same maps at
//! every budget ([`run_trials`] over a [`Study`]), the trial rows, the per-budget figures and the
//! paired comparisons against the reference policy ([`summarize`]), and the pieces of their
//! reports: the `trials.csv` columns, the comparison tables and the note on p and d
//! ([`Report`]). Each study supplies its maps, its policies, its per-trial measurement and its
//! table names.

mod driver;
mod report;
mod summary;

#[cfg(test)]
mod tests;

pub use driver::{run_trials, Outcome, Study, StudyPlan, StudyPolicy, StudyTrial, Trial, TrialKey};
pub use report::{
    p_text, paired_note, pairs_to_resolve_text, resolution_table, Column, ComparisonTable, Report,
    RESOLUTION_POWER,
};
pub use summary::{
    metric_by_map, reference_policy, summarize, BaselineComparison, BudgetSummary, Metric,
    PolicyFigures,
};
