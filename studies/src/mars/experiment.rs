//! The Mars simulation experiment (paper Sec. VI-C, Tables I and II, Fig. 6): what the Mars study
//! gives the shared driver of [`crate::experiment`] (its maps and start poses, its policies, one
//! trial), and its report, laid out like the paper's tables.

use std::convert::Infallible;
use std::fmt::Write as _;

use rand::{Rng, SeedableRng};

use super::domain::MarsSetting;
use super::geometry::GridPose;
use super::mission::{run_mission, MarsPolicy, MissionOutcome, PolicyKind};
use super::rooms::{Walls, WorldKind};
use super::world::MarsWorld;
use crate::experiment::{
    paired_note, reference_policy, resolution_table, run_trials, summarize, BudgetSummary, Column,
    ComparisonTable, Metric, Outcome, Report, Study, StudyPlan, StudyPolicy, Trial, TrialKey,
};
use planning::{derive_seed, PlanRng};

impl StudyPolicy for PolicyKind {
    const ALL: &'static [Self] = &PolicyKind::ALL;
    const REFERENCES: &'static [Self] = &[PolicyKind::Mcts, PolicyKind::Imcts];

    fn name(self) -> &'static str {
        PolicyKind::name(self)
    }

    fn title(self) -> &'static str {
        match self {
            PolicyKind::Random => "Random",
            PolicyKind::Fixed => "Fixed",
            PolicyKind::Greedy => "Greedy",
            PolicyKind::Mcts => "MCTS",
            PolicyKind::Imcts => "iMCTS",
        }
    }
}

/// What a Mars trial records beyond the shared figures.
#[derive(Debug, Clone, PartialEq)]
pub struct MarsDetail {
    /// Start pose (shared by every policy and budget on this map).
    pub start: GridPose,
    /// Camera actions taken.
    pub camera_actions: u32,
    /// UV actions taken.
    pub uv_actions: u32,
}

/// One Mars trial: one policy on one map at one budget.
pub type MarsTrial = Trial<PolicyKind, MarsDetail>;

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

/// One map of the Mars study, shared by every policy and budget.
#[derive(Debug, Clone)]
pub struct MarsMap {
    /// The world.
    pub world: MarsWorld,
    /// The start pose.
    pub start: GridPose,
    /// In the rooms world, the ridges.
    pub walls: Option<Walls>,
    /// In the rooms world, the setting with the ridges' motions removed.
    pub walled: Option<MarsSetting>,
}

/// The Mars study over one setting.
#[derive(Debug, Clone, Copy)]
pub struct MarsStudy<'a> {
    setting: &'a MarsSetting,
}

impl<'a> MarsStudy<'a> {
    /// The study over `setting`.
    pub fn new(setting: &'a MarsSetting) -> Self {
        Self { setting }
    }
}

impl MarsStudy<'_> {
    /// The whole mission of a trial (path and final belief included): what [`Study::trial`]
    /// summarises, so a trial of the study can be replayed and drawn.
    pub fn mission(&self, map: &MarsMap, key: &TrialKey<PolicyKind>) -> MissionOutcome {
        let setting = map.walled.as_ref().unwrap_or(self.setting);
        let mut planner = MarsPolicy::new(key.policy, setting, key.planner_seed(2));
        run_mission(
            setting,
            &map.world,
            map.start,
            key.budget,
            &mut planner,
            key.noise_seed(3),
        )
    }
}

impl Study for MarsStudy<'_> {
    type Policy = PolicyKind;
    type Map = MarsMap;
    type Detail = MarsDetail;
    type Error = Infallible;

    fn map(&self, seed: u64, index: usize) -> Result<MarsMap, Infallible> {
        let (world, start, walls) = study_map_with_walls(self.setting, seed, index);
        let walled = walls.as_ref().map(|walls| {
            let mut s = self.setting.clone();
            s.restrict_motions(|pose, motion| walls.allows(pose, motion));
            s
        });
        Ok(MarsMap {
            world,
            start,
            walls,
            walled,
        })
    }

    fn trial(
        &self,
        map: &MarsMap,
        key: &TrialKey<PolicyKind>,
    ) -> Result<Outcome<MarsDetail>, Infallible> {
        let outcome = self.mission(map, key);
        Ok(Outcome {
            info_gain: outcome.info_gain,
            recognition: outcome.recognition,
            spent: outcome.spent,
            planning_time_s: outcome.planning_time_s,
            detail: MarsDetail {
                start: map.start,
                camera_actions: outcome.camera_actions,
                uv_actions: outcome.uv_actions,
            },
        })
    }
}

impl Report for MarsStudy<'_> {
    const NAME: &'static str = "Mars study";
    const COLUMNS: &'static [Column<MarsDetail>] = &[
        Column::Map,
        Column::Budget,
        Column::Policy,
        Column::Detail("start_x", |d| d.start.x.to_string()),
        Column::Detail("start_y", |d| d.start.y.to_string()),
        Column::Detail("start_heading", |d| d.start.heading.to_string()),
        Column::InfoGain,
        Column::Recognition,
        Column::Detail("camera_actions", |d| d.camera_actions.to_string()),
        Column::Detail("uv_actions", |d| d.uv_actions.to_string()),
        Column::Spent,
        Column::PlanningTime,
    ];

    /// Laid out like the paper's Tables I and II, then every policy's means.
    fn summary_markdown(&self, plan: &StudyPlan<PolicyKind>, trials: &[MarsTrial]) -> String {
        let config = &self.setting.config;
        let reference = reference_policy(&plan.policies);
        let summaries = summarize(trials, plan, reference);
        let mut md = String::new();
        let _ = writeln!(md, "# Mars exploration study\n");
        let _ = writeln!(
            md,
            "{} maps ({}x{} location cells, {} world, random start pose per map), budgets {}, MCTS with {} iterations per decision, seed {}.\n",
            plan.maps,
            config.grid_cells,
            config.rows(),
            config.world.name(),
            plan.budget_list(),
            config.mcts.iterations,
            plan.seed
        );
        let _ = writeln!(
            md,
            "{}\n",
            paired_note(reference, "same map and start pose")
        );
        for (label, caption, metric) in [
            (
                "infoPval",
                "P-values and Cohen's d comparing information gain",
                Metric::InfoGain,
            ),
            (
                "recogPval",
                "P-values and Cohen's d comparing recognition scores",
                Metric::Recognition,
            ),
        ] {
            let table = ComparisonTable {
                label,
                caption,
                budget_header: "Sensing budget",
                metric,
                means: None,
                d_digits: 4,
            };
            table.write(&mut md, &summaries, plan, reference);
        }
        means_table(&mut md, &summaries);
        resolution_table(
            &mut md,
            &summaries,
            reference,
            Metric::InfoGain,
            "information gain",
        );
        md
    }
}

/// Every policy's mean and standard deviation of both metrics, one row per budget and policy.
fn means_table(md: &mut String, summaries: &[BudgetSummary<PolicyKind>]) {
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
                p.policy.title(),
                p.info_gain.mean,
                p.info_gain.sd,
                p.recognition.mean,
                p.recognition.sd
            );
        }
    }
}

/// Runs every trial of the plan on the current rayon pool ([`run_trials`]); `progress` is called
/// once per trial.
pub fn run_study(
    setting: &MarsSetting,
    plan: &StudyPlan<PolicyKind>,
    progress: &(dyn Fn() + Sync),
) -> Vec<MarsTrial> {
    match run_trials(&MarsStudy::new(setting), plan, progress) {
        Ok(trials) => trials,
        Err(never) => match never {},
    }
}
