//! Informed MCTS ("imcts"): the non-myopic planner that Continuum's missions use by default.
//!
//! The paper's MCTS (`mcts.rs`, Alg. 2) scores a sequence by the information a uniformly random
//! continuation happens to gain, sampled once; with 100 iterations its root children cannot be
//! told apart (`docs/studies/mars.md`). Informed MCTS keeps the tree and UCB but changes what is
//! searched and how it is scored (`docs/decisions/0008-informed-mcts.md` has the figures):
//!
//! 1. **Expected gains, not sampled ones.** The domain offers a cheap deterministic estimate of
//!    the expected information gain of an action from a simulated state ([`GainModel`]): what
//!    the sensor would cover that has not been covered, weighted by the entropy around it.
//!    Optionally (`calibration_samples`), the estimates of the feasible first actions are
//!    calibrated per sensor class against the domain's sampled gains at every decision; every
//!    shipped domain plans uncalibrated, which gains as much or more (decision 0008).
//! 2. **Cost-aware rollouts.** The rollout takes the action with the best estimated gain per unit
//!    cost, until the budget is spent (or `horizon` actions).
//! 3. **A reward on the scale of the decision.** A sequence scores the sum of the estimates along
//!    the tree path and the rollout, per unit of the budget left, divided by the best one-step
//!    rate at the root, so the exploration constant does not depend on the domain's units.
//! 4. **Max backups, best-first expansion.** A node's value is the best sequence found through it
//!    (its children are alternatives the robot chooses between, not outcomes it suffers); the
//!    untried actions of a node are expanded in the order of their estimated gain per cost. The
//!    answer is the root child with the best value.
//!
//! The search is deterministic for a fixed iteration count (only calibration samples and sampled
//! rewards draw random numbers, from the planner's seed); a time limit makes it anytime.

use std::time::Instant;

use rand::{Rng, SeedableRng};
use serde::{Deserialize, Serialize};

use super::{InfoDomain, PlanRng, Planner};

/// Sensor classes a domain may report for calibration (for example camera and UV).
pub const ESTIMATE_CLASSES: usize = 4;

/// The most search trees (threads) one decision may grow at once.
pub const MAX_THREADS: usize = 256;

/// An estimated expected information gain.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimate {
    /// The estimate, in the domain's uncalibrated units (proportional to nats).
    pub value: f64,
    /// The calibration class of the action (its sensor), below [`ESTIMATE_CLASSES`].
    pub class: usize,
}

/// What informed MCTS needs of a domain beyond [`InfoDomain`]: a deterministic, cheap model of
/// expected information gain over a scratch state (the "sketch") that tracks the pose, the budget
/// and what has been covered, without sampling observations.
pub trait GainModel: InfoDomain {
    /// Scratch of one estimated sequence.
    type Sketch;

    /// A fresh sketch at the current mission state, with its per-decision tables.
    fn new_sketch(&self) -> Self::Sketch;
    /// Resets a sketch to the current mission state.
    fn reset_sketch(&self, sketch: &mut Self::Sketch);
    /// The actions feasible from the sketch's state (as [`InfoDomain::feasible`]).
    fn sketch_feasible(&self, sketch: &Self::Sketch, out: &mut Vec<Self::Action>);
    /// The estimated expected gain of taking `action` from the sketch's state.
    fn estimate(&self, sketch: &Self::Sketch, action: Self::Action) -> Estimate;
    /// Plays `action` on the sketch: moves, pays, and marks what its sensor covers.
    fn advance(&self, sketch: &mut Self::Sketch, action: Self::Action);
    /// The budget left in the current mission state, in cost units.
    fn budget_left(&self) -> f64;
}

/// How informed MCTS scores a sequence.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RewardKind {
    /// The sum of the calibrated estimates along the sequence, with max backups: deterministic,
    /// for domains whose estimate sees what matters (the Mars study).
    #[default]
    Estimated,
    /// The information the domain's simulator gains over the whole sequence, with observations
    /// sampled from the belief, with mean backups: for domains where what an observation teaches
    /// reaches beyond the estimate (the MVP study's learned correlation). Rollouts still follow
    /// the estimates.
    Sampled,
}

/// Settings of informed MCTS.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ImctsConfig {
    /// Iterations per decision (40); 0 for no iteration limit, with a time limit. The open Mars
    /// study gains as much with 25 as with 100, the rooms world a little more with more
    /// (decision 0008).
    pub iterations: usize,
    /// Wall-clock limit per decision in seconds; the search stops at whichever limit comes first.
    pub time_limit_s: Option<f64>,
    /// The exploration constant, relative to the best one-step gain rate at the root (0.05).
    pub exploration: f64,
    /// Sampled observations per first action for calibrating the estimates per sensor class
    /// (0: uncalibrated, the default; 20 is Greedy's work per action). Calibrated estimates lost
    /// up to 8 nats in the Mars study's rooms world and about 2.7 in the Mars Lab (decision 0008).
    pub calibration_samples: usize,
    /// At most this many rollout actions after the tree (none: until the budget is spent).
    pub horizon: Option<usize>,
    /// Score the first actions by their sampled gains (the calibration's, so it needs
    /// `calibration_samples`) instead of their estimates: slower to converge, but sees what the
    /// estimate cannot (false).
    pub root_sampled: bool,
    /// How a sequence is scored (`estimated`).
    pub reward: RewardKind,
    /// Search trees grown at once, one per thread (1). The root's actions are dealt to the trees
    /// in turn, best first; each tree searches its share with `iterations` per root action as
    /// one tree would spend on average (`iterations x threads` in all; or until the time limit),
    /// and the best value over the trees is the answer. So the same wall-clock time buys about
    /// `threads` times the search. The answer does not depend on how the threads are scheduled.
    /// More than one tree needs rollouts to the end of the budget (no `horizon`).
    pub threads: usize,
}

impl Default for ImctsConfig {
    fn default() -> Self {
        Self {
            iterations: 40,
            time_limit_s: None,
            exploration: 0.05,
            calibration_samples: 0,
            horizon: None,
            root_sampled: false,
            reward: RewardKind::Estimated,
            threads: 1,
        }
    }
}

impl ImctsConfig {
    /// Checks the settings; on error, the key (below `imcts.`) and why.
    pub fn validate(&self) -> Result<(), (&'static str, String)> {
        if !(self.exploration.is_finite() && self.exploration >= 0.0) {
            return Err((
                "imcts.exploration",
                "must be finite and non-negative".into(),
            ));
        }
        super::check_search_limits(
            self.iterations,
            self.time_limit_s,
            ("imcts.iterations", "imcts.time_limit_s"),
        )?;
        if self.calibration_samples > 10_000 {
            return Err(("imcts.calibration_samples", "must be at most 10000".into()));
        }
        if self.root_sampled && self.calibration_samples == 0 {
            return Err((
                "imcts.root_sampled",
                "scores the first actions by the calibration's samples: give \
                 `calibration_samples` too"
                    .into(),
            ));
        }
        if !(1..=MAX_THREADS).contains(&self.threads) {
            return Err((
                "imcts.threads",
                format!(
                    "{} is not between 1 and {MAX_THREADS} (one search tree per thread)",
                    self.threads
                ),
            ));
        }
        if self.threads > 1 && self.horizon.is_some() {
            return Err((
                "imcts.threads",
                "more than one search tree needs rollouts to the end of the budget (leave \
                 `horizon` out): with a horizon, a sequence is worth more the deeper its tree has \
                 grown, so the best values of different trees cannot be compared"
                    .into(),
            ));
        }
        if self.horizon == Some(0) {
            return Err((
                "imcts.horizon",
                "must be positive (leave it out for no limit)".into(),
            ));
        }
        Ok(())
    }
}

/// What the last search did.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ImctsStats {
    /// Iterations completed.
    pub iterations: usize,
    /// Nodes in the tree, the root included.
    pub nodes: usize,
    /// Value of the chosen root child (gain per unit budget, relative to the root's best rate).
    pub best_value: f64,
    /// The calibration factor of each estimate class (1 where nothing was calibrated).
    pub calibration: [f64; ESTIMATE_CLASSES],
}

#[derive(Debug, Clone)]
struct Node<A> {
    action: Option<A>,
    /// Calibrated estimated gain of this node's action from its parent's state.
    gain: f64,
    children: Vec<u32>,
    /// Untried actions with their calibrated gains, the best gain per cost last.
    untried: Vec<(A, f64)>,
    visits: u32,
    best: f64,
    sum: f64,
}

impl<A> Node<A> {
    fn value(&self, reward: RewardKind) -> f64 {
        match reward {
            RewardKind::Estimated => self.best,
            RewardKind::Sampled => self.sum / f64::from(self.visits.max(1)),
        }
    }
}

/// Plays an action on the sketch and, when sequences are sampled, on the simulator.
fn play<D: GainModel>(
    domain: &D,
    sketch: &mut D::Sketch,
    sim: Option<&mut D::Sim>,
    rng: &mut PlanRng,
    action: D::Action,
) {
    domain.advance(sketch, action);
    if let Some(sim) = sim {
        domain.step(sim, action, rng);
    }
}

/// The informed MCTS planner.
#[derive(Debug, Clone)]
pub struct ImctsPlanner {
    config: ImctsConfig,
    rng: PlanRng,
    stats: ImctsStats,
}

impl ImctsPlanner {
    /// A seeded planner.
    pub fn new(config: ImctsConfig, seed: u64) -> Self {
        Self {
            config,
            rng: PlanRng::seed_from_u64(seed),
            stats: ImctsStats::default(),
        }
    }

    /// Statistics of the last decision.
    pub fn stats(&self) -> ImctsStats {
        self.stats
    }

    /// Per class, sampled gain over estimated gain of the first actions; and the sampled gain
    /// of each first action (empty without calibration samples).
    fn calibrate<D: GainModel>(
        &mut self,
        domain: &D,
        sketch: &D::Sketch,
        actions: &[D::Action],
    ) -> ([f64; ESTIMATE_CLASSES], Vec<f64>) {
        let mut factor = [1.0; ESTIMATE_CLASSES];
        let mut per_action = Vec::new();
        if self.config.calibration_samples == 0 {
            return (factor, per_action);
        }
        let mut sampled = [0.0; ESTIMATE_CLASSES];
        let mut estimated = [0.0; ESTIMATE_CLASSES];
        let mut sim = domain.new_sim();
        for &action in actions {
            let e = domain.estimate(sketch, action);
            let class = e.class.min(ESTIMATE_CLASSES - 1);
            let mut total = 0.0;
            for _ in 0..self.config.calibration_samples {
                domain.reset(&mut sim);
                domain.step(&mut sim, action, &mut self.rng);
                total += domain.gain(&mut sim);
            }
            let mean = total / self.config.calibration_samples as f64;
            per_action.push(mean);
            sampled[class] += mean;
            estimated[class] += e.value;
        }
        for k in 0..ESTIMATE_CLASSES {
            if estimated[k] > 1e-12 && sampled[k].is_finite() {
                factor[k] = (sampled[k] / estimated[k]).max(0.0);
            }
        }
        (factor, per_action)
    }
}

/// The calibrated estimated gain of `action` from the sketch's state.
fn calibrated<D: GainModel>(
    domain: &D,
    sketch: &D::Sketch,
    factor: &[f64; ESTIMATE_CLASSES],
    action: D::Action,
) -> f64 {
    let e = domain.estimate(sketch, action);
    e.value * factor[e.class.min(ESTIMATE_CLASSES - 1)]
}

/// Gain per unit cost.
fn rate<D: InfoDomain>(domain: &D, action: D::Action, gain: f64) -> f64 {
    gain / domain.cost(action).max(f64::MIN_POSITIVE)
}

/// The feasible actions of a sketch with their calibrated gains, sorted so that the best gain per
/// cost comes last (ties broken by the domain's order, earlier first).
fn ranked<D: GainModel>(
    domain: &D,
    sketch: &D::Sketch,
    factor: &[f64; ESTIMATE_CLASSES],
    scratch: &mut Vec<D::Action>,
) -> Vec<(D::Action, f64)> {
    domain.sketch_feasible(sketch, scratch);
    let mut out: Vec<(D::Action, f64)> = scratch
        .iter()
        .map(|&a| (a, calibrated(domain, sketch, factor, a)))
        .collect();
    // Stable sort, ascending by rate, earlier actions after later ones among equals.
    out.reverse();
    out.sort_by(|x, y| rate(domain, x.0, x.1).total_cmp(&rate(domain, y.0, y.1)));
    out
}

/// What one search tree found: its best root child and the work it took.
struct Found<A> {
    action: A,
    value: f64,
    iterations: usize,
    nodes: usize,
}

/// What every search tree of a decision shares: the settings, the calibration, and the scale of
/// the reward (the budget left and the root's best one-step rate).
struct Search<'a> {
    config: &'a ImctsConfig,
    factor: [f64; ESTIMATE_CLASSES],
    budget: f64,
    rate_scale: f64,
    deadline: Option<Instant>,
}

impl Search<'_> {
    /// Grows one tree over the root actions `untried` (sorted so that the best gain per cost
    /// comes last) with at most `iterations` iterations (and the time limit), and returns its
    /// best root child. `sketch` is scratch (the decision's own for the first tree, so that what
    /// it has computed of the decision's tables is not computed again).
    fn run<D: GainModel>(
        &self,
        domain: &D,
        sketch: &mut D::Sketch,
        untried: Vec<(D::Action, f64)>,
        iterations: usize,
        rng: &mut PlanRng,
    ) -> Option<Found<D::Action>> {
        let factor = &self.factor;
        let mut scratch = Vec::new();
        let mut tree: Vec<Node<D::Action>> = vec![Node {
            action: None,
            gain: 0.0,
            children: Vec::new(),
            untried,
            visits: 0,
            best: f64::NEG_INFINITY,
            sum: 0.0,
        }];
        let limit = match (iterations, self.deadline) {
            (0, Some(_)) => usize::MAX,
            (n, _) => n.max(1),
        };
        let c = self.config.exploration;
        let mode = self.config.reward;
        let mut sim = (mode == RewardKind::Sampled).then(|| domain.new_sim());
        let mut path: Vec<u32> = Vec::new();
        let mut iterations = 0;
        while iterations < limit {
            if self.deadline.is_some_and(|d| Instant::now() >= d) && iterations > 0 {
                break;
            }
            domain.reset_sketch(sketch);
            if let Some(sim) = sim.as_mut() {
                domain.reset(sim);
            }
            path.clear();
            path.push(0);
            let mut node = 0usize;
            let mut total = 0.0;
            // Selection and expansion.
            loop {
                if let Some((action, gain)) = tree[node].untried.pop() {
                    play(domain, sketch, sim.as_mut(), rng, action);
                    let untried = ranked(domain, sketch, factor, &mut scratch);
                    let child = tree.len() as u32;
                    tree.push(Node {
                        action: Some(action),
                        gain,
                        children: Vec::new(),
                        untried,
                        visits: 0,
                        best: f64::NEG_INFINITY,
                        sum: 0.0,
                    });
                    tree[node].children.push(child);
                    total += gain;
                    path.push(child);
                    break;
                }
                if tree[node].children.is_empty() {
                    break;
                }
                let log_n = f64::from(tree[node].visits.max(1)).ln();
                let mut best = tree[node].children[0];
                let mut best_score = f64::NEG_INFINITY;
                for &ch in &tree[node].children {
                    let n = &tree[ch as usize];
                    let explore = (2.0 * log_n / f64::from(n.visits.max(1))).sqrt();
                    let score = n.value(mode) + c * explore;
                    if score > best_score {
                        best_score = score;
                        best = ch;
                    }
                }
                node = best as usize;
                if let Some(action) = tree[node].action {
                    play(domain, sketch, sim.as_mut(), rng, action);
                }
                total += tree[node].gain;
                path.push(best);
            }
            self.rollout(domain, sketch, sim.as_mut(), rng, &mut scratch, &mut total);
            // Gain per unit of the budget left, whether or not a horizon cut the sequence short:
            // measured, this favours sequences that spend more within the horizon, which is what
            // the MVP study needs (normalising by what was spent loses 4 to 6 nats there).
            let gained = match sim.as_mut() {
                Some(sim) => domain.gain(sim),
                None => total,
            };
            let reward = gained / self.budget * self.rate_scale;
            for &n in &path {
                let n = &mut tree[n as usize];
                n.visits += 1;
                n.best = n.best.max(reward);
                n.sum += reward;
            }
            iterations += 1;
        }
        let root = &tree[0];
        let (best, value) = root
            .children
            .iter()
            .map(|&ch| (ch, tree[ch as usize].value(mode)))
            .fold(None, |acc: Option<(u32, f64)>, (ch, v)| match acc {
                Some((_, bv)) if bv >= v => acc,
                _ => Some((ch, v)),
            })?;
        Some(Found {
            action: tree[best as usize].action?,
            value,
            iterations,
            nodes: tree.len(),
        })
    }

    /// The rollout after the tree: the best estimated gain per unit cost, until the budget or
    /// the horizon ends. Adds the estimates it takes to `total`, one by one.
    fn rollout<D: GainModel>(
        &self,
        domain: &D,
        sketch: &mut D::Sketch,
        mut sim: Option<&mut D::Sim>,
        rng: &mut PlanRng,
        scratch: &mut Vec<D::Action>,
        total: &mut f64,
    ) {
        let mut depth = 0;
        while self.config.horizon.is_none_or(|h| depth < h) {
            domain.sketch_feasible(sketch, scratch);
            let mut pick: Option<(D::Action, f64, f64)> = None;
            for &a in scratch.iter() {
                let g = calibrated(domain, sketch, &self.factor, a);
                let r = rate(domain, a, g);
                if pick.is_none_or(|(_, _, br)| r > br) {
                    pick = Some((a, g, r));
                }
            }
            let Some((a, g, _)) = pick else { break };
            play(domain, sketch, sim.as_deref_mut(), rng, a);
            *total += g;
            depth += 1;
        }
    }
}

/// Deals the root actions (sorted best last) to `trees` search trees in turn, the best first:
/// tree `k` gets the `k`-th, `(k + trees)`-th, ... best, each share sorted best last again.
fn deal<A: Copy>(untried: &[(A, f64)], trees: usize) -> Vec<Vec<(A, f64)>> {
    let mut shares = vec![Vec::new(); trees];
    for (i, &entry) in untried.iter().rev().enumerate() {
        shares[i % trees].push(entry);
    }
    shares.iter_mut().for_each(|s| s.reverse());
    shares
}

impl<D> Planner<D> for ImctsPlanner
where
    D: GainModel + Sync,
    D::Action: Send,
{
    fn plan(&mut self, domain: &D) -> Option<D::Action> {
        let deadline = super::deadline(self.config.time_limit_s);
        let mut sketch = domain.new_sketch();
        domain.reset_sketch(&mut sketch);
        let mut scratch = Vec::new();
        domain.sketch_feasible(&sketch, &mut scratch);
        if scratch.is_empty() {
            return None;
        }
        let root_actions = scratch.clone();
        let (factor, sampled) = self.calibrate(domain, &sketch, &root_actions);
        let mut untried = ranked(domain, &sketch, &factor, &mut scratch);
        if self.config.root_sampled && sampled.len() == root_actions.len() {
            for (action, gain) in &mut untried {
                if let Some(i) = root_actions.iter().position(|a| a == action) {
                    *gain = sampled[i].max(0.0);
                }
            }
            untried.sort_by(|x, y| rate(domain, x.0, x.1).total_cmp(&rate(domain, y.0, y.1)));
        }
        if untried.len() == 1 {
            self.stats = ImctsStats {
                iterations: 0,
                nodes: 1,
                best_value: 0.0,
                calibration: factor,
            };
            return Some(untried[0].0);
        }
        let best_rate = untried
            .iter()
            .map(|&(a, g)| rate(domain, a, g))
            .fold(0.0, f64::max);
        let search = Search {
            config: &self.config,
            factor,
            budget: domain.budget_left().max(f64::MIN_POSITIVE),
            rate_scale: if best_rate > 1e-12 {
                1.0 / best_rate
            } else {
                1.0
            },
            deadline,
        };
        let trees = self.config.threads.clamp(1, untried.len());
        let found: Vec<Found<D::Action>> = if trees == 1 {
            let iterations = self.config.iterations;
            search
                .run(domain, &mut sketch, untried, iterations, &mut self.rng)
                .into_iter()
                .collect()
        } else {
            let mut rngs: Vec<PlanRng> = (0..trees)
                .map(|_| PlanRng::seed_from_u64(self.rng.random()))
                .collect();
            let shares = deal(&untried, trees);
            // The same iterations per root action in every tree: a tree that searches its
            // actions deeper finds longer sequences, worth more, so unequal effort would bias the
            // comparison between trees (`iterations` times `trees` in all).
            let per_tree = |share: &Vec<(D::Action, f64)>| {
                (self.config.iterations * trees * share.len()).div_ceil(untried.len())
            };
            let search = &search;
            std::thread::scope(|scope| {
                let mut jobs = shares.into_iter().zip(rngs.iter_mut());
                // The first tree grows on this thread, with the decision's sketch.
                let first = jobs.next();
                let handles: Vec<_> = jobs
                    .map(|(share, rng)| {
                        let iterations = per_tree(&share);
                        scope.spawn(move || {
                            let mut sketch = domain.new_sketch();
                            search.run(domain, &mut sketch, share, iterations, rng)
                        })
                    })
                    .collect();
                let mut out: Vec<Found<D::Action>> = Vec::with_capacity(trees);
                if let Some((share, rng)) = first {
                    let iterations = per_tree(&share);
                    out.extend(search.run(domain, &mut sketch, share, iterations, rng));
                }
                for handle in handles {
                    match handle.join() {
                        Ok(f) => out.extend(f),
                        Err(panic) => std::panic::resume_unwind(panic),
                    }
                }
                out
            })
        };
        // The best value over the trees; on ties the tree holding the better-ranked actions.
        let best = found
            .iter()
            .fold(None, |acc: Option<&Found<D::Action>>, f| match acc {
                Some(b) if b.value >= f.value => acc,
                _ => Some(f),
            })?;
        self.stats = ImctsStats {
            iterations: found.iter().map(|f| f.iterations).sum(),
            nodes: found.iter().map(|f| f.nodes).sum::<usize>() - (found.len() - 1),
            best_value: best.value,
            calibration: factor,
        };
        Some(best.action)
    }
}

#[cfg(test)]
mod tests {
    use super::deal;

    #[test]
    fn root_actions_are_dealt_best_first_and_each_once() {
        // Sorted best last, as `ranked` leaves them: 'a' is the worst, 'g' the best.
        let untried: Vec<(char, f64)> = "abcdefg"
            .chars()
            .zip(0..)
            .map(|(c, i)| (c, f64::from(i)))
            .collect();
        let shares = deal(&untried, 3);
        let names: Vec<String> = shares
            .iter()
            .map(|s| s.iter().map(|e| e.0).collect())
            .collect();
        // Tree 0 holds the best, the fourth and the seventh best, tree 1 the second and the fifth;
        // each share is sorted best last.
        assert_eq!(names, ["adg", "cf", "be"]);
        assert_eq!(deal(&untried, 1)[0], untried);
    }
}
