//! The MVP simulation experiment (paper Sec. VII-D, Tables IV to VII): what the MVP study gives
//! the shared driver of [`crate::experiment`] (its maps, its policies, one goal-constrained
//! trial with optional prior knowledge), and its report, laid out like the paper's tables.

use std::fmt::Write as _;

use rand::SeedableRng;

use super::config::MvpLearning;
use super::domain::{MvpError, MvpSetting};
use super::mission::{run_mvp_mission, MvpOutcome, MvpPolicy, MvpPolicyKind};
use super::world::{MvpWorld, CLASSES};
use crate::experiment::{
    p_text, paired_note, reference_policy, resolution_table, run_trials, summarize, BudgetSummary,
    Column, ComparisonTable, Metric, Outcome, Report, Study, StudyPlan, StudyPolicy, Trial,
    TrialKey,
};
use planning::{derive_seed, PlanRng};

impl StudyPolicy for MvpPolicyKind {
    const ALL: &'static [Self] = &MvpPolicyKind::ALL;
    const REFERENCES: &'static [Self] = &[MvpPolicyKind::Mcts, MvpPolicyKind::Imcts];

    fn name(self) -> &'static str {
        MvpPolicyKind::name(self)
    }

    fn title(self) -> &'static str {
        match self {
            MvpPolicyKind::Random => "Random",
            MvpPolicyKind::Greedy => "Greedy",
            MvpPolicyKind::Lawnmower => "Lawnmower",
            MvpPolicyKind::Mcts => "MCTS",
            MvpPolicyKind::Imcts => "iMCTS",
        }
    }
}

/// What an MVP trial records beyond the shared figures.
#[derive(Debug, Clone, PartialEq)]
pub struct MvpDetail {
    /// Moves.
    pub moves: u32,
    /// Spectrometer readings.
    pub nss_readings: u32,
    /// Whether the mission ended at the goal.
    pub at_goal: bool,
}

/// One MVP trial: one policy on one map at one budget.
pub type MvpTrial = Trial<MvpPolicyKind, MvpDetail>;

/// The `trials.csv` column of the spectrometer readings.
pub(super) const NSS_READINGS: Column<MvpDetail> =
    Column::Detail("nss_readings", |d| d.nss_readings.to_string());

/// Prior knowledge given to every mission of the study.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct MvpPriors {
    /// Experiment 1: the prior belief in each cell's true terrain class (an orbital map).
    pub terrain: Option<f64>,
    /// Experiment 2: scientists' Dirichlet hyper-parameters for one terrain class.
    pub dirichlet: Option<(usize, [f64; CLASSES])>,
}

/// The world of map `index`.
pub fn mvp_map(setting: &MvpSetting, seed: u64, index: usize) -> MvpWorld {
    let mut rng = PlanRng::seed_from_u64(derive_seed(seed, &[11, index as u64]));
    MvpWorld::generate(&setting.config, &mut rng)
}

/// The MVP study over one setting and prior knowledge.
#[derive(Debug, Clone, Copy)]
pub struct MvpStudy<'a> {
    setting: &'a MvpSetting,
    priors: MvpPriors,
}

impl<'a> MvpStudy<'a> {
    /// The study over `setting` with `priors` given to every mission.
    pub fn new(setting: &'a MvpSetting, priors: MvpPriors) -> Self {
        Self { setting, priors }
    }
}

impl Study for MvpStudy<'_> {
    type Policy = MvpPolicyKind;
    type Map = MvpWorld;
    type Detail = MvpDetail;
    type Error = MvpError;

    /// Every budget must reach the goal and the priors must be valid.
    fn check(&self, plan: &StudyPlan<MvpPolicyKind>) -> Result<(), MvpError> {
        check_budgets(self.setting, plan)?;
        let truth = vec![0u8; self.setting.config.grid_cells.pow(2)];
        self.setting.prior_belief(
            self.priors.terrain.map(|p| (truth.as_slice(), p)),
            self.priors.dirichlet,
        )?;
        Ok(())
    }

    fn map(&self, seed: u64, index: usize) -> Result<MvpWorld, MvpError> {
        Ok(mvp_map(self.setting, seed, index))
    }

    fn trial(
        &self,
        world: &MvpWorld,
        key: &TrialKey<MvpPolicyKind>,
    ) -> Result<Outcome<MvpDetail>, MvpError> {
        Ok(self.mission(world, key)?.into())
    }
}

impl MvpStudy<'_> {
    /// The whole mission of a trial (path and final belief included): what [`Study::trial`]
    /// summarises, so a trial of the study can be replayed and drawn.
    pub fn mission(
        &self,
        world: &MvpWorld,
        key: &TrialKey<MvpPolicyKind>,
    ) -> Result<MvpOutcome, MvpError> {
        let belief = self.setting.prior_belief(
            self.priors.terrain.map(|p| (world.terrain(), p)),
            self.priors.dirichlet,
        )?;
        let mut planner = MvpPolicy::new(key.policy, self.setting, key.planner_seed(12));
        Ok(run_mvp_mission(
            self.setting,
            world,
            belief,
            key.budget,
            &mut planner,
            key.noise_seed(13),
        )?)
    }
}

/// Every budget of the plan must reach the goal.
pub(super) fn check_budgets(
    setting: &MvpSetting,
    plan: &StudyPlan<MvpPolicyKind>,
) -> Result<(), MvpError> {
    plan.budgets
        .iter()
        .try_for_each(|&b| setting.check_budget(b))
}

impl From<MvpOutcome> for Outcome<MvpDetail> {
    fn from(out: MvpOutcome) -> Self {
        Outcome {
            info_gain: out.info_gain,
            recognition: out.recognition,
            spent: out.spent,
            planning_time_s: out.planning_time_s,
            detail: MvpDetail {
                moves: out.moves,
                nss_readings: out.nss_readings,
                at_goal: out.at_goal,
            },
        }
    }
}

impl Report for MvpStudy<'_> {
    const NAME: &'static str = "MVP study";
    const COLUMNS: &'static [Column<MvpDetail>] = &[
        Column::Map,
        Column::Budget,
        Column::Policy,
        Column::InfoGain,
        Column::Recognition,
        Column::Detail("moves", |d| d.moves.to_string()),
        NSS_READINGS,
        Column::Spent,
        Column::Detail("at_goal", |d| d.at_goal.to_string()),
        Column::PlanningTime,
    ];

    /// Laid out like the paper's Tables IV and V, plus Tables VI / VII (Lawnmower against MCTS)
    /// when prior knowledge was given.
    fn summary_markdown(&self, plan: &StudyPlan<MvpPolicyKind>, trials: &[MvpTrial]) -> String {
        let mut md = String::new();
        let _ = writeln!(md, "# MVP study\n");
        let prior = match (self.priors.terrain, self.priors.dirichlet) {
            (Some(p), _) => {
                format!("Experiment 1: prior belief {p} in each cell's true terrain class.")
            }
            (None, Some((t, a))) => format!(
                "Experiment 2: Dirichlet prior {a:?} for terrain class {t} (others alpha = 1)."
            ),
            (None, None) => "Uniform priors, alpha = 1.".to_string(),
        };
        let learning = match self.setting.config.learning {
            MvpLearning::EveryObservedCell => {
                "P(W | T) learned from every observed cell (the paper's update as written)."
            }
            MvpLearning::SpectrometerCells => {
                "P(W | T) learned from the cells the spectrometer read only \
                 (`learning = \"spectrometer_cells\"`)."
            }
        };
        let _ = writeln!(
            md,
            "{} maps, budgets {}, MCTS with {} iterations, seed {}. {prior} {learning}\n",
            plan.maps,
            plan.budget_list(),
            self.setting.config.mcts.iterations,
            plan.seed
        );
        let reference = reference_policy(&plan.policies);
        let _ = writeln!(md, "{}\n", paired_note(reference, "same map"));
        let summaries = summarize(trials, plan, reference);
        for (label, caption, metric, digits) in [
            (
                "tbl:mvpinfo-gain",
                "information gain on W (nats)",
                Metric::InfoGain,
                1,
            ),
            (
                "tbl:mvpacc-score",
                "recognition score of W",
                Metric::Recognition,
                3,
            ),
        ] {
            let table = ComparisonTable {
                label,
                caption,
                budget_header: "Budget",
                metric,
                means: Some(digits),
                d_digits: 2,
            };
            table.write(&mut md, &summaries, plan, reference);
        }
        resolution_table(
            &mut md,
            &summaries,
            reference,
            Metric::InfoGain,
            "information gain on W",
        );
        let priors = self.priors.terrain.is_some() || self.priors.dirichlet.is_some();
        if priors
            && plan.policies.contains(&MvpPolicyKind::Lawnmower)
            && plan.policies.contains(&MvpPolicyKind::Mcts)
        {
            let label = if self.priors.terrain.is_some() {
                "tbl:prior1"
            } else {
                "tbl:prior2"
            };
            for s in summarize(trials, plan, Some(MvpPolicyKind::Mcts)) {
                lawnmower_table(&mut md, label, &s);
            }
        }
        md
    }
}

/// Table VI or VII at one budget: the Lawnmower against MCTS (`s` compares with MCTS).
fn lawnmower_table(md: &mut String, label: &str, s: &BudgetSummary<MvpPolicyKind>) {
    let _ = writeln!(
        md,
        "## Table {label}: Lawnmower against MCTS, budget {}\n",
        s.budget
    );
    let _ = writeln!(md, "| | Lawnmower | MCTS | p | d |\n|---|---|---|---|---|");
    let (Some(lawnmower), Some(mcts)) = (
        s.figures(MvpPolicyKind::Lawnmower),
        s.figures(MvpPolicyKind::Mcts),
    ) else {
        return;
    };
    let test = s
        .comparisons
        .iter()
        .find(|c| c.policy == MvpPolicyKind::Lawnmower);
    for (name, metric, digits) in [("I", Metric::InfoGain, 2), ("A", Metric::Recognition, 4)] {
        let (l, m) = (lawnmower.get(metric), mcts.get(metric));
        let (p, d) = match test.map(|c| c.get(metric)) {
            Some(Ok(c)) => (p_text(c.p_two_sided), format!("{:.4}", c.cohens_d)),
            _ => ("-".into(), "-".into()),
        };
        let _ = writeln!(
            md,
            "| {name} | {:.*}({:.*}) | {:.*}({:.*}) | {p} | {d} |",
            digits, l.mean, digits, l.sd, digits, m.mean, digits, m.sd
        );
    }
    let _ = writeln!(md);
}

/// Checks the plan ([`Study::check`]), then runs every trial on the current rayon pool
/// ([`run_trials`]); `progress` is called once per trial.
///
/// # Errors
///
/// A budget that cannot reach the goal, a bad prior, or a mission whose learning failed.
pub fn run_mvp_study(
    setting: &MvpSetting,
    priors: MvpPriors,
    plan: &StudyPlan<MvpPolicyKind>,
    progress: &(dyn Fn() + Sync),
) -> Result<Vec<MvpTrial>, MvpError> {
    run_trials(&MvpStudy::new(setting, priors), plan, progress)
}
