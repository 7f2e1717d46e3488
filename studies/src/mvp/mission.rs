//! One simulated MVP mission: plan, observe (camera always, spectrometer when staying), learn,
//! pay, until no action is feasible, which by the goal constraint happens only at the goal.

use std::time::Instant;

use rand::SeedableRng;

use super::belief::MvpBelief;
use super::domain::{MvpAction, MvpDomain, MvpSetting};
use super::lawnmower::LawnmowerPlanner;
use super::world::MvpWorld;
use knowledge::DirichletError;
use planning::{GreedyPlanner, ImctsPlanner, MctsPlanner, PlanRng, Planner, RandomPlanner};

/// The planners of the MVP study.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum MvpPolicyKind {
    /// A feasible action uniformly at random.
    Random,
    /// Expected information gain on `W` per unit cost.
    Greedy,
    /// The back-and-forth coverage path with NSS readings at uniform intervals.
    Lawnmower,
    /// MCTS with goal feasibility masked in the tree and in rollouts (MCTS-50 by default).
    Mcts,
    /// Informed MCTS over the study's gain model, goal feasibility masked likewise.
    Imcts,
}

impl MvpPolicyKind {
    /// All, in the order of the paper's tables.
    pub const ALL: [MvpPolicyKind; 5] = [
        MvpPolicyKind::Greedy,
        MvpPolicyKind::Random,
        MvpPolicyKind::Lawnmower,
        MvpPolicyKind::Mcts,
        MvpPolicyKind::Imcts,
    ];

    /// The command-line name.
    pub fn name(self) -> &'static str {
        match self {
            MvpPolicyKind::Random => "random",
            MvpPolicyKind::Greedy => "greedy",
            MvpPolicyKind::Lawnmower => "lawnmower",
            MvpPolicyKind::Mcts => "mcts",
            MvpPolicyKind::Imcts => "imcts",
        }
    }

    /// Parses a command-line name.
    pub fn parse(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|p| p.name() == name)
    }
}

/// A planner of any MVP kind.
#[derive(Debug, Clone)]
pub enum MvpPolicy {
    /// Random.
    Random(RandomPlanner),
    /// Greedy.
    Greedy(GreedyPlanner),
    /// Lawnmower.
    Lawnmower(LawnmowerPlanner),
    /// MCTS.
    Mcts(MctsPlanner),
    /// Informed MCTS.
    Imcts(ImctsPlanner),
}

impl MvpPolicy {
    /// A seeded planner.
    pub fn new(kind: MvpPolicyKind, setting: &MvpSetting, seed: u64) -> Self {
        match kind {
            MvpPolicyKind::Random => Self::Random(RandomPlanner::new(seed)),
            MvpPolicyKind::Greedy => {
                Self::Greedy(GreedyPlanner::new(setting.config.greedy_samples, seed))
            }
            MvpPolicyKind::Lawnmower => Self::Lawnmower(LawnmowerPlanner::new()),
            MvpPolicyKind::Mcts => Self::Mcts(MctsPlanner::new(setting.config.mcts, seed)),
            MvpPolicyKind::Imcts => Self::Imcts(ImctsPlanner::new(setting.config.imcts, seed)),
        }
    }

    /// The next action.
    pub fn plan(&mut self, domain: &MvpDomain<'_>) -> Option<MvpAction> {
        match self {
            Self::Random(p) => p.plan(domain),
            Self::Greedy(p) => p.plan(domain),
            Self::Lawnmower(p) => p.plan(domain),
            Self::Mcts(p) => p.plan(domain),
            Self::Imcts(p) => p.plan(domain),
        }
    }
}

/// What one MVP mission achieved.
#[derive(Debug, Clone)]
pub struct MvpOutcome {
    /// Sum over cells of the entropy of `W` before minus after, nats.
    pub info_gain: f64,
    /// Mean over cells of the final belief in the true water class.
    pub recognition: f64,
    /// Moves made.
    pub moves: u32,
    /// Spectrometer readings made.
    pub nss_readings: u32,
    /// Budget spent.
    pub spent: u32,
    /// True when the mission ended in the goal cell.
    pub at_goal: bool,
    /// Wall time spent planning, seconds.
    pub planning_time_s: f64,
    /// Cells visited, the start first.
    pub path: Vec<usize>,
    /// The final belief.
    pub belief: MvpBelief,
}

/// Runs one mission from the configured start with `budget`; `seed` drives the sensor noise.
pub fn run_mvp_mission(
    setting: &MvpSetting,
    world: &MvpWorld,
    mut belief: MvpBelief,
    budget: u32,
    policy: &mut MvpPolicy,
    seed: u64,
) -> Result<MvpOutcome, DirichletError> {
    let mut noise = PlanRng::seed_from_u64(seed);
    let initial = belief.total_entropy();
    let mut cell = setting.start_cell();
    let mut remaining = budget;
    let (mut moves, mut nss_readings) = (0, 0);
    let mut planning_time_s = 0.0;
    let mut path = vec![cell];
    let mut feasible = Vec::new();
    loop {
        let domain = MvpDomain {
            setting,
            belief: &belief,
            cell,
            remaining,
        };
        let started = Instant::now();
        let choice = policy.plan(&domain);
        planning_time_s += started.elapsed().as_secs_f64();
        let Some(action) = choice else { break };
        setting.feasible_actions(cell, remaining, &mut feasible);
        if !feasible.contains(&action) {
            tracing::error!(?action, remaining, "planner proposed an infeasible action");
            break;
        }
        let Some(next) = setting.next_cell(cell, action) else {
            break;
        };
        remaining -= setting.cost(action);
        cell = next;
        if action == MvpAction::Nss {
            nss_readings += 1;
            let z = world.observe_water(cell, &setting.config, &mut noise);
            belief.observe_water(cell, &setting.nss_likelihood(usize::from(z)))?;
        } else {
            moves += 1;
        }
        let z = world.observe_terrain(cell, &setting.config, &mut noise);
        belief.observe_terrain(
            cell,
            &setting.camera_log_likelihood(usize::from(z)),
            &setting.kernel,
        )?;
        path.push(cell);
    }
    Ok(MvpOutcome {
        info_gain: initial - belief.total_entropy(),
        recognition: belief.recognition(world.water()),
        moves,
        nss_readings,
        spent: budget - remaining,
        at_goal: cell == setting.goal_cell(),
        planning_time_s,
        path,
        belief,
    })
}
