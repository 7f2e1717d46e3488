//! The Mars simulation experiment (paper Sec. VI-C, Tables I and II, Fig. 6): every policy on the
//! same maps and start poses at every budget, trials in parallel, and the paired statistics of
//! each baseline against MCTS.

use std::fmt::Write as _;

use rand::{Rng, SeedableRng};
use rayon::prelude::*;

use super::domain::MarsSetting;
use super::geometry::GridPose;
use super::mission::{run_mission, MarsPolicy, PolicyKind};
use super::rooms::{Walls, WorldKind};
use super::world::MarsWorld;
use crate::stats::{paired_comparison, summary, PairedComparison, Summary};
use planning::{derive_seed, PlanRng};

/// What to run.
#[derive(Debug, Clone, PartialEq)]
pub struct StudyPlan {
    /// Number of random maps (each with its own random start pose).
    pub maps: usize,
    /// Sensing budgets, in cost units.
    pub budgets: Vec<u32>,
    /// Policies to compare.
    pub policies: Vec<PolicyKind>,
    /// Seed of everything random in the study.
    pub seed: u64,
}

/// One trial: one policy on one map at one budget.
#[derive(Debug, Clone, PartialEq)]
pub struct TrialRecord {
    /// Map index.
    pub map: usize,
    /// Sensing budget.
    pub budget: u32,
    /// The policy.
    pub policy: PolicyKind,
    /// Start pose (shared by every policy and budget on this map).
    pub start: GridPose,
    /// Information gain over the map, nats.
    pub info_gain: f64,
    /// Recognition score.
    pub recognition: f64,
    /// Camera actions taken.
    pub camera_actions: u32,
    /// UV actions taken.
    pub uv_actions: u32,
    /// Budget spent.
    pub spent: u32,
    /// Wall time spent planning, seconds.
    pub planning_time_s: f64,
}

/// The world and start pose of map `index` of a study seeded with `seed`.
pub fn study_map(setting: &MarsSetting, seed: u64, index: usize) -> (MarsWorld, GridPose) {
    let (world, start, _) = study_map_with_walls(setting, seed, index);
    (world, start)
}

/// The world, start pose and (in the rooms world) ridges of map `index`. The open world draws
/// exactly the random numbers it always has, so the paper's tables stay reproducible.
pub fn study_map_with_walls(
    setting: &MarsSetting,
    seed: u64,
    index: usize,
) -> (MarsWorld, GridPose, Option<Walls>) {
    let mut rng = PlanRng::seed_from_u64(derive_seed(seed, &[1, index as u64]));
    let world = MarsWorld::generate(&setting.config, &setting.model, &mut rng);
    match setting.config.world {
        WorldKind::Open => {
            let g = setting.config.grid_cells as i32;
            let h = setting.config.rows() as i32;
            let start = GridPose {
                x: rng.random_range(0..g),
                y: rng.random_range(0..h),
                heading: rng.random_range(0..8),
            };
            (world, start, None)
        }
        WorldKind::Rooms => {
            let walls = Walls::rooms(&setting.config, &mut rng);
            let start = walls.start_pose(&mut rng);
            (world, start, Some(walls))
        }
    }
}

/// Runs every trial of the plan on the current rayon pool; `progress` is called once per trial.
/// Records come back ordered by map, budget, then policy, whatever the scheduling.
pub fn run_study(
    setting: &MarsSetting,
    plan: &StudyPlan,
    progress: &(dyn Fn() + Sync),
) -> Vec<TrialRecord> {
    let maps: Vec<(MarsWorld, GridPose, Option<MarsSetting>)> = (0..plan.maps)
        .into_par_iter()
        .map(|m| {
            let (world, start, walls) = study_map_with_walls(setting, plan.seed, m);
            let walled = walls.map(|walls| {
                let mut s = setting.clone();
                s.restrict_motions(|pose, motion| walls.allows(pose, motion));
                s
            });
            (world, start, walled)
        })
        .collect();
    let mut jobs = Vec::new();
    for m in 0..plan.maps {
        for &budget in &plan.budgets {
            for &policy in &plan.policies {
                jobs.push((m, budget, policy));
            }
        }
    }
    jobs.into_par_iter()
        .map(|(m, budget, policy)| {
            let (world, start, walled) = &maps[m];
            let setting = walled.as_ref().unwrap_or(setting);
            let tag = PolicyKind::ALL
                .iter()
                .position(|p| *p == policy)
                .unwrap_or(0) as u64;
            let mut planner = MarsPolicy::new(
                policy,
                setting,
                derive_seed(plan.seed, &[2, m as u64, u64::from(budget), tag]),
            );
            let noise = derive_seed(plan.seed, &[3, m as u64, u64::from(budget)]);
            let outcome = run_mission(setting, world, *start, budget, &mut planner, noise);
            progress();
            TrialRecord {
                map: m,
                budget,
                policy,
                start: *start,
                info_gain: outcome.info_gain,
                recognition: outcome.recognition,
                camera_actions: outcome.camera_actions,
                uv_actions: outcome.uv_actions,
                spent: outcome.spent,
                planning_time_s: outcome.planning_time_s,
            }
        })
        .collect()
}

/// Mean and standard deviation of one metric for one policy at one budget.
#[derive(Debug, Clone, PartialEq)]
pub struct PolicyFigures {
    /// The policy.
    pub policy: PolicyKind,
    /// Information gain.
    pub info_gain: Summary,
    /// Recognition score.
    pub recognition: Summary,
}

/// One baseline against the reference policy at one budget.
#[derive(Debug, Clone, PartialEq)]
pub struct BaselineComparison {
    /// The baseline.
    pub policy: PolicyKind,
    /// Paired test on information gain (baseline minus reference).
    pub info_gain: PairedComparison,
    /// Paired test on recognition.
    pub recognition: PairedComparison,
}

/// The figures of one budget.
#[derive(Debug, Clone, PartialEq)]
pub struct BudgetSummary {
    /// The budget.
    pub budget: u32,
    /// Per policy, in plan order.
    pub policies: Vec<PolicyFigures>,
    /// Each baseline against the reference policy (empty when neither MCTS ran).
    pub comparisons: Vec<BaselineComparison>,
}

fn metric(
    records: &[TrialRecord],
    budget: u32,
    policy: PolicyKind,
    f: fn(&TrialRecord) -> f64,
) -> Vec<f64> {
    let mut rows: Vec<&TrialRecord> = records
        .iter()
        .filter(|r| r.budget == budget && r.policy == policy)
        .collect();
    rows.sort_by_key(|r| r.map);
    rows.into_iter().map(f).collect()
}

/// The policy every other is compared with: informed MCTS when it ran, else the paper's MCTS.
pub fn reference_policy(policies: &[PolicyKind]) -> Option<PolicyKind> {
    [PolicyKind::Imcts, PolicyKind::Mcts]
        .into_iter()
        .find(|p| policies.contains(p))
}

/// Summarises the records per budget; baselines are compared with the reference policy
/// ([`reference_policy`]) on the same maps.
pub fn summarize(records: &[TrialRecord], plan: &StudyPlan) -> Vec<BudgetSummary> {
    plan.budgets
        .iter()
        .map(|&budget| {
            let policies = plan
                .policies
                .iter()
                .map(|&p| PolicyFigures {
                    policy: p,
                    info_gain: summary(&metric(records, budget, p, |r| r.info_gain)),
                    recognition: summary(&metric(records, budget, p, |r| r.recognition)),
                })
                .collect();
            let mut comparisons = Vec::new();
            if let Some(reference) = reference_policy(&plan.policies) {
                let ref_gain = metric(records, budget, reference, |r| r.info_gain);
                let ref_recog = metric(records, budget, reference, |r| r.recognition);
                for &p in plan.policies.iter().filter(|p| **p != reference) {
                    let gain =
                        paired_comparison(&metric(records, budget, p, |r| r.info_gain), &ref_gain);
                    let recog = paired_comparison(
                        &metric(records, budget, p, |r| r.recognition),
                        &ref_recog,
                    );
                    if let (Ok(info_gain), Ok(recognition)) = (gain, recog) {
                        comparisons.push(BaselineComparison {
                            policy: p,
                            info_gain,
                            recognition,
                        });
                    }
                }
            }
            BudgetSummary {
                budget,
                policies,
                comparisons,
            }
        })
        .collect()
}

fn title(p: PolicyKind) -> &'static str {
    match p {
        PolicyKind::Random => "Random",
        PolicyKind::Fixed => "Fixed",
        PolicyKind::Greedy => "Greedy",
        PolicyKind::Mcts => "MCTS",
        PolicyKind::Imcts => "iMCTS",
    }
}

fn p_text(p: f64) -> String {
    if p == 0.0 {
        "<1e-300".to_string()
    } else if p < 1e-3 {
        format!("{p:.0e}")
    } else {
        format!("{p:.4}")
    }
}

/// The summary as Markdown, laid out like the paper's Tables I and II.
pub fn summary_markdown(
    summaries: &[BudgetSummary],
    plan: &StudyPlan,
    iterations: usize,
    world: (usize, usize, &str),
) -> String {
    let mut md = String::new();
    let reference = reference_policy(&plan.policies).map_or("MCTS", title);
    let _ = writeln!(md, "# Mars exploration study\n");
    let _ = writeln!(
        md,
        "{} maps ({}x{} location cells, {} world, random start pose per map), budgets {}, MCTS with {} iterations per decision, seed {}.\n",
        plan.maps,
        world.0,
        world.1,
        world.2,
        plan.budgets.iter().map(u32::to_string).collect::<Vec<_>>().join(", "),
        iterations,
        plan.seed
    );
    let _ = writeln!(
        md,
        "p: paired two-sided t-test over maps (baseline minus {reference}, same map and start pose). \
         d: Cohen's d = (mean baseline - mean {reference}) / pooled SD, pooled SD = sqrt((sd_baseline^2 + sd_{reference}^2) / 2); \
         negative d means {reference} did better, as in the paper.\n"
    );
    for (label, caption, pick) in [
        (
            "infoPval",
            "P-values and Cohen's d comparing information gain",
            (|c: &BaselineComparison| &c.info_gain) as fn(&BaselineComparison) -> &PairedComparison,
        ),
        (
            "recogPval",
            "P-values and Cohen's d comparing recognition scores",
            |c: &BaselineComparison| &c.recognition,
        ),
    ] {
        let _ = writeln!(md, "## Table {label}: {caption}\n");
        let baselines: Vec<PolicyKind> = summaries
            .first()
            .map(|s| s.comparisons.iter().map(|c| c.policy).collect())
            .unwrap_or_default();
        if baselines.is_empty() {
            let _ = writeln!(md, "(needs MCTS or iMCTS and at least one baseline)\n");
            continue;
        }
        let mut header = "| Sensing budget |".to_string();
        let mut rule = "|---|".to_string();
        for b in &baselines {
            let _ = write!(header, " {} p | {} d |", title(*b), title(*b));
            rule.push_str("---|---|");
        }
        let _ = writeln!(md, "{header}\n{rule}");
        for s in summaries {
            let mut row = format!("| {} |", s.budget);
            for c in &s.comparisons {
                let t = pick(c);
                let _ = write!(row, " {} | {:.4} |", p_text(t.p_two_sided), t.cohens_d);
            }
            let _ = writeln!(md, "{row}");
        }
        let _ = writeln!(md);
    }
    let _ = writeln!(md, "## Means and standard deviations\n");
    let _ = writeln!(
        md,
        "| Budget | Policy | Information gain (nats) | Recognition score |"
    );
    let _ = writeln!(md, "|---|---|---|---|");
    for s in summaries {
        for p in &s.policies {
            let _ = writeln!(
                md,
                "| {} | {} | {:.2} ({:.2}) | {:.4} ({:.4}) |",
                s.budget,
                title(p.policy),
                p.info_gain.mean,
                p.info_gain.sd,
                p.recognition.mean,
                p.recognition.sd
            );
        }
    }
    md
}
