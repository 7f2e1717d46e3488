//! The MVP simulation experiment (paper Sec. VII-D, Tables IV to VII): every policy on the same
//! maps at every budget, with optional prior knowledge, and the paired statistics of each
//! baseline against MCTS.

use std::fmt::Write as _;

use rand::SeedableRng;
use rayon::prelude::*;

use super::domain::{MvpError, MvpSetting};
use super::mission::{run_mvp_mission, MvpPolicy, MvpPolicyKind};
use super::world::{MvpWorld, CLASSES};
use crate::stats::{paired_comparison, summary, PairedComparison, Summary};
use planning::{derive_seed, PlanRng};

/// What to run.
#[derive(Debug, Clone, PartialEq)]
pub struct MvpStudyPlan {
    /// Number of random maps.
    pub maps: usize,
    /// Budgets.
    pub budgets: Vec<u32>,
    /// Policies.
    pub policies: Vec<MvpPolicyKind>,
    /// Seed of everything random.
    pub seed: u64,
    /// Experiment 1: the prior belief in each cell's true terrain class (an orbital map).
    pub terrain_prior: Option<f64>,
    /// Experiment 2: scientists' Dirichlet hyper-parameters for one terrain class.
    pub dirichlet_prior: Option<(usize, [f64; CLASSES])>,
}

/// One MVP trial.
#[derive(Debug, Clone, PartialEq)]
pub struct MvpTrial {
    /// Map index.
    pub map: usize,
    /// Budget.
    pub budget: u32,
    /// Policy.
    pub policy: MvpPolicyKind,
    /// Information gain on `W`, nats.
    pub info_gain: f64,
    /// Recognition score of `W`.
    pub recognition: f64,
    /// Moves.
    pub moves: u32,
    /// Spectrometer readings.
    pub nss_readings: u32,
    /// Budget spent.
    pub spent: u32,
    /// Whether the mission ended at the goal.
    pub at_goal: bool,
    /// Planning wall time, seconds.
    pub planning_time_s: f64,
}

/// Checks a plan before any work: every budget must reach the goal and priors must be valid.
pub fn check_mvp_plan(setting: &MvpSetting, plan: &MvpStudyPlan) -> Result<(), MvpError> {
    for &b in &plan.budgets {
        setting.check_budget(b)?;
    }
    let truth = vec![0u8; setting.config.grid_cells.pow(2)];
    setting.prior_belief(
        plan.terrain_prior.map(|p| (truth.as_slice(), p)),
        plan.dirichlet_prior,
    )?;
    Ok(())
}

/// The world of map `index`.
pub fn mvp_map(setting: &MvpSetting, seed: u64, index: usize) -> MvpWorld {
    let mut rng = PlanRng::seed_from_u64(derive_seed(seed, &[11, index as u64]));
    MvpWorld::generate(&setting.config, &mut rng)
}

/// Runs every trial on the current rayon pool; records are ordered by map, budget, policy.
pub fn run_mvp_study(
    setting: &MvpSetting,
    plan: &MvpStudyPlan,
    progress: &(dyn Fn() + Sync),
) -> Result<Vec<MvpTrial>, MvpError> {
    check_mvp_plan(setting, plan)?;
    let worlds: Vec<MvpWorld> = (0..plan.maps)
        .into_par_iter()
        .map(|m| mvp_map(setting, plan.seed, m))
        .collect();
    let mut jobs = Vec::new();
    for m in 0..plan.maps {
        for &b in &plan.budgets {
            for &p in &plan.policies {
                jobs.push((m, b, p));
            }
        }
    }
    jobs.into_par_iter()
        .map(|(m, budget, policy)| {
            let world = &worlds[m];
            let belief = setting.prior_belief(
                plan.terrain_prior.map(|p| (world.terrain(), p)),
                plan.dirichlet_prior,
            )?;
            let tag = MvpPolicyKind::ALL
                .iter()
                .position(|p| *p == policy)
                .unwrap_or(0) as u64;
            let mut planner = MvpPolicy::new(
                policy,
                setting,
                derive_seed(plan.seed, &[12, m as u64, u64::from(budget), tag]),
            );
            let noise = derive_seed(plan.seed, &[13, m as u64, u64::from(budget)]);
            let out = run_mvp_mission(setting, world, belief, budget, &mut planner, noise)
                .map_err(|e| MvpError::Prior(e.to_string()))?;
            progress();
            Ok(MvpTrial {
                map: m,
                budget,
                policy,
                info_gain: out.info_gain,
                recognition: out.recognition,
                moves: out.moves,
                nss_readings: out.nss_readings,
                spent: out.spent,
                at_goal: out.at_goal,
                planning_time_s: out.planning_time_s,
            })
        })
        .collect()
}

fn metric(
    records: &[MvpTrial],
    budget: u32,
    policy: MvpPolicyKind,
    f: fn(&MvpTrial) -> f64,
) -> Vec<f64> {
    let mut rows: Vec<&MvpTrial> = records
        .iter()
        .filter(|r| r.budget == budget && r.policy == policy)
        .collect();
    rows.sort_by_key(|r| r.map);
    rows.into_iter().map(f).collect()
}

fn title(p: MvpPolicyKind) -> &'static str {
    match p {
        MvpPolicyKind::Random => "Random",
        MvpPolicyKind::Greedy => "Greedy",
        MvpPolicyKind::Lawnmower => "Lawnmower",
        MvpPolicyKind::Mcts => "MCTS",
        MvpPolicyKind::Imcts => "iMCTS",
    }
}

/// The policy every other is compared with: informed MCTS when it ran, else the paper's MCTS.
pub fn mvp_reference_policy(policies: &[MvpPolicyKind]) -> Option<MvpPolicyKind> {
    [MvpPolicyKind::Imcts, MvpPolicyKind::Mcts]
        .into_iter()
        .find(|p| policies.contains(p))
}

fn p_text(p: f64) -> String {
    if p == 0.0 {
        "<1e-300".to_string()
    } else if p < 1e-3 {
        format!("{p:.0e}")
    } else {
        format!("{p:.3}")
    }
}

type Pick = fn(&MvpTrial) -> f64;

fn table(md: &mut String, records: &[MvpTrial], plan: &MvpStudyPlan, pick: Pick, digits: usize) {
    let reference_kind = mvp_reference_policy(&plan.policies);
    let baselines: Vec<MvpPolicyKind> = plan
        .policies
        .iter()
        .copied()
        .filter(|p| Some(*p) != reference_kind)
        .collect();
    let has_mcts = reference_kind.is_some();
    let reference_kind = reference_kind.unwrap_or(MvpPolicyKind::Mcts);
    let reference_title = title(reference_kind);
    let mut header = "| Budget |".to_string();
    let mut rule = "|---|".to_string();
    for b in &baselines {
        let _ = write!(header, " {0} mu | {0} sigma |", title(*b));
        rule.push_str("---|---|");
        if has_mcts {
            let _ = write!(header, " {0} p | {0} d |", title(*b));
            rule.push_str("---|---|");
        }
    }
    if has_mcts {
        let _ = write!(header, " {reference_title} mu | {reference_title} sigma |");
        rule.push_str("---|---|");
    }
    let _ = writeln!(md, "{header}\n{rule}");
    for &budget in &plan.budgets {
        let reference = metric(records, budget, reference_kind, pick);
        let mut row = format!("| {budget} |");
        for &b in &baselines {
            let values = metric(records, budget, b, pick);
            let s: Summary = summary(&values);
            let _ = write!(row, " {:.*} | {:.*} |", digits, s.mean, digits, s.sd);
            if has_mcts {
                match paired_comparison(&values, &reference) {
                    Ok(PairedComparison {
                        p_two_sided,
                        cohens_d,
                        ..
                    }) => {
                        let _ = write!(row, " {} | {:.2} |", p_text(p_two_sided), cohens_d);
                    }
                    Err(_) => row.push_str(" - | - |"),
                }
            }
        }
        if has_mcts {
            let s = summary(&reference);
            let _ = write!(row, " {:.*} | {:.*} |", digits, s.mean, digits, s.sd);
        }
        let _ = writeln!(md, "{row}");
    }
    let _ = writeln!(md);
}

/// The summary as Markdown in the layout of the paper's Tables IV and V, plus Tables VI / VII
/// (Lawnmower against MCTS) when prior knowledge was given.
pub fn mvp_summary_markdown(
    records: &[MvpTrial],
    plan: &MvpStudyPlan,
    iterations: usize,
) -> String {
    let mut md = String::new();
    let _ = writeln!(md, "# MVP study\n");
    let prior = match (plan.terrain_prior, plan.dirichlet_prior) {
        (Some(p), _) => {
            format!("Experiment 1: prior belief {p} in each cell's true terrain class.")
        }
        (None, Some((t, a))) => {
            format!("Experiment 2: Dirichlet prior {a:?} for terrain class {t} (others alpha = 1).")
        }
        (None, None) => "Uniform priors, alpha = 1.".to_string(),
    };
    let _ = writeln!(
        md,
        "{} maps, budgets {}, MCTS with {iterations} iterations, seed {}. {prior}\n",
        plan.maps,
        plan.budgets
            .iter()
            .map(u32::to_string)
            .collect::<Vec<_>>()
            .join(", "),
        plan.seed
    );
    let r = mvp_reference_policy(&plan.policies).map_or("MCTS", title);
    let _ = writeln!(
        md,
        "p: paired two-sided t-test over maps (baseline minus {r}). d: Cohen's d = (mean baseline - mean {r}) / \
         sqrt((sd_baseline^2 + sd_{r}^2) / 2); negative d means {r} did better.\n"
    );
    let _ = writeln!(
        md,
        "## Table tbl:mvpinfo-gain: information gain on W (nats)\n"
    );
    table(&mut md, records, plan, |r| r.info_gain, 1);
    let _ = writeln!(md, "## Table tbl:mvpacc-score: recognition score of W\n");
    table(&mut md, records, plan, |r| r.recognition, 3);
    let priors = plan.terrain_prior.is_some() || plan.dirichlet_prior.is_some();
    if priors
        && plan.policies.contains(&MvpPolicyKind::Lawnmower)
        && plan.policies.contains(&MvpPolicyKind::Mcts)
    {
        let label = if plan.terrain_prior.is_some() {
            "tbl:prior1"
        } else {
            "tbl:prior2"
        };
        for &budget in &plan.budgets {
            let _ = writeln!(
                md,
                "## Table {label}: Lawnmower against MCTS, budget {budget}\n"
            );
            let _ = writeln!(md, "| | Lawnmower | MCTS | p | d |\n|---|---|---|---|---|");
            for (name, pick, digits) in [
                ("I", (|r: &MvpTrial| r.info_gain) as Pick, 2usize),
                ("A", |r: &MvpTrial| r.recognition, 4),
            ] {
                let lm = metric(records, budget, MvpPolicyKind::Lawnmower, pick);
                let mc = metric(records, budget, MvpPolicyKind::Mcts, pick);
                let (sl, sm) = (summary(&lm), summary(&mc));
                let (p, d) = paired_comparison(&lm, &mc)
                    .map(|c| (p_text(c.p_two_sided), format!("{:.4}", c.cohens_d)))
                    .unwrap_or(("-".into(), "-".into()));
                let _ = writeln!(
                    md,
                    "| {name} | {:.*}({:.*}) | {:.*}({:.*}) | {p} | {d} |",
                    digits, sl.mean, digits, sl.sd, digits, sm.mean, digits, sm.sd
                );
            }
            let _ = writeln!(md);
        }
    }
    md
}
