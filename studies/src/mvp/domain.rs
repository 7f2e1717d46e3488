//! The MVP study as a planning domain: goal-constrained feasibility and a simulator that samples
//! observations from the belief.
//!
//! An action is feasible when its cost is affordable and the goal stays reachable: the
//! shortest-path distance from the cell it leads to (a breadth-first distance field from the goal,
//! which equals A* distances from every cell and handles blocked cells) is within the budget
//! left after it. A simulated sequence samples, once per touched cell, a hypothetical
//! `(T, W)` from the cell's current joint belief; the camera then reports `Z_I ~ P(Z_I | T)`,
//! the spectrometer `Z_S ~ P(Z_S | W)`, through the robot's own sensor models, and the simulated
//! belief (terrain evidence, water evidence, hyper-parameters) follows the same rules as the real
//! one.

use std::collections::VecDeque;

use rand::Rng;

use super::belief::{cell_joint, water_marginal, Joint, MvpBelief};
use super::config::{MvpConfig, MvpConfigError};
use super::world::CLASSES;
use knowledge::{BayesNet, VarId};
use planning::belief::{entropy, SpatialKernel};
use planning::{InfoDomain, PlanRng};

/// A move to a neighbouring cell.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Direction {
    /// +y.
    North,
    /// +x.
    East,
    /// -y.
    South,
    /// -x.
    West,
}

impl Direction {
    /// All four, in a fixed order.
    pub const ALL: [Direction; 4] = [
        Direction::North,
        Direction::East,
        Direction::South,
        Direction::West,
    ];

    fn step(self) -> (i32, i32) {
        match self {
            Direction::North => (0, 1),
            Direction::East => (1, 0),
            Direction::South => (0, -1),
            Direction::West => (-1, 0),
        }
    }
}

/// An MVP action; the camera observes after every action.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum MvpAction {
    /// Move one cell (cost `move_cost`).
    Move(Direction),
    /// Stay and read the neutron spectrometer (cost `nss_cost`).
    Nss,
}

/// Why a request cannot be run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MvpError {
    /// A bad setting.
    #[error(transparent)]
    Config(#[from] MvpConfigError),
    /// The network lacks what the study needs.
    #[error("the MVP study needs {0}")]
    Network(String),
    /// The budget cannot reach the goal.
    #[error(
        "budget {budget} cannot reach the goal: the shortest path from the start costs {needed}"
    )]
    Unreachable {
        /// The budget asked for.
        budget: u32,
        /// The cost of the shortest path.
        needed: u32,
    },
    /// A bad prior.
    #[error("{0}")]
    Prior(String),
    /// A mission's learning refused an update.
    #[error(transparent)]
    Learning(#[from] knowledge::DirichletError),
}

/// The fixed parts of the MVP study.
#[derive(Debug, Clone)]
pub struct MvpSetting {
    /// The configuration.
    pub config: MvpConfig,
    /// The robot's per-cell knowledge network (T, W, ZI, ZS).
    pub net: BayesNet,
    pub(crate) t_var: VarId,
    pub(crate) w_var: VarId,
    /// `P(Z_I = z | T = t)` at `t * 3 + z`.
    pub(crate) camera_model: [f64; CLASSES * CLASSES],
    /// `P(Z_S = z | W = w)` at `w * 3 + z`.
    pub(crate) nss_model: [f64; CLASSES * CLASSES],
    /// The spatial kernel of camera evidence.
    pub kernel: SpatialKernel,
    /// Shortest-path moves from each cell to the goal (`u32::MAX` if unreachable).
    pub(crate) distance: Vec<u32>,
}

fn table9(net: &BayesNet, v: VarId) -> Result<[f64; 9], MvpError> {
    let t = &net.cpt(v).table;
    t.as_slice()
        .try_into()
        .map_err(|_| MvpError::Network(format!("`{}` to be 3x3", net.variable(v).name)))
}

impl MvpSetting {
    /// Builds the setting of a configuration and a network with `T -> W`, `T -> ZI`, `W -> ZS`.
    pub fn new(config: MvpConfig, net: BayesNet) -> Result<Self, MvpError> {
        config.validate()?;
        let var = |n: &str| {
            net.var(n)
                .ok_or_else(|| MvpError::Network(format!("a variable `{n}`")))
        };
        let (t, w, zi, zs) = (var("T")?, var("W")?, var("ZI")?, var("ZS")?);
        if [t, w, zi, zs].iter().any(|v| net.card(*v) != CLASSES)
            || !net.parents(t).is_empty()
            || net.parents(w) != [t]
            || net.parents(zi) != [t]
            || net.parents(zs) != [w]
        {
            return Err(MvpError::Network(
                "T (root) -> W, T -> ZI, W -> ZS, all with three states".to_string(),
            ));
        }
        let camera_model = table9(&net, zi)?;
        let nss_model = table9(&net, zs)?;
        let kernel = SpatialKernel::new(config.kernel).map_err(|e| MvpConfigError {
            key: "kernel",
            reason: e.to_string(),
        })?;
        let g = config.grid_cells;
        let goal = config.goal_cell();
        let mut distance = vec![u32::MAX; g * g];
        let mut queue = VecDeque::new();
        distance[goal[1] * g + goal[0]] = 0;
        queue.push_back(goal[1] * g + goal[0]);
        while let Some(c) = queue.pop_front() {
            let (x, y) = ((c % g) as i32, (c / g) as i32);
            for d in Direction::ALL {
                let (dx, dy) = d.step();
                let (nx, ny) = (x + dx, y + dy);
                if (0..g as i32).contains(&nx) && (0..g as i32).contains(&ny) {
                    let n = ny as usize * g + nx as usize;
                    if distance[n] == u32::MAX {
                        distance[n] = distance[c] + 1;
                        queue.push_back(n);
                    }
                }
            }
        }
        Ok(Self {
            config,
            net,
            t_var: t,
            w_var: w,
            camera_model,
            nss_model,
            kernel,
            distance,
        })
    }

    /// The start cell index.
    pub fn start_cell(&self) -> usize {
        self.config.start[1] * self.config.grid_cells + self.config.start[0]
    }

    /// The goal cell index.
    pub fn goal_cell(&self) -> usize {
        let g = self.config.goal_cell();
        g[1] * self.config.grid_cells + g[0]
    }

    /// The cost of the cheapest way from `cell` to the goal.
    pub fn cost_to_goal(&self, cell: usize) -> u32 {
        self.distance[cell].saturating_mul(self.config.move_cost)
    }

    /// Checks that a budget can reach the goal from the start.
    pub fn check_budget(&self, budget: u32) -> Result<(), MvpError> {
        let needed = self.cost_to_goal(self.start_cell());
        if needed > budget {
            return Err(MvpError::Unreachable { budget, needed });
        }
        Ok(())
    }

    /// The cost of an action.
    pub fn cost(&self, action: MvpAction) -> u32 {
        match action {
            MvpAction::Move(_) => self.config.move_cost,
            MvpAction::Nss => self.config.nss_cost,
        }
    }

    /// The cell an action leads to, if it stays on the map.
    pub fn next_cell(&self, cell: usize, action: MvpAction) -> Option<usize> {
        match action {
            MvpAction::Nss => Some(cell),
            MvpAction::Move(d) => {
                let g = self.config.grid_cells as i32;
                let (dx, dy) = d.step();
                let (x, y) = ((cell as i32) % g + dx, (cell as i32) / g + dy);
                ((0..g).contains(&x) && (0..g).contains(&y)).then(|| (y * g + x) as usize)
            }
        }
    }

    /// The feasible actions from `cell` with `remaining` budget: affordable, on the map, and with
    /// the goal still reachable afterwards.
    pub fn feasible_actions(&self, cell: usize, remaining: u32, out: &mut Vec<MvpAction>) {
        out.clear();
        let candidates = Direction::ALL
            .into_iter()
            .map(MvpAction::Move)
            .chain([MvpAction::Nss]);
        for action in candidates {
            let cost = self.cost(action);
            if cost > remaining {
                continue;
            }
            if let Some(next) = self.next_cell(cell, action) {
                if self.cost_to_goal(next) <= remaining - cost {
                    out.push(action);
                }
            }
        }
    }

    /// A fresh belief: terrain priors per cell (uniform unless given) and hyper-parameters.
    pub fn prior_belief(
        &self,
        terrain_prior: Option<(&[u8], f64)>,
        dirichlet_row: Option<(usize, [f64; CLASSES])>,
    ) -> Result<MvpBelief, MvpError> {
        let cells = self.config.grid_cells.pow(2);
        let uniform = [1.0 / CLASSES as f64; CLASSES];
        let prior_t: Vec<[f64; CLASSES]> = match terrain_prior {
            None => vec![uniform; cells],
            Some((truth, p)) => {
                if !(p > 0.0 && p < 1.0) {
                    return Err(MvpError::Prior(format!(
                        "--terrain-prior {p}: must be strictly between 0 and 1"
                    )));
                }
                let rest = (1.0 - p) / (CLASSES - 1) as f64;
                truth
                    .iter()
                    .map(|&t| {
                        let mut row = [rest; CLASSES];
                        row[usize::from(t)] = p;
                        row
                    })
                    .collect()
            }
        };
        let mut theta = knowledge::DirichletCpt::uniform(CLASSES, CLASSES, self.config.alpha0)
            .map_err(|e| MvpError::Prior(e.to_string()))?;
        if let Some((row, alpha)) = dirichlet_row {
            theta
                .set_row(row, &alpha)
                .map_err(|e| MvpError::Prior(format!("--dirichlet-prior: {e}")))?;
        }
        Ok(MvpBelief::new(self, prior_t, theta))
    }

    /// `log P(Z_I = z | T)`.
    pub(crate) fn camera_log_likelihood(&self, z: usize) -> [f64; CLASSES] {
        [0, 1, 2].map(|t| self.camera_model[t * CLASSES + z].ln())
    }

    /// `P(Z_S = z | W)`.
    pub(crate) fn nss_likelihood(&self, z: usize) -> [f64; CLASSES] {
        [0, 1, 2].map(|w| self.nss_model[w * CLASSES + z])
    }
}

/// The state of an MVP mission as a planner sees it.
#[derive(Debug, Clone, Copy)]
pub struct MvpDomain<'a> {
    /// The fixed parts.
    pub setting: &'a MvpSetting,
    /// The belief.
    pub belief: &'a MvpBelief,
    /// The robot's cell.
    pub cell: usize,
    /// Budget left.
    pub remaining: u32,
}

/// Scratch of one simulated MVP sequence.
#[derive(Debug, Clone)]
pub struct MvpSim {
    cell: usize,
    remaining: u32,
    stamp: u32,
    cell_stamp: Vec<u32>,
    hyp_stamp: Vec<u32>,
    hypothesis: Vec<(u8, u8)>,
    log_lambda_t: Vec<[f64; CLASSES]>,
    lambda_w: Vec<[f64; CLASSES]>,
    contribution: Vec<Option<Joint>>,
    seen: Vec<(bool, bool)>,
    alpha: Joint,
}

fn sample(rng: &mut PlanRng, p: &[f64]) -> usize {
    let u: f64 = rng.random::<f64>() * p.iter().sum::<f64>();
    let mut acc = 0.0;
    for (i, x) in p.iter().enumerate() {
        acc += x;
        if u < acc {
            return i;
        }
    }
    p.len() - 1
}

impl MvpDomain<'_> {
    fn touch(&self, sim: &mut MvpSim, cell: usize) {
        if sim.cell_stamp[cell] == sim.stamp {
            return;
        }
        sim.cell_stamp[cell] = sim.stamp;
        sim.log_lambda_t[cell] = *self.belief.log_lambda_t(cell);
        sim.lambda_w[cell] = *self.belief.lambda_w(cell);
        sim.contribution[cell] = self.belief.contribution(cell).copied();
        sim.seen[cell] = self.belief.seen(cell);
    }

    /// The hypothetical `(T, W)` of a cell for this sequence, drawn from its belief when first
    /// needed.
    fn hypothesis(&self, sim: &mut MvpSim, cell: usize, rng: &mut PlanRng) -> (u8, u8) {
        if sim.hyp_stamp[cell] != sim.stamp {
            sim.hyp_stamp[cell] = sim.stamp;
            let k = sample(rng, &self.belief.joint(cell));
            sim.hypothesis[cell] = ((k / CLASSES) as u8, (k % CLASSES) as u8);
        }
        sim.hypothesis[cell]
    }

    fn theta(alpha: &Joint) -> Joint {
        let mut theta = [0.0; CLASSES * CLASSES];
        for t in 0..CLASSES {
            let row = &alpha[t * CLASSES..(t + 1) * CLASSES];
            let s: f64 = row.iter().sum();
            for w in 0..CLASSES {
                theta[t * CLASSES + w] = row[w] / s;
            }
        }
        theta
    }

    fn learn(&self, sim: &mut MvpSim, cell: usize) {
        if !self.belief.teaches(sim.seen[cell].1) {
            return;
        }
        let joint = cell_joint(
            self.belief.log_prior_t(cell),
            &sim.log_lambda_t[cell],
            &Self::theta(&sim.alpha),
            &sim.lambda_w[cell],
        );
        if let Some(old) = sim.contribution[cell] {
            for (a, o) in sim.alpha.iter_mut().zip(&old) {
                *a -= o;
            }
        }
        for (a, j) in sim.alpha.iter_mut().zip(&joint) {
            *a += j;
        }
        sim.contribution[cell] = Some(joint);
    }
}

impl MvpDomain<'_> {
    /// Plays `action` on the simulator with given readings: the camera's `z_camera` at the cell
    /// it ends in (`None` when the cell is not read again) and, for `Nss`, the spectrometer's
    /// `z_nss`; moves, pays, updates the simulated belief and learns. The action must be
    /// feasible.
    pub(crate) fn observe(
        &self,
        sim: &mut MvpSim,
        action: MvpAction,
        z_camera: Option<usize>,
        z_nss: Option<usize>,
    ) {
        let cost = self.setting.cost(action);
        let Some(next) = self.setting.next_cell(sim.cell, action) else {
            return;
        };
        if cost > sim.remaining {
            return;
        }
        sim.cell = next;
        sim.remaining -= cost;
        self.read(sim, next, action == MvpAction::Nss, z_camera, z_nss);
    }

    /// The readings of an action at `cell`, without moving or paying: the spectrometer's (when
    /// `nss`) and the camera's, then learning.
    pub(crate) fn read(
        &self,
        sim: &mut MvpSim,
        cell: usize,
        nss: bool,
        z_camera: Option<usize>,
        z_nss: Option<usize>,
    ) {
        let next = cell;
        self.touch(sim, next);
        let (_, seen_nss) = sim.seen[next];
        sim.seen[next] = (true, seen_nss || nss);
        if let (true, Some(z)) = (nss, z_nss) {
            let lik = self.setting.nss_likelihood(z);
            let lam = &mut sim.lambda_w[next];
            for (a, l) in lam.iter_mut().zip(&lik) {
                *a *= l;
            }
        }
        let Some(z) = z_camera else {
            if nss {
                self.learn(sim, next);
            }
            return;
        };
        // The camera observes at every action; its evidence reaches the kernel's cells.
        let ll = self.setting.camera_log_likelihood(z);
        let g = self.setting.config.grid_cells as i32;
        let (cx, cy) = ((next as i32) % g, (next as i32) / g);
        for &(dx, dy, wgt) in self.setting.kernel.offsets() {
            let (x, y) = (cx + dx, cy + dy);
            if (0..g).contains(&x) && (0..g).contains(&y) {
                let n = (y * g + x) as usize;
                self.touch(sim, n);
                for (a, l) in sim.log_lambda_t[n].iter_mut().zip(&ll) {
                    *a += wgt * l;
                }
            }
        }
        self.learn(sim, next);
    }
}

impl InfoDomain for MvpDomain<'_> {
    type Action = MvpAction;
    type Sim = MvpSim;

    fn new_sim(&self) -> MvpSim {
        let cells = self.setting.config.grid_cells.pow(2);
        let mut alpha = [0.0; CLASSES * CLASSES];
        alpha.copy_from_slice(self.belief.alpha());
        MvpSim {
            cell: self.cell,
            remaining: self.remaining,
            stamp: 1,
            cell_stamp: vec![0; cells],
            hyp_stamp: vec![0; cells],
            hypothesis: vec![(0, 0); cells],
            log_lambda_t: vec![[0.0; CLASSES]; cells],
            lambda_w: vec![[1.0; CLASSES]; cells],
            contribution: vec![None; cells],
            seen: vec![(false, false); cells],
            alpha,
        }
    }

    fn reset(&self, sim: &mut MvpSim) {
        sim.cell = self.cell;
        sim.remaining = self.remaining;
        sim.alpha.copy_from_slice(self.belief.alpha());
        sim.stamp = sim.stamp.wrapping_add(1);
        if sim.stamp == 0 {
            sim.cell_stamp.fill(0);
            sim.hyp_stamp.fill(0);
            sim.stamp = 1;
        }
    }

    fn feasible(&self, sim: &MvpSim, out: &mut Vec<MvpAction>) {
        self.setting.feasible_actions(sim.cell, sim.remaining, out);
    }

    fn step(&self, sim: &mut MvpSim, action: MvpAction, rng: &mut PlanRng) {
        let cost = self.setting.cost(action);
        let Some(next) = self.setting.next_cell(sim.cell, action) else {
            return;
        };
        if cost > sim.remaining {
            return;
        }
        self.touch(sim, next);
        let (t, w) = self.hypothesis(sim, next, rng);
        let (_, seen_nss) = sim.seen[next];
        let repeats = self.belief.repeats_informative();
        // Draw in the order the simulator always has: spectrometer first, then camera.
        let z_nss = (action == MvpAction::Nss && (repeats || !seen_nss)).then(|| {
            sample(
                rng,
                &self.setting.nss_model[usize::from(w) * CLASSES..][..CLASSES],
            )
        });
        let camera_reads = repeats || !sim.seen[next].0;
        let z_camera = camera_reads.then(|| {
            sample(
                rng,
                &self.setting.camera_model[usize::from(t) * CLASSES..][..CLASSES],
            )
        });
        self.observe(sim, action, z_camera, z_nss);
    }

    fn gain(&self, sim: &mut MvpSim) -> f64 {
        let theta = Self::theta(&sim.alpha);
        let cells = self.setting.config.grid_cells.pow(2);
        let mut gain = 0.0;
        for n in 0..cells {
            let touched = sim.cell_stamp[n] == sim.stamp;
            let (lt, lw) = if touched {
                (&sim.log_lambda_t[n], &sim.lambda_w[n])
            } else {
                (self.belief.log_lambda_t(n), self.belief.lambda_w(n))
            };
            let joint = cell_joint(self.belief.log_prior_t(n), lt, &theta, lw);
            gain += self.belief.water_entropy(n) - entropy(&water_marginal(&joint));
        }
        gain
    }

    fn cost(&self, action: MvpAction) -> f64 {
        f64::from(self.setting.cost(action))
    }

    fn entropy(&self) -> f64 {
        self.belief.total_entropy()
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]

    use super::*;
    use crate::mvp::config::MvpLearning;

    /// The simulator learns by the rule the belief learns by: a camera reading of a cell the
    /// spectrometer has not read adds a count under `every_observed_cell` and none under
    /// `spectrometer_cells`, and the gain the simulator measures for it is the real belief's.
    #[test]
    fn the_simulator_learns_by_the_beliefs_rule() {
        for learning in [
            MvpLearning::EveryObservedCell,
            MvpLearning::SpectrometerCells,
        ] {
            let config = MvpConfig {
                learning,
                ..MvpConfig::default()
            };
            let s = MvpSetting::new(config, knowledge::mvp_network().unwrap()).unwrap();
            let mut belief = s.prior_belief(None, None).unwrap();
            // One reading first, so that `E[theta]` is not uniform and camera counts matter.
            belief.observe_water(0, &s.nss_likelihood(0)).unwrap();
            belief
                .observe_terrain(0, &s.camera_log_likelihood(0), &s.kernel)
                .unwrap();
            let domain = MvpDomain {
                setting: &s,
                belief: &belief,
                cell: 0,
                remaining: 100,
            };
            let mut sim = domain.new_sim();
            domain.reset(&mut sim);
            domain.observe(&mut sim, MvpAction::Move(Direction::East), Some(0), None);
            let mut real = belief.clone();
            real.observe_terrain(1, &s.camera_log_likelihood(0), &s.kernel)
                .unwrap();

            let counts = |alpha: &[f64]| alpha.iter().sum::<f64>();
            let camera_count = match learning {
                MvpLearning::EveryObservedCell => 1.0,
                MvpLearning::SpectrometerCells => 0.0,
            };
            assert!(
                (counts(real.alpha()) - (9.0 + 1.0 + camera_count)).abs() < 1e-9,
                "{learning:?}: {:?}",
                real.alpha()
            );
            assert!((counts(&sim.alpha) - counts(real.alpha())).abs() < 1e-9);
            let gain = domain.gain(&mut sim);
            let real_gain = belief.total_entropy() - real.total_entropy();
            assert!(
                (gain - real_gain).abs() < 1e-9,
                "{learning:?}: simulated {gain}, real {real_gain}"
            );
        }
    }
}
