//! Monte Carlo tree search for sensing actions (paper Alg. 2, Sec. V-B).
//!
//! Nodes are sensing actions (the domain's simulator knows the pose, sensor and remaining budget
//! they lead to). Each iteration resets the simulator to the mission state, descends the tree by
//! UCB (Eq. 12), expands one untried action chosen at random, rolls out uniformly random feasible
//! actions until the budget is spent, and back-propagates the reward
//! `information gain of the whole sampled sequence / H_init`. Observations along the way are
//! sampled afresh every iteration, so the tree is open-loop: it plans action sequences, not
//! observation-conditioned policies. The answer is the root child with the best average reward.

use std::time::Instant;

use rand::{Rng, SeedableRng};
use serde::{Deserialize, Serialize};

use super::{InfoDomain, PlanRng, Planner};

/// When to stop searching and how much to explore.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MctsConfig {
    /// Iterations per decision (the paper uses 100 in simulation, 50 on the rover); 0 for no
    /// iteration limit, with a time limit.
    pub iterations: usize,
    /// Wall-clock limit per decision in seconds; the search stops at whichever limit comes first.
    pub time_limit_s: Option<f64>,
    /// The exploration constant `C_p` of UCB (0.1 in the paper).
    pub exploration: f64,
}

impl Default for MctsConfig {
    fn default() -> Self {
        Self {
            iterations: 100,
            time_limit_s: None,
            exploration: 0.1,
        }
    }
}

/// What the last search did.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct MctsStats {
    /// Iterations completed.
    pub iterations: usize,
    /// Nodes in the tree, the root included.
    pub nodes: usize,
    /// Average reward of the chosen root child.
    pub best_reward: f64,
}

#[derive(Debug, Clone)]
struct Node<A> {
    action: Option<A>,
    children: Vec<u32>,
    untried: Vec<A>,
    visits: u32,
    total: f64,
}

/// The MCTS planner.
#[derive(Debug, Clone)]
pub struct MctsPlanner {
    config: MctsConfig,
    rng: PlanRng,
    stats: MctsStats,
}

impl MctsPlanner {
    /// A seeded MCTS planner.
    pub fn new(config: MctsConfig, seed: u64) -> Self {
        Self {
            config,
            rng: PlanRng::seed_from_u64(seed),
            stats: MctsStats::default(),
        }
    }

    /// Statistics of the last decision.
    pub fn stats(&self) -> MctsStats {
        self.stats
    }
}

impl<D: InfoDomain> Planner<D> for MctsPlanner {
    fn plan(&mut self, domain: &D) -> Option<D::Action> {
        let deadline = super::deadline(self.config.time_limit_s);
        let mut sim = domain.new_sim();
        domain.reset(&mut sim);
        let mut untried = Vec::new();
        domain.feasible(&sim, &mut untried);
        if untried.is_empty() {
            return None;
        }
        let mut tree: Vec<Node<D::Action>> = vec![Node {
            action: None,
            children: Vec::new(),
            untried,
            visits: 0,
            total: 0.0,
        }];
        let h_init = domain.entropy().max(f64::MIN_POSITIVE);
        let mut path: Vec<u32> = Vec::new();
        let mut actions = Vec::new();
        let mut iterations = 0;
        let limit = match (self.config.iterations, deadline) {
            (0, Some(_)) => usize::MAX,
            (n, _) => n.max(1),
        };
        while iterations < limit {
            if deadline.is_some_and(|d| Instant::now() >= d) && iterations > 0 {
                break;
            }
            domain.reset(&mut sim);
            path.clear();
            path.push(0);
            let mut node = 0usize;
            // Selection and expansion.
            loop {
                if !tree[node].untried.is_empty() {
                    let pick = self.rng.random_range(0..tree[node].untried.len());
                    let action = tree[node].untried.swap_remove(pick);
                    domain.step(&mut sim, action, &mut self.rng);
                    let mut child_untried = Vec::new();
                    domain.feasible(&sim, &mut child_untried);
                    let child = tree.len() as u32;
                    tree.push(Node {
                        action: Some(action),
                        children: Vec::new(),
                        untried: child_untried,
                        visits: 0,
                        total: 0.0,
                    });
                    tree[node].children.push(child);
                    path.push(child);
                    break;
                }
                if tree[node].children.is_empty() {
                    break;
                }
                let parent_visits = f64::from(tree[node].visits.max(1));
                let c = self.config.exploration;
                let mut best = tree[node].children[0];
                let mut best_score = f64::NEG_INFINITY;
                for &ch in &tree[node].children {
                    let n = &tree[ch as usize];
                    let visits = f64::from(n.visits.max(1));
                    let score = n.total / visits + c * (2.0 * parent_visits.ln() / visits).sqrt();
                    if score > best_score {
                        best_score = score;
                        best = ch;
                    }
                }
                node = best as usize;
                if let Some(action) = tree[node].action {
                    domain.step(&mut sim, action, &mut self.rng);
                }
                path.push(best);
            }
            // Rollout: uniformly random feasible actions until the budget is spent.
            loop {
                domain.feasible(&sim, &mut actions);
                if actions.is_empty() {
                    break;
                }
                let action = actions[self.rng.random_range(0..actions.len())];
                domain.step(&mut sim, action, &mut self.rng);
            }
            let reward = domain.gain(&mut sim) / h_init;
            for &n in &path {
                let n = &mut tree[n as usize];
                n.visits += 1;
                n.total += reward;
            }
            iterations += 1;
        }
        let root = &tree[0];
        let (best, reward) = root
            .children
            .iter()
            .map(|&c| {
                let n = &tree[c as usize];
                (c, n.total / f64::from(n.visits.max(1)))
            })
            .fold(None, |acc: Option<(u32, f64)>, (c, r)| match acc {
                Some((_, br)) if br >= r => acc,
                _ => Some((c, r)),
            })?;
        self.stats = MctsStats {
            iterations,
            nodes: tree.len(),
            best_reward: reward,
        };
        tree[best as usize].action
    }
}
