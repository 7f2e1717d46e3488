//! The robot's belief in the Mars study: `P(L)` for every location cell, the rocks it has seen,
//! and what it has read with the UV sensor.
//!
//! The belief is kept in log form. Each source of evidence (a seen rock, a cell's UV readings)
//! holds its current likelihood message over `L`, exact under the network: a rock keeps the
//! product of its camera likelihoods on each feature, a cell the product of its UV likelihoods on
//! `B`. When a source's message changes from `m_old` to `m_new`, every cell within the spatial
//! kernel adds `w * (log m_new - log m_old)` to its log-belief. So repeated looks at one rock or
//! cell are combined correctly, and no observation history is kept.

use std::collections::HashMap;

use super::geometry::Footprints;
use super::model::{LogMessage, MarsModel, LOCATION_TYPES};
use super::world::MarsObservation;
use planning::belief::{entropy, recognition, softmax_into, SpatialKernel};

#[derive(Debug, Clone)]
struct RockBelief {
    /// Per feature, the product of `P(z | f)` over this rock's sightings.
    lambda: Vec<f64>,
    log_message: LogMessage,
}

/// The belief map of the Mars study.
#[derive(Debug, Clone)]
pub struct MarsBelief {
    grid: usize,
    rows: usize,
    words: usize,
    kernel: SpatialKernel,
    log_prior: LogMessage,
    acc: Vec<LogMessage>,
    probs: Vec<[f64; LOCATION_TYPES]>,
    entropy: Vec<f64>,
    total_entropy: f64,
    seen: Vec<u64>,
    rocks: HashMap<u64, RockBelief>,
    lambda_b: Vec<f64>,
    uv_log_message: Vec<LogMessage>,
    uv_reads: Vec<u32>,
    nb: usize,
}

impl MarsBelief {
    /// The prior belief: every cell at the network's prior on `L`, nothing seen.
    pub fn new(
        grid: usize,
        rows: usize,
        words: usize,
        model: &MarsModel,
        kernel: SpatialKernel,
    ) -> Self {
        let cells = grid * rows;
        let h = entropy(&model.prior);
        Self {
            grid,
            rows,
            words,
            kernel,
            log_prior: model.log_prior,
            acc: vec![[0.0; LOCATION_TYPES]; cells],
            probs: vec![model.prior; cells],
            entropy: vec![h; cells],
            total_entropy: h * cells as f64,
            seen: vec![0; cells * words],
            rocks: HashMap::new(),
            lambda_b: vec![1.0; cells * model.nb],
            uv_log_message: vec![[0.0; LOCATION_TYPES]; cells],
            uv_reads: vec![0; cells],
            nb: model.nb,
        }
    }

    /// Location cells along x.
    pub fn grid(&self) -> usize {
        self.grid
    }

    /// Location cells along y.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// `P(L)` of one cell.
    pub fn probabilities(&self, cell: usize) -> &[f64; LOCATION_TYPES] {
        &self.probs[cell]
    }

    /// Entropy of one cell's `L`, in nats.
    pub fn cell_entropy(&self, cell: usize) -> f64 {
        self.entropy[cell]
    }

    /// The sum of all cells' entropies (the joint entropy, cells being independent), in nats.
    pub fn total_entropy(&self) -> f64 {
        self.total_entropy
    }

    /// The accumulated log-likelihood of one cell (log-belief minus log-prior).
    pub(crate) fn log_evidence(&self, cell: usize) -> &LogMessage {
        &self.acc[cell]
    }

    /// The log-prior of every cell.
    pub(crate) fn log_prior(&self) -> &LogMessage {
        &self.log_prior
    }

    /// Whether the camera has seen any of a location cell's ground.
    pub fn camera_saw(&self, cell: usize) -> bool {
        self.seen_mask(cell).iter().any(|&w| w != 0)
    }

    /// Which rock cells of a location cell have been seen.
    pub(crate) fn seen_mask(&self, cell: usize) -> &[u64] {
        &self.seen[cell * self.words..(cell + 1) * self.words]
    }

    /// The accumulated UV likelihood over `B` of a cell.
    pub(crate) fn uv_lambda(&self, cell: usize) -> &[f64] {
        &self.lambda_b[cell * self.nb..(cell + 1) * self.nb]
    }

    /// The current UV message of a cell.
    pub(crate) fn uv_message(&self, cell: usize) -> &LogMessage {
        &self.uv_log_message[cell]
    }

    /// How many UV readings of a cell the belief holds.
    pub fn uv_reads(&self, cell: usize) -> u32 {
        self.uv_reads[cell]
    }

    /// The number of distinct rocks seen so far.
    pub fn rocks_seen(&self) -> usize {
        self.rocks.len()
    }

    /// The number of rock cells seen so far.
    pub fn rock_cells_seen(&self) -> u64 {
        self.seen.iter().map(|w| u64::from(w.count_ones())).sum()
    }

    /// Mean over cells of the belief in each cell's true type (the recognition score), the
    /// true type of every cell given in cell order.
    pub fn recognition(&self, truth: &[u8]) -> f64 {
        self.recognition_of(truth.iter().map(|&t| Some(usize::from(t))))
    }

    /// The recognition score against a truth that may be unknown in places: the mean belief in
    /// the true type over the cells (in cell order) whose type is given.
    pub fn recognition_of(&self, truth: impl IntoIterator<Item = Option<usize>>) -> f64 {
        recognition(self.probs.iter().map(|p| p.as_slice()).zip(truth))
    }

    /// Folds an observation into the belief.
    pub fn update(
        &mut self,
        observation: &MarsObservation,
        model: &MarsModel,
        footprints: &Footprints,
    ) {
        let mut deltas: Vec<(usize, LogMessage)> = Vec::new();
        match observation {
            MarsObservation::Camera { pose, rocks } => {
                let (g, h) = (self.grid as i32, self.rows as i32);
                for fc in footprints.of(pose.heading) {
                    let (x, y) = (pose.x + fc.dx, pose.y + fc.dy);
                    if !(0..g).contains(&x) || !(0..h).contains(&y) {
                        continue;
                    }
                    let cell = (y * g + x) as usize;
                    for (s, m) in self.seen[cell * self.words..(cell + 1) * self.words]
                        .iter_mut()
                        .zip(&fc.mask)
                    {
                        *s |= m;
                    }
                }
                let mut state = model.rock_template.state();
                for sighting in rocks {
                    let key = (u64::from(sighting.cell.0) << 16) | u64::from(sighting.bit);
                    let rock = self.rocks.entry(key).or_insert_with(|| RockBelief {
                        lambda: model
                            .features
                            .iter()
                            .flat_map(|f| vec![1.0; f.nf])
                            .collect(),
                        log_message: [0.0; LOCATION_TYPES],
                    });
                    model.rock_template.clear(&mut state);
                    let mut offset = 0;
                    for (k, f) in model.features.iter().enumerate() {
                        let z = usize::from(sighting.z[k]);
                        let lam = &mut rock.lambda[offset..offset + f.nf];
                        for (fv, l) in lam.iter_mut().enumerate() {
                            *l *= f.observation[fv * f.nz + z];
                        }
                        // Rescale so long histories do not underflow; messages are relative.
                        let max = lam.iter().copied().fold(0.0, f64::max);
                        if max > 0.0 {
                            lam.iter_mut().for_each(|l| *l /= max);
                        }
                        model.rock_template.likelihood(&mut state, f.node, lam);
                        offset += f.nf;
                    }
                    let mut m = [0.0; LOCATION_TYPES];
                    model.rock_template.root_message(&mut state, &mut m);
                    let new = m.map(f64::ln);
                    let mut delta = [0.0; LOCATION_TYPES];
                    for (d, (n, o)) in delta.iter_mut().zip(new.iter().zip(&rock.log_message)) {
                        *d = n - o;
                    }
                    rock.log_message = new;
                    deltas.push((sighting.cell.index(), delta));
                }
            }
            MarsObservation::Uv { cell, reading } => {
                let cell = cell.index();
                self.uv_reads[cell] = self.uv_reads[cell].saturating_add(1);
                let u = usize::from(*reading);
                let lam = &mut self.lambda_b[cell * self.nb..(cell + 1) * self.nb];
                for (b, l) in lam.iter_mut().enumerate() {
                    *l *= model.reading_given_uv[b * model.nu + u];
                }
                let max = lam.iter().copied().fold(0.0, f64::max);
                if max > 0.0 {
                    lam.iter_mut().for_each(|l| *l /= max);
                }
                let new = model.uv_log_message(lam);
                let old = self.uv_log_message[cell];
                let mut delta = [0.0; LOCATION_TYPES];
                for (d, (n, o)) in delta.iter_mut().zip(new.iter().zip(&old)) {
                    *d = n - o;
                }
                self.uv_log_message[cell] = new;
                deltas.push((cell, delta));
            }
        }
        self.spread(&deltas);
    }

    /// Adds each source's message change to the cells within the kernel, then refreshes them.
    fn spread(&mut self, deltas: &[(usize, LogMessage)]) {
        let (g, h) = (self.grid as i32, self.rows as i32);
        let mut touched: Vec<usize> = Vec::new();
        for &(cell, delta) in deltas {
            let (cx, cy) = ((cell % self.grid) as i32, (cell / self.grid) as i32);
            for &(dx, dy, w) in self.kernel.offsets() {
                let (x, y) = (cx + dx, cy + dy);
                if !(0..g).contains(&x) || !(0..h).contains(&y) {
                    continue;
                }
                let t = (y * g + x) as usize;
                for (a, d) in self.acc[t].iter_mut().zip(&delta) {
                    *a += w * d;
                }
                touched.push(t);
            }
        }
        touched.sort_unstable();
        touched.dedup();
        for t in touched {
            let mut logits = self.log_prior;
            for (l, a) in logits.iter_mut().zip(&self.acc[t]) {
                *l += a;
            }
            softmax_into(&logits, &mut self.probs[t]);
            self.entropy[t] = entropy(&self.probs[t]);
        }
        self.total_entropy = self.entropy.iter().sum();
    }
}
