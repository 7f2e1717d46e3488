//! The robot's belief in the MVP study (paper Sec. VII-C): per cell, terrain evidence from the
//! camera (spread to neighbours by the spatial kernel) and water evidence from the neutron
//! spectrometer; globally, Dirichlet hyper-parameters over `P(W | T)` learned as it goes.
//!
//! Learning goes through the knowledge engine: after an observation in cell `n`, the network's
//! `W | T` table is set to `E[theta]` and the engine's family posterior `P(T_n, W_n | Z_n)` is
//! added to the hyper-parameters (`DirichletCpt::learn`). Each cell contributes its latest family
//! posterior once: when a cell is observed again its previous contribution is taken back, so
//! re-reading a cell does not count its evidence twice. The per-cell marginals of `W` over the
//! whole map are evaluated with [`cell_joint`], the same product the engine computes for this
//! four-node network, written out because it runs for every cell after every step (a test checks
//! it against the engine).

use knowledge::{BayesNet, DirichletCpt, DirichletError, Evidence, VarId};
use planning::belief::{entropy, recognition, SpatialKernel};

use super::config::MvpLearning;
use super::domain::MvpSetting;
use super::world::CLASSES;

/// A joint distribution over `(T, W)`, row-major by `T`.
pub type Joint = [f64; CLASSES * CLASSES];

/// `P(T, W | evidence)` of one cell: `prior(t) lambda_t(t) theta(t, w) lambda_w(w)`, normalised.
pub fn cell_joint(
    log_prior_t: &[f64; CLASSES],
    log_lambda_t: &[f64; CLASSES],
    theta: &Joint,
    lambda_w: &[f64; CLASSES],
) -> Joint {
    let mut logits = [0.0; CLASSES];
    for t in 0..CLASSES {
        logits[t] = log_prior_t[t] + log_lambda_t[t];
    }
    let max = logits.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let mut joint = [0.0; CLASSES * CLASSES];
    let mut sum = 0.0;
    for t in 0..CLASSES {
        let pt = (logits[t] - max).exp();
        for w in 0..CLASSES {
            let v = pt * theta[t * CLASSES + w] * lambda_w[w];
            joint[t * CLASSES + w] = v;
            sum += v;
        }
    }
    if sum > 0.0 {
        joint.iter_mut().for_each(|v| *v /= sum);
    }
    joint
}

/// The `W` marginal of a joint.
pub fn water_marginal(joint: &Joint) -> [f64; CLASSES] {
    let mut m = [0.0; CLASSES];
    for t in 0..CLASSES {
        for w in 0..CLASSES {
            m[w] += joint[t * CLASSES + w];
        }
    }
    m
}

/// The robot's belief over the MVP map.
#[derive(Debug, Clone)]
pub struct MvpBelief {
    grid: usize,
    net: BayesNet,
    t_var: VarId,
    w_var: VarId,
    log_prior_t: Vec<[f64; CLASSES]>,
    log_lambda_t: Vec<[f64; CLASSES]>,
    lambda_w: Vec<[f64; CLASSES]>,
    contribution: Vec<Option<Joint>>,
    theta: DirichletCpt,
    water: Vec<[f64; CLASSES]>,
    water_entropy: Vec<f64>,
    total_entropy: f64,
    repeats_informative: bool,
    learning: MvpLearning,
    seen_camera: Vec<bool>,
    seen_nss: Vec<bool>,
}

impl MvpBelief {
    /// A belief over `setting`'s map with per-cell terrain priors and initial hyper-parameters.
    pub(crate) fn new(
        setting: &MvpSetting,
        prior_t: Vec<[f64; CLASSES]>,
        theta: DirichletCpt,
    ) -> Self {
        let grid = setting.config.grid_cells;
        let cells = grid * grid;
        let mut belief = Self {
            grid,
            net: setting.net.clone(),
            t_var: setting.t_var,
            w_var: setting.w_var,
            log_prior_t: prior_t.iter().map(|p| p.map(f64::ln)).collect(),
            log_lambda_t: vec![[0.0; CLASSES]; cells],
            lambda_w: vec![[1.0; CLASSES]; cells],
            contribution: vec![None; cells],
            theta,
            water: vec![[0.0; CLASSES]; cells],
            water_entropy: vec![0.0; cells],
            total_entropy: 0.0,
            repeats_informative: setting.config.repeat_readings_informative,
            learning: setting.config.learning,
            seen_camera: vec![false; cells],
            seen_nss: vec![false; cells],
        };
        belief.refresh();
        belief
    }

    /// Cells along a side.
    pub fn grid(&self) -> usize {
        self.grid
    }

    /// `P(W)` of a cell.
    pub fn water(&self, cell: usize) -> &[f64; CLASSES] {
        &self.water[cell]
    }

    /// Entropy of a cell's `W`, nats.
    pub fn water_entropy(&self, cell: usize) -> f64 {
        self.water_entropy[cell]
    }

    /// Sum of the entropies of every cell's `W`, nats.
    pub fn total_entropy(&self) -> f64 {
        self.total_entropy
    }

    /// The current expectation `E[theta]` of `P(W | T)`, row-major by `T`.
    pub fn theta(&self) -> Joint {
        let mut out = [0.0; CLASSES * CLASSES];
        self.theta.expectation_into(&mut out);
        out
    }

    /// The Dirichlet hyper-parameters.
    pub fn alpha(&self) -> &[f64] {
        self.theta.alpha()
    }

    /// Mean over cells of the belief in each cell's true water class.
    pub fn recognition(&self, water: &[u8]) -> f64 {
        let truth = water.iter().map(|&w| Some(usize::from(w)));
        recognition(self.water.iter().map(|p| p.as_slice()).zip(truth))
    }

    pub(crate) fn log_prior_t(&self, cell: usize) -> &[f64; CLASSES] {
        &self.log_prior_t[cell]
    }
    pub(crate) fn log_lambda_t(&self, cell: usize) -> &[f64; CLASSES] {
        &self.log_lambda_t[cell]
    }
    pub(crate) fn lambda_w(&self, cell: usize) -> &[f64; CLASSES] {
        &self.lambda_w[cell]
    }
    pub(crate) fn contribution(&self, cell: usize) -> Option<&Joint> {
        self.contribution[cell].as_ref()
    }
    pub(crate) fn seen(&self, cell: usize) -> (bool, bool) {
        (self.seen_camera[cell], self.seen_nss[cell])
    }
    pub(crate) fn repeats_informative(&self) -> bool {
        self.repeats_informative
    }
    /// Whether a cell teaches `P(W | T)` under the learning rule, given whether the
    /// spectrometer has read it.
    pub(crate) fn teaches(&self, seen_nss: bool) -> bool {
        match self.learning {
            MvpLearning::EveryObservedCell => true,
            MvpLearning::SpectrometerCells => seen_nss,
        }
    }

    /// The joint `P(T, W | evidence)` of a cell under the current `E[theta]`.
    pub fn joint(&self, cell: usize) -> Joint {
        cell_joint(
            &self.log_prior_t[cell],
            &self.log_lambda_t[cell],
            &self.theta(),
            &self.lambda_w[cell],
        )
    }

    /// A camera reading `z` of cell `cell`: `log P(z | T)` reaches the cells of the kernel.
    pub fn observe_terrain(
        &mut self,
        cell: usize,
        log_likelihood: &[f64; CLASSES],
        kernel: &SpatialKernel,
    ) -> Result<(), DirichletError> {
        if !self.repeats_informative && self.seen_camera[cell] {
            return Ok(());
        }
        self.seen_camera[cell] = true;
        let g = self.grid as i32;
        let (cx, cy) = ((cell % self.grid) as i32, (cell / self.grid) as i32);
        for &(dx, dy, w) in kernel.offsets() {
            let (x, y) = (cx + dx, cy + dy);
            if (0..g).contains(&x) && (0..g).contains(&y) {
                let n = (y * g + x) as usize;
                for (a, l) in self.log_lambda_t[n].iter_mut().zip(log_likelihood) {
                    *a += w * l;
                }
            }
        }
        self.learn(cell)
    }

    /// A spectrometer reading of cell `cell` with likelihood `P(z | W)`.
    pub fn observe_water(
        &mut self,
        cell: usize,
        likelihood: &[f64; CLASSES],
    ) -> Result<(), DirichletError> {
        if !self.repeats_informative && self.seen_nss[cell] {
            return Ok(());
        }
        self.seen_nss[cell] = true;
        let lam = &mut self.lambda_w[cell];
        for (a, l) in lam.iter_mut().zip(likelihood) {
            *a *= l;
        }
        let max = lam.iter().copied().fold(0.0, f64::max);
        if max > 0.0 {
            lam.iter_mut().for_each(|a| *a /= max);
        }
        self.learn(cell)
    }

    /// The conjugate update for a directly observed cell, through the knowledge engine (a cell
    /// that does not teach `P(W | T)` under the learning rule only refreshes the marginals).
    fn learn(&mut self, cell: usize) -> Result<(), DirichletError> {
        if !self.teaches(self.seen_nss[cell]) {
            self.refresh();
            return Ok(());
        }
        let mut evidence = Evidence::new();
        let logits: Vec<f64> = (0..CLASSES)
            .map(|t| {
                self.log_prior_t[cell][t] + self.log_lambda_t[cell][t]
                    - self.net.cpt(self.t_var).table[t].ln()
            })
            .collect();
        let max = logits.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let lik_t: Vec<f64> = logits.iter().map(|l| (l - max).exp()).collect();
        evidence.likelihood_index(&self.net, self.t_var, &lik_t)?;
        evidence.likelihood_index(&self.net, self.w_var, &self.lambda_w[cell])?;
        let joint = self.theta.learn(&mut self.net, self.w_var, &evidence)?;
        if let Some(old) = self.contribution[cell] {
            let back: Vec<f64> = old.iter().map(|v| -v).collect();
            self.theta.update(&back)?;
        }
        let mut stored = [0.0; CLASSES * CLASSES];
        stored.copy_from_slice(&joint);
        self.contribution[cell] = Some(stored);
        self.refresh();
        Ok(())
    }

    fn refresh(&mut self) {
        let theta = self.theta();
        for n in 0..self.water.len() {
            let j = cell_joint(
                &self.log_prior_t[n],
                &self.log_lambda_t[n],
                &theta,
                &self.lambda_w[n],
            );
            self.water[n] = water_marginal(&j);
            self.water_entropy[n] = entropy(&self.water[n]);
        }
        self.total_entropy = self.water_entropy.iter().sum();
    }
}
