//! One simulated Mars mission (Alg. 2's Main loop in the abstract world): plan, take the
//! observation from ground truth, update the belief, pay the cost, until the budget is spent.

use std::time::Instant;

use rand::SeedableRng;

use super::belief::MarsBelief;
use super::domain::{MarsDomain, MarsSetting};
use super::fixed::FixedPlanner;
use super::geometry::{GridPose, MarsAction, Sensor};
use super::world::MarsWorld;
use planning::{GreedyPlanner, ImctsPlanner, MctsPlanner, PlanRng, Planner, RandomPlanner};

/// The planners of the Mars study.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum PolicyKind {
    /// A feasible action uniformly at random.
    Random,
    /// The five-stage fixed cycle.
    Fixed,
    /// One-step expected information gain per unit cost.
    Greedy,
    /// The paper's Monte Carlo tree search (Alg. 2).
    Mcts,
    /// Informed MCTS: expected-gain rollouts per unit cost, max backups (the missions' default).
    Imcts,
}

impl PolicyKind {
    /// All policies, in the order of the paper's tables.
    pub const ALL: [PolicyKind; 5] = [
        PolicyKind::Random,
        PolicyKind::Fixed,
        PolicyKind::Greedy,
        PolicyKind::Mcts,
        PolicyKind::Imcts,
    ];

    /// The policy's name on the command line and in tables.
    pub fn name(self) -> &'static str {
        match self {
            PolicyKind::Random => "random",
            PolicyKind::Fixed => "fixed",
            PolicyKind::Greedy => "greedy",
            PolicyKind::Mcts => "mcts",
            PolicyKind::Imcts => "imcts",
        }
    }

    /// Parses a policy name.
    pub fn parse(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|p| p.name() == name)
    }
}

/// A planner of any of the study's kinds.
#[derive(Debug, Clone)]
pub enum MarsPolicy {
    /// See [`PolicyKind::Random`].
    Random(RandomPlanner),
    /// See [`PolicyKind::Fixed`].
    Fixed(FixedPlanner),
    /// See [`PolicyKind::Greedy`].
    Greedy(GreedyPlanner),
    /// See [`PolicyKind::Mcts`].
    Mcts(MctsPlanner),
    /// See [`PolicyKind::Imcts`].
    Imcts(ImctsPlanner),
}

impl MarsPolicy {
    /// A seeded planner of a kind, configured by the setting.
    pub fn new(kind: PolicyKind, setting: &MarsSetting, seed: u64) -> Self {
        match kind {
            PolicyKind::Random => Self::Random(RandomPlanner::new(seed)),
            PolicyKind::Fixed => Self::Fixed(FixedPlanner::new()),
            PolicyKind::Greedy => {
                Self::Greedy(GreedyPlanner::new(setting.config.greedy_samples, seed))
            }
            PolicyKind::Mcts => Self::Mcts(MctsPlanner::new(setting.config.mcts, seed)),
            PolicyKind::Imcts => Self::Imcts(ImctsPlanner::new(setting.config.imcts, seed)),
        }
    }

    /// Chooses the next action.
    pub fn plan(&mut self, domain: &MarsDomain<'_>) -> Option<MarsAction> {
        match self {
            Self::Random(p) => p.plan(domain),
            Self::Fixed(p) => p.plan(domain),
            Self::Greedy(p) => p.plan(domain),
            Self::Mcts(p) => p.plan(domain),
            Self::Imcts(p) => p.plan(domain),
        }
    }
}

/// What one mission achieved.
#[derive(Debug, Clone)]
pub struct MissionOutcome {
    /// Sum over cells of the entropy of `L` before minus after, in nats.
    pub info_gain: f64,
    /// Mean over cells of the final belief in the true type.
    pub recognition: f64,
    /// Camera actions taken.
    pub camera_actions: u32,
    /// UV actions taken.
    pub uv_actions: u32,
    /// Budget spent, in cost units.
    pub spent: u32,
    /// Wall time spent planning, in seconds.
    pub planning_time_s: f64,
    /// The poses visited after each action, the start first.
    pub path: Vec<(GridPose, Option<MarsAction>)>,
    /// The final belief.
    pub belief: MarsBelief,
}

/// Runs one mission from `start` with `budget` cost units; `seed` drives the observation noise.
pub fn run_mission(
    setting: &MarsSetting,
    world: &MarsWorld,
    start: GridPose,
    budget: u32,
    policy: &mut MarsPolicy,
    seed: u64,
) -> MissionOutcome {
    let mut noise = PlanRng::seed_from_u64(seed);
    let mut belief = setting.prior_belief();
    let initial_entropy = belief.total_entropy();
    let mut pose = start;
    let mut remaining = budget;
    let (mut camera_actions, mut uv_actions) = (0, 0);
    let mut planning_time_s = 0.0;
    let mut path = vec![(pose, None)];
    loop {
        let domain = MarsDomain {
            setting,
            belief: &belief,
            pose,
            remaining,
        };
        let started = Instant::now();
        let choice = policy.plan(&domain);
        planning_time_s += started.elapsed().as_secs_f64();
        let Some(action) = choice else { break };
        let cost = setting.cost(action);
        let next = action.motion.apply(pose);
        let mut allowed = Vec::new();
        setting.feasible_actions(pose, remaining, &mut allowed);
        if !allowed.contains(&action) {
            // A planner proposing an infeasible action is a bug; refuse it rather than overspend.
            tracing::error!(?action, remaining, "planner proposed an infeasible action");
            break;
        }
        pose = next;
        remaining -= cost;
        let observation = match action.sensor {
            Sensor::Camera => {
                camera_actions += 1;
                Some(world.observe_camera(pose, &setting.model, &setting.footprints, &mut noise))
            }
            Sensor::Uv => {
                uv_actions += 1;
                setting
                    .uv_cell(pose)
                    .and_then(|cell| world.observe_uv(cell, &setting.model, &mut noise))
            }
        };
        if let Some(observation) = observation {
            belief.update(&observation, &setting.model, &setting.footprints);
        }
        path.push((pose, Some(action)));
    }
    MissionOutcome {
        info_gain: initial_entropy - belief.total_entropy(),
        recognition: belief.recognition(world.location_types()),
        camera_actions,
        uv_actions,
        spent: budget - remaining,
        planning_time_s,
        path,
        belief,
    }
}
