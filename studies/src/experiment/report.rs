//! How a study presents its trials: the columns of `trials.csv`, the paired-comparison tables of
//! `summary.md` and the note that says what their p and d are.

use std::fmt::Write as _;

use super::driver::{Study, StudyPlan, StudyPolicy, StudyTrial, Trial};
use super::summary::{BudgetSummary, Metric};
use crate::stats::{pairs_to_resolve, PairedComparison};

/// A study's name, its `trials.csv` columns and its summary.
pub trait Report: Study {
    /// The study's name in plot titles (`Mars study`).
    const NAME: &'static str;
    /// The columns of `trials.csv`, in order.
    const COLUMNS: &'static [Column<Self::Detail>];

    /// The summary of the trials as Markdown.
    fn summary_markdown(
        &self,
        plan: &StudyPlan<Self::Policy>,
        trials: &[StudyTrial<Self>],
    ) -> String;
}

/// A column of `trials.csv`.
#[derive(Debug)]
pub enum Column<D> {
    /// `map`: the map index.
    Map,
    /// `budget`: the sensing budget.
    Budget,
    /// `policy`: the policy's name.
    Policy,
    /// `info_gain_nats`.
    InfoGain,
    /// `recognition`.
    Recognition,
    /// `spent`: budget spent.
    Spent,
    /// `planning_time_s`.
    PlanningTime,
    /// A study's own column: its header and its value.
    Detail(&'static str, fn(&D) -> String),
}

impl<D> Column<D> {
    /// The column's header.
    pub fn header(&self) -> &'static str {
        match self {
            Column::Map => "map",
            Column::Budget => "budget",
            Column::Policy => "policy",
            Column::InfoGain => "info_gain_nats",
            Column::Recognition => "recognition",
            Column::Spent => "spent",
            Column::PlanningTime => "planning_time_s",
            Column::Detail(header, _) => header,
        }
    }

    /// The column's value in one trial's row.
    pub fn value<P: StudyPolicy>(&self, trial: &Trial<P, D>) -> String {
        let o = &trial.outcome;
        match self {
            Column::Map => trial.map.to_string(),
            Column::Budget => trial.budget.to_string(),
            Column::Policy => trial.policy.name().to_string(),
            Column::InfoGain => format!("{:.6}", o.info_gain),
            Column::Recognition => format!("{:.6}", o.recognition),
            Column::Spent => o.spent.to_string(),
            Column::PlanningTime => format!("{:.6}", o.planning_time_s),
            Column::Detail(_, value) => value(&o.detail),
        }
    }
}

/// A p-value as the tables print it: four decimals, or one significant digit below 1e-3.
pub fn p_text(p: f64) -> String {
    if p == 0.0 {
        "<1e-300".to_string()
    } else if p < 1e-3 {
        format!("{p:.0e}")
    } else {
        format!("{p:.4}")
    }
}

/// The paragraph that says what the tables' p and d are; `pairing` says what the two trials of a
/// pair share. Without a reference it names the paper's (the weakest of
/// [`StudyPolicy::REFERENCES`]).
pub fn paired_note<P: StudyPolicy>(reference: Option<P>, pairing: &str) -> String {
    let r = reference
        .or_else(|| P::REFERENCES.first().copied())
        .map_or("the reference", P::title);
    format!(
        "p: paired two-sided t-test over maps (baseline minus {r}, {pairing}). \
         d: Cohen's d = (mean baseline - mean {r}) / pooled SD, pooled SD = sqrt((sd_baseline^2 + sd_{r}^2) / 2); \
         negative d means {r} did better, as in the paper."
    )
}

/// The power the maps-to-resolve table asks for.
pub const RESOLUTION_POWER: f64 = 0.8;

/// How many pairs a paired t-test at level `alpha` needs to find the difference `comparison`
/// measured with probability [`RESOLUTION_POWER`] ([`pairs_to_resolve`]), as the tables print
/// it: the count, or `-` where there is nothing to find.
pub fn pairs_to_resolve_text(comparison: &PairedComparison, alpha: f64) -> String {
    pairs_to_resolve(
        comparison.mean_diff,
        comparison.sd_diff,
        alpha,
        RESOLUTION_POWER,
    )
    .map_or("-".to_string(), |n| n.to_string())
}

/// Appends how many maps would resolve each measured difference in `metric` between a baseline
/// and the reference: per budget and baseline, the mean paired difference, its standard
/// deviation and the maps with which a paired t-test would find a difference that size at
/// p < 0.05 and p < 0.01 with probability [`RESOLUTION_POWER`] ([`pairs_to_resolve`]). Nothing
/// without a reference or a baseline.
pub fn resolution_table<P: StudyPolicy>(
    md: &mut String,
    summaries: &[BudgetSummary<P>],
    reference: Option<P>,
    metric: Metric,
    caption: &str,
) {
    let Some(r) = reference else { return };
    if summaries.iter().all(|s| s.comparisons.is_empty()) {
        return;
    }
    let _ = writeln!(md, "## Maps to resolve the differences in {caption}\n");
    let _ = writeln!(
        md,
        "How many maps a paired t-test needs to find each difference with {:.0}% probability, \
         if the difference and the spread measured here are the true ones. Where that is more maps \
         than this run had, another run of its size may well not find the difference.\n",
        RESOLUTION_POWER * 100.0
    );
    let _ = writeln!(
        md,
        "| Budget | Baseline | baseline minus {} | sd of the difference | maps, p < 0.05 | maps, p < 0.01 |\n\
         |---|---|---|---|---|---|",
        r.title()
    );
    for s in summaries {
        for c in &s.comparisons {
            let row = match c.get(metric) {
                Ok(t) => format!(
                    "| {:.2} | {:.2} | {} | {} |",
                    t.mean_diff,
                    t.sd_diff,
                    pairs_to_resolve_text(t, 0.05),
                    pairs_to_resolve_text(t, 0.01)
                ),
                Err(_) => "| - | - | - | - |".to_string(),
            };
            let _ = writeln!(md, "| {} | {} {row}", s.budget, c.policy.title());
        }
    }
    let _ = writeln!(md);
}

/// A table of every baseline against the reference, one row per budget.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ComparisonTable {
    /// The table's label (`infoPval`).
    pub label: &'static str,
    /// Its caption.
    pub caption: &'static str,
    /// The header of the budget column.
    pub budget_header: &'static str,
    /// The metric compared.
    pub metric: Metric,
    /// Decimals of each policy's mean and standard deviation, or `None` for p and d only.
    pub means: Option<usize>,
    /// Decimals of Cohen's d.
    pub d_digits: usize,
}

impl ComparisonTable {
    /// Appends the table, its heading and a blank line to `md`. A cell whose test cannot be
    /// computed reads `-`.
    pub fn write<P: StudyPolicy>(
        &self,
        md: &mut String,
        summaries: &[BudgetSummary<P>],
        plan: &StudyPlan<P>,
        reference: Option<P>,
    ) {
        let _ = writeln!(md, "## Table {}: {}\n", self.label, self.caption);
        let baselines: Vec<P> = plan
            .policies
            .iter()
            .copied()
            .filter(|p| Some(*p) != reference)
            .collect();
        let compared = reference.is_some() && !baselines.is_empty();
        if self.means.is_none() && !compared {
            let references: Vec<&str> = P::REFERENCES.iter().map(|p| p.title()).collect();
            let _ = writeln!(
                md,
                "(needs {} and at least one baseline)\n",
                references.join(" or ")
            );
            return;
        }
        let means = self.means.is_some();
        let mut titles = Vec::new();
        for b in &baselines {
            if means {
                titles.extend([format!("{} mu", b.title()), format!("{} sigma", b.title())]);
            }
            if reference.is_some() {
                titles.extend([format!("{} p", b.title()), format!("{} d", b.title())]);
            }
        }
        if let Some(r) = reference.filter(|_| means) {
            titles.extend([format!("{} mu", r.title()), format!("{} sigma", r.title())]);
        }
        let _ = writeln!(
            md,
            "{}\n|---|{}",
            line(self.budget_header, &titles),
            "---|".repeat(titles.len())
        );
        for s in summaries {
            let mut cells = Vec::new();
            for &b in &baselines {
                self.mean_cells(&mut cells, s, b);
                if reference.is_some() {
                    match s
                        .comparisons
                        .iter()
                        .find(|c| c.policy == b)
                        .map(|c| c.get(self.metric))
                    {
                        Some(Ok(t)) => cells.extend([
                            p_text(t.p_two_sided),
                            format!("{:.*}", self.d_digits, t.cohens_d),
                        ]),
                        _ => cells.extend(["-".to_string(), "-".to_string()]),
                    }
                }
            }
            if let Some(r) = reference {
                self.mean_cells(&mut cells, s, r);
            }
            let _ = writeln!(md, "{}", line(&s.budget.to_string(), &cells));
        }
        let _ = writeln!(md);
    }

    /// The mean and standard deviation cells of one policy, if the table shows them.
    fn mean_cells<P: StudyPolicy>(&self, cells: &mut Vec<String>, s: &BudgetSummary<P>, policy: P) {
        let Some(k) = self.means else { return };
        match s.figures(policy).map(|f| f.get(self.metric)) {
            Some(f) => cells.extend([format!("{:.*}", k, f.mean), format!("{:.*}", k, f.sd)]),
            None => cells.extend(["-".to_string(), "-".to_string()]),
        }
    }
}

/// A Markdown table row: `| first | cell | ... |`.
fn line(first: &str, cells: &[String]) -> String {
    let mut row = format!("| {first} |");
    for c in cells {
        let _ = write!(row, " {c} |");
    }
    row
}
