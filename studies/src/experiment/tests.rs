//! The shared driver and report on a toy study whose numbers are known in advance.

#![allow(clippy::unwrap_used)]

use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Duration;

use super::*;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Toy {
    Alpha,
    Beta,
    Reference,
}

impl StudyPolicy for Toy {
    const ALL: &'static [Self] = &[Toy::Alpha, Toy::Beta, Toy::Reference];
    const REFERENCES: &'static [Self] = &[Toy::Beta, Toy::Reference];

    fn name(self) -> &'static str {
        match self {
            Toy::Alpha => "alpha",
            Toy::Beta => "beta",
            Toy::Reference => "reference",
        }
    }

    fn title(self) -> &'static str {
        match self {
            Toy::Alpha => "Alpha",
            Toy::Beta => "Beta",
            Toy::Reference => "Ref",
        }
    }
}

/// A map is a number (twice its index); a policy scores that number plus its own offset, so
/// the paired difference of two policies is the same on every map. Every figure is exact in
/// binary, so the tests compare with `==`.
struct ToyStudy {
    maps_built: AtomicUsize,
    trials: usize,
}

#[derive(Debug, Clone, PartialEq)]
struct Seen {
    map_value: f64,
    planner_seed: u64,
    noise_seed: u64,
}

fn offset(p: Toy) -> f64 {
    match p {
        Toy::Alpha => -1.0,
        Toy::Beta => 0.5,
        Toy::Reference => 0.0,
    }
}

impl Study for ToyStudy {
    type Policy = Toy;
    type Map = f64;
    type Detail = Seen;
    type Error = String;

    fn check(&self, plan: &StudyPlan<Toy>) -> Result<(), String> {
        if plan.budgets.contains(&0) {
            return Err("budget 0".into());
        }
        Ok(())
    }

    fn map(&self, _seed: u64, index: usize) -> Result<f64, String> {
        self.maps_built.fetch_add(1, Ordering::SeqCst);
        Ok(2.0 * index as f64)
    }

    fn trial(&self, map: &f64, key: &TrialKey<Toy>) -> Result<Outcome<Seen>, String> {
        // Early trials take longest, so that on several threads they finish last.
        let order = key.map * 6 + key.slot;
        std::thread::sleep(Duration::from_micros(
            50 * (self.trials.saturating_sub(order)) as u64,
        ));
        Ok(Outcome {
            info_gain: map + offset(key.policy) + 0.25 * f64::from(key.budget),
            recognition: 0.125 * map + 0.25 * offset(key.policy),
            spent: key.budget,
            planning_time_s: 0.0,
            detail: Seen {
                map_value: *map,
                planner_seed: key.planner_seed(5),
                noise_seed: key.noise_seed(6),
            },
        })
    }
}

fn plan(maps: usize, budgets: Vec<u32>, policies: Vec<Toy>) -> StudyPlan<Toy> {
    StudyPlan {
        maps,
        budgets,
        policies,
        seed: 3,
    }
}

fn run_on(threads: usize, plan: &StudyPlan<Toy>) -> (Vec<Trial<Toy, Seen>>, usize) {
    let study = ToyStudy {
        maps_built: AtomicUsize::new(0),
        trials: plan.trials(),
    };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    let done = AtomicUsize::new(0);
    let trials = pool
        .install(|| {
            run_trials(&study, plan, &|| {
                done.fetch_add(1, Ordering::SeqCst);
            })
        })
        .unwrap();
    assert_eq!(done.load(Ordering::SeqCst), plan.trials());
    (trials, study.maps_built.load(Ordering::SeqCst))
}

#[test]
fn trials_come_back_in_plan_order_whatever_the_threads() {
    let p = plan(6, vec![10, 20], vec![Toy::Reference, Toy::Alpha, Toy::Beta]);
    let (one, built) = run_on(1, &p);
    let (four, built_four) = run_on(4, &p);
    assert_eq!(one, four);
    // Each map is built once and shared by every budget and policy.
    assert_eq!((built, built_four), (6, 6));
    let order: Vec<(usize, u32, Toy)> = one.iter().map(|t| (t.map, t.budget, t.policy)).collect();
    let expected: Vec<(usize, u32, Toy)> = p
        .keys()
        .iter()
        .map(|k| (k.map, k.budget, k.policy))
        .collect();
    assert_eq!(order, expected);
    assert_eq!(order[0], (0, 10, Toy::Reference));
    assert_eq!(order[7], (1, 10, Toy::Alpha));
    assert_eq!(one.len(), 36);
}

#[test]
fn every_policy_of_a_map_and_budget_sees_the_same_map_and_noise() {
    let p = plan(4, vec![10, 20], vec![Toy::Alpha, Toy::Beta, Toy::Reference]);
    let (trials, _) = run_on(2, &p);
    for cell in trials.chunks(3) {
        assert!(cell
            .iter()
            .all(|t| t.map == cell[0].map && t.budget == cell[0].budget));
        assert!(cell
            .iter()
            .all(|t| t.outcome.detail.map_value == 2.0 * t.map as f64));
        assert!(cell
            .iter()
            .all(|t| t.outcome.detail.noise_seed == cell[0].outcome.detail.noise_seed));
        assert_ne!(
            cell[0].outcome.detail.planner_seed,
            cell[1].outcome.detail.planner_seed
        );
    }
    // A planner's seed depends on the policy, not on its place in the plan.
    let (reordered, _) = run_on(2, &plan(4, vec![10, 20], vec![Toy::Reference, Toy::Alpha]));
    let alpha = |ts: &[Trial<Toy, Seen>]| -> Vec<u64> {
        ts.iter()
            .filter(|t| t.policy == Toy::Alpha)
            .map(|t| t.outcome.detail.planner_seed)
            .collect()
    };
    assert_eq!(alpha(&trials), alpha(&reordered));
}

#[test]
fn a_plan_the_study_refuses_runs_nothing() {
    let study = ToyStudy {
        maps_built: AtomicUsize::new(0),
        trials: 0,
    };
    let result = run_trials(&study, &plan(3, vec![10, 0], vec![Toy::Alpha]), &|| {});
    assert_eq!(result.unwrap_err(), "budget 0");
    assert_eq!(study.maps_built.load(Ordering::SeqCst), 0);
}

#[test]
fn paired_comparisons_pair_trials_by_map_not_by_order() {
    let p = plan(5, vec![10], vec![Toy::Alpha, Toy::Beta, Toy::Reference]);
    let (trials, _) = run_on(2, &p);
    // Alpha's trials in the opposite order of the others': a comparison that paired by position
    // would see differences that vary, not the constant offset.
    let (mut alpha, rest): (Vec<_>, Vec<_>) =
        trials.iter().cloned().partition(|t| t.policy == Toy::Alpha);
    alpha.reverse();
    let shuffled: Vec<_> = alpha.into_iter().chain(rest).collect();
    let reference = reference_policy(&p.policies);
    assert_eq!(reference, Some(Toy::Reference));
    let s = summarize(&shuffled, &p, reference);
    assert_eq!(s, summarize(&trials, &p, reference));
    let [alpha, beta] = [&s[0].comparisons[0], &s[0].comparisons[1]];
    assert_eq!((alpha.policy, beta.policy), (Toy::Alpha, Toy::Beta));
    let a = alpha.info_gain.as_ref().unwrap();
    assert_eq!(a.mean_diff, -1.0);
    assert_eq!(a.p_two_sided, 0.0);
    assert_eq!(a.t, f64::NEG_INFINITY);
    let b = beta.recognition.as_ref().unwrap();
    assert_eq!(b.mean_diff, 0.125);
    // Means over maps 0, 2, 4, 6, 8 (plus the budget's 2.5): 6.5, sd sqrt(10).
    let r = s[0].figures(Toy::Reference).unwrap();
    assert_eq!(r.info_gain.mean, 6.5);
    assert!((r.info_gain.sd - 10f64.sqrt()).abs() < 1e-12);
}

#[test]
fn the_reference_is_the_strongest_candidate_that_ran() {
    assert_eq!(reference_policy(&[Toy::Alpha]), None);
    assert_eq!(reference_policy(&[Toy::Beta, Toy::Alpha]), Some(Toy::Beta));
    assert_eq!(
        reference_policy(&[Toy::Beta, Toy::Reference]),
        Some(Toy::Reference)
    );
}

#[test]
fn comparison_tables_print_means_tests_and_dashes_where_a_test_cannot_run() {
    let table = ComparisonTable {
        label: "toy",
        caption: "gain",
        budget_header: "Budget",
        metric: Metric::InfoGain,
        means: Some(1),
        d_digits: 2,
    };
    let p = plan(2, vec![10], vec![Toy::Alpha, Toy::Reference]);
    let (trials, _) = run_on(1, &p);
    let mut md = String::new();
    table.write(
        &mut md,
        &summarize(&trials, &p, Some(Toy::Reference)),
        &p,
        Some(Toy::Reference),
    );
    // Reference 2.5 and 4.5, Alpha one less on each map: d = -1 / sqrt(2).
    assert_eq!(
        md,
        "## Table toy: gain\n\n\
         | Budget | Alpha mu | Alpha sigma | Alpha p | Alpha d | Ref mu | Ref sigma |\n\
         |---|---|---|---|---|---|---|\n\
         | 10 | 2.5 | 1.4 | <1e-300 | -0.71 | 3.5 | 1.4 |\n\n"
    );
    let one = plan(1, vec![10], vec![Toy::Alpha, Toy::Reference]);
    let (trials, _) = run_on(1, &one);
    let mut md = String::new();
    let tests_only = ComparisonTable {
        means: None,
        ..table
    };
    let s = summarize(&trials, &one, Some(Toy::Reference));
    tests_only.write(&mut md, &s, &one, Some(Toy::Reference));
    assert!(md.ends_with("|---|---|---|\n| 10 | - | - |\n\n"), "{md}");
    let mut md = String::new();
    tests_only.write(&mut md, &s, &one, None);
    assert!(
        md.ends_with("(needs Beta or Ref and at least one baseline)\n\n"),
        "{md}"
    );
}

#[test]
fn the_resolution_table_says_how_many_maps_each_difference_needs() {
    let comparison = |mean_diff: f64, sd_diff: f64| crate::stats::PairedComparison {
        n: 30,
        mean_diff,
        sd_diff,
        t: mean_diff / (sd_diff / 30f64.sqrt()),
        df: 29.0,
        p_two_sided: 0.01,
        cohens_d: -0.4,
    };
    let summaries = vec![BudgetSummary {
        budget: 100,
        policies: Vec::new(),
        comparisons: vec![
            BaselineComparison {
                policy: Toy::Alpha,
                info_gain: Ok(comparison(-5.0, 10.0)),
                recognition: Ok(comparison(0.0, 1.0)),
            },
            BaselineComparison {
                policy: Toy::Beta,
                info_gain: Err(crate::stats::StatsError::TooFewPairs { n: 1 }),
                recognition: Ok(comparison(0.0, 0.0)),
            },
        ],
    }];
    let mut md = String::new();
    resolution_table(
        &mut md,
        &summaries,
        Some(Toy::Reference),
        Metric::InfoGain,
        "gain",
    );
    // Half a standard deviation: 34 maps at p < 0.05 (power tables), more at p < 0.01.
    let strict = crate::stats::pairs_to_resolve(5.0, 10.0, 0.01, RESOLUTION_POWER).unwrap();
    assert!(strict > 34);
    assert!(
        md.starts_with("## Maps to resolve the differences in gain\n"),
        "{md}"
    );
    assert!(
        md.contains(&format!(
            "| 100 | Alpha | -5.00 | 10.00 | 34 | {strict} |\n"
        )),
        "{md}"
    );
    assert!(md.contains("| 100 | Beta | - | - | - | - |\n"), "{md}");
    // No difference: nothing to resolve.
    let mut md = String::new();
    resolution_table(
        &mut md,
        &summaries,
        Some(Toy::Reference),
        Metric::Recognition,
        "recognition",
    );
    assert!(
        md.contains("| 100 | Alpha | 0.00 | 1.00 | - | - |\n"),
        "{md}"
    );
    // Without a reference there is no table.
    let mut md = String::new();
    resolution_table(&mut md, &summaries, None, Metric::InfoGain, "gain");
    assert!(md.is_empty());
}

#[test]
fn p_values_print_with_four_decimals_or_one_significant_digit() {
    assert_eq!(p_text(0.0), "<1e-300");
    assert_eq!(p_text(4.2e-7), "4e-7");
    assert_eq!(p_text(0.00123), "0.0012");
    assert_eq!(p_text(0.5), "0.5000");
}

#[test]
fn csv_columns_name_and_format_the_shared_and_the_study_figures() {
    let p = plan(1, vec![10], vec![Toy::Beta]);
    let (trials, _) = run_on(1, &p);
    let columns: [Column<Seen>; 4] = [
        Column::Policy,
        Column::InfoGain,
        Column::Spent,
        Column::Detail("map_value", |d| d.map_value.to_string()),
    ];
    let header: Vec<&str> = columns.iter().map(Column::header).collect();
    let row: Vec<String> = columns.iter().map(|c| c.value(&trials[0])).collect();
    assert_eq!(header, ["policy", "info_gain_nats", "spent", "map_value"]);
    assert_eq!(row, ["beta", "3.000000", "10", "0"]);
}
