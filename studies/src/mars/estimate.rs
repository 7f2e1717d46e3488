//! The Mars study's gain model for informed MCTS: a deterministic estimate of the expected
//! information gain of an action, cheap enough to score every action of every rollout step.
//!
//! Both sensors inform `L` of the cell they read and, through the spatial kernel, of the cells
//! around it; what they can still teach there is bounded by the entropy around the cell that
//! the sequence has not yet claimed, `A(c) = sum_k w_k H(c + k) r(c + k)`, scaled by the mutual
//! information one observation carries at the prior, relative to the prior entropy. With
//! `overlap_claims` (the Mars Lab), every sketched observation of expected information `q H0` at
//! `c` claims its share of the cells around it: `r(c + k) *= 1 - q w_k`, so readings whose
//! kernels overlap are worth less together than apart (diminishing returns within a region);
//! without (the study), `r` stays 1.
//!
//! * camera: `sum over footprint cells c of fresh(c) * density * I(L; rock) / H0 * A(c)`, where
//!   `fresh(c)` counts the rock cells of `c` in the footprint not seen before (in reality or
//!   earlier in the sketched sequence): unseen ground, each cell of it holding a rock with the
//!   prior density;
//! * UV: `I(L; U) / H0 * A(c) * 0.5^reads`, halved for every reading of the cell before (a second
//!   reading of the same powder teaches less than the first).
//!
//! Both are in the same units (nats relative to the prior entropy), so the planner compares them
//! as they are; it can also calibrate them against sampled gains at every decision
//! (`calibration_samples`), which the study measured and does without (decision 0008).

use super::domain::MarsDomain;
use super::geometry::{GridPose, MarsAction, Sensor};
use super::model::{MarsModel, LOCATION_TYPES};
use planning::belief::entropy;
use planning::{Estimate, GainModel};

/// Calibration class of camera actions.
pub const CAMERA_CLASS: usize = 0;
/// Calibration class of UV actions.
pub const UV_CLASS: usize = 1;

/// Scratch of one estimated Mars sequence: pose, budget, what it has covered, and the
/// decision's per-cell tables.
#[derive(Debug, Clone)]
pub struct MarsSketch {
    pose: GridPose,
    remaining: u32,
    stamp: u32,
    seen_stamp: Vec<u32>,
    seen: Vec<u64>,
    uv_stamp: Vec<u32>,
    uv_reads: Vec<u32>,
    /// Per cell, the share of its entropy the sketched sequence has not yet claimed.
    residual_stamp: Vec<u32>,
    residual: Vec<f64>,
    camera_weight: f64,
    uv_weight: f64,
    /// Without overlap claims nothing is ever claimed, so the entropy around a cell is the
    /// decision's: kept per cell once computed (NaN until then; empty with claims).
    around: Vec<std::cell::Cell<f64>>,
}

/// `I(L; X)` in nats for an observation `X` with `P(X = x | L = l)` at `likelihood(l, x)`.
fn mutual_information(
    prior: &[f64; LOCATION_TYPES],
    outcomes: usize,
    likelihood: impl Fn(usize, usize) -> f64,
) -> f64 {
    let mut marginal = vec![0.0; outcomes];
    let mut conditional = 0.0;
    let mut row = vec![0.0; outcomes];
    for (l, &p) in prior.iter().enumerate() {
        for (x, r) in row.iter_mut().enumerate() {
            *r = likelihood(l, x);
            marginal[x] += p * *r;
        }
        conditional += p * entropy(&row);
    }
    (entropy(&marginal) - conditional).max(0.0)
}

/// Information one fresh rock and one UV reading carry about `L` at the prior, in nats.
pub(crate) fn prior_informativeness(model: &MarsModel) -> (f64, f64) {
    let combos = model.combo_log_message.len();
    let rock = mutual_information(&model.prior, combos, |l, c| {
        let cdf = &model.combo_cdf[l];
        let below = if c == 0 { 0.0 } else { cdf[c - 1] };
        (cdf[c] - below).max(0.0)
    });
    let (nb, nu) = (model.nb, model.nu);
    let uv = mutual_information(&model.prior, nu, |l, u| {
        (0..nb)
            .map(|b| model.uv_given_location[l * nb + b] * model.reading_given_uv[b * nu + u])
            .sum()
    });
    (rock, uv)
}

impl MarsDomain<'_> {
    fn sketch_seen<'s>(&'s self, sketch: &'s MarsSketch, cell: usize) -> &'s [u64] {
        let w = self.setting.footprints.words;
        if sketch.seen_stamp[cell] == sketch.stamp {
            &sketch.seen[cell * w..(cell + 1) * w]
        } else {
            self.belief.seen_mask(cell)
        }
    }

    fn cell_of(&self, x: i32, y: i32) -> Option<usize> {
        let (g, h) = (
            self.setting.config.grid_cells as i32,
            self.setting.config.rows() as i32,
        );
        ((0..g).contains(&x) && (0..h).contains(&y)).then(|| (y * g + x) as usize)
    }

    /// The share of a cell's entropy the sketch has not claimed yet.
    fn residual(&self, sketch: &MarsSketch, cell: usize) -> f64 {
        if sketch.residual_stamp[cell] == sketch.stamp {
            sketch.residual[cell]
        } else {
            1.0
        }
    }

    /// `sum_k w_k H(c + k) r(c + k)`: the kernel-weighted entropy around `cell` that the sketch
    /// has not claimed; without overlap claims `r = 1`, so it is computed once per cell and
    /// decision.
    fn around(&self, sketch: &MarsSketch, cell: usize) -> f64 {
        if !self.setting.config.overlap_claims {
            let slot = &sketch.around[cell];
            if slot.get().is_nan() {
                slot.set(self.entropy_around(sketch, cell));
            }
            return slot.get();
        }
        self.entropy_around(sketch, cell)
    }

    /// [`Self::around`], computed.
    fn entropy_around(&self, sketch: &MarsSketch, cell: usize) -> f64 {
        let g = self.setting.config.grid_cells as i32;
        let (cx, cy) = ((cell as i32) % g, (cell as i32) / g);
        let mut a = 0.0;
        for &(dx, dy, w) in self.setting.kernel.offsets() {
            if let Some(t) = self.cell_of(cx + dx, cy + dy) {
                a += w * self.belief.cell_entropy(t) * self.residual(sketch, t);
            }
        }
        a
    }

    /// Claims the share `q` (at full kernel weight) of the entropy around `cell`: an observation
    /// there of expected information `q * H0` leaves `1 - q w` of each neighbour's entropy.
    fn claim(&self, sketch: &mut MarsSketch, cell: usize, q: f64) {
        if !self.setting.config.overlap_claims {
            return;
        }
        let g = self.setting.config.grid_cells as i32;
        let (cx, cy) = ((cell as i32) % g, (cell as i32) / g);
        for &(dx, dy, w) in self.setting.kernel.offsets() {
            if let Some(t) = self.cell_of(cx + dx, cy + dy) {
                if sketch.residual_stamp[t] != sketch.stamp {
                    sketch.residual_stamp[t] = sketch.stamp;
                    sketch.residual[t] = 1.0;
                }
                sketch.residual[t] *= (1.0 - q * w).clamp(0.0, 1.0);
            }
        }
    }

    fn uv_reads(&self, sketch: &MarsSketch, cell: usize) -> u32 {
        let sketched = if sketch.uv_stamp[cell] == sketch.stamp {
            sketch.uv_reads[cell]
        } else {
            0
        };
        self.belief.uv_reads(cell) + sketched
    }
}

impl GainModel for MarsDomain<'_> {
    type Sketch = MarsSketch;

    fn new_sketch(&self) -> MarsSketch {
        let cells = self.setting.config.cells();
        let w = self.setting.footprints.words;
        let h0 = entropy(&self.setting.model.prior).max(f64::MIN_POSITIVE);
        let (rock, uv) = prior_informativeness(&self.setting.model);
        MarsSketch {
            pose: self.pose,
            remaining: self.remaining,
            stamp: 1,
            seen_stamp: vec![0; cells],
            seen: vec![0; cells * w],
            uv_stamp: vec![0; cells],
            uv_reads: vec![0; cells],
            residual_stamp: vec![0; cells],
            residual: vec![1.0; cells],
            camera_weight: self.setting.config.rock_density * rock / h0,
            uv_weight: uv / h0,
            around: if self.setting.config.overlap_claims {
                Vec::new()
            } else {
                (0..cells).map(|_| std::cell::Cell::new(f64::NAN)).collect()
            },
        }
    }

    fn reset_sketch(&self, sketch: &mut MarsSketch) {
        sketch.pose = self.pose;
        sketch.remaining = self.remaining;
        sketch.stamp = sketch.stamp.wrapping_add(1);
        if sketch.stamp == 0 {
            sketch.seen_stamp.fill(0);
            sketch.uv_stamp.fill(0);
            sketch.residual_stamp.fill(0);
            sketch.stamp = 1;
        }
    }

    fn sketch_feasible(&self, sketch: &MarsSketch, out: &mut Vec<MarsAction>) {
        self.setting
            .feasible_actions(sketch.pose, sketch.remaining, out);
    }

    fn estimate(&self, sketch: &MarsSketch, action: MarsAction) -> Estimate {
        let next = action.motion.apply(sketch.pose);
        match action.sensor {
            Sensor::Camera => {
                let mut value = 0.0;
                for fc in self.setting.footprints.of(next.heading) {
                    let Some(cell) = self.cell_of(next.x + fc.dx, next.y + fc.dy) else {
                        continue;
                    };
                    let fresh: u32 = fc
                        .mask
                        .iter()
                        .zip(self.sketch_seen(sketch, cell))
                        .map(|(m, s)| (m & !s).count_ones())
                        .sum();
                    value += f64::from(fresh) * self.around(sketch, cell);
                }
                Estimate {
                    value: value * sketch.camera_weight,
                    class: CAMERA_CLASS,
                }
            }
            Sensor::Uv => {
                let value = self.setting.uv_cell(next).map_or(0.0, |cell| {
                    let reads = self.uv_reads(sketch, cell).min(60) as i32;
                    self.around(sketch, cell) * sketch.uv_weight * 0.5f64.powi(reads)
                });
                Estimate {
                    value,
                    class: UV_CLASS,
                }
            }
        }
    }

    fn advance(&self, sketch: &mut MarsSketch, action: MarsAction) {
        let cost = self.setting.cost(action);
        let next = action.motion.apply(sketch.pose);
        if cost > sketch.remaining || !self.setting.on_map(next) {
            return;
        }
        sketch.pose = next;
        sketch.remaining -= cost;
        match action.sensor {
            Sensor::Camera => {
                let w = self.setting.footprints.words;
                for fc in self.setting.footprints.of(next.heading) {
                    let Some(cell) = self.cell_of(next.x + fc.dx, next.y + fc.dy) else {
                        continue;
                    };
                    if sketch.seen_stamp[cell] != sketch.stamp {
                        sketch.seen_stamp[cell] = sketch.stamp;
                        sketch.seen[cell * w..(cell + 1) * w]
                            .copy_from_slice(self.belief.seen_mask(cell));
                    }
                    let mut fresh = 0u32;
                    for (s, m) in sketch.seen[cell * w..(cell + 1) * w]
                        .iter_mut()
                        .zip(&fc.mask)
                    {
                        fresh += (m & !*s).count_ones();
                        *s |= m;
                    }
                    if fresh > 0 {
                        let q = f64::from(fresh) * sketch.camera_weight;
                        self.claim(sketch, cell, q);
                    }
                }
            }
            Sensor::Uv => {
                if let Some(cell) = self.setting.uv_cell(next) {
                    let reads = self.uv_reads(sketch, cell).min(60) as i32;
                    let q = sketch.uv_weight * 0.5f64.powi(reads);
                    self.claim(sketch, cell, q);
                    if sketch.uv_stamp[cell] != sketch.stamp {
                        sketch.uv_stamp[cell] = sketch.stamp;
                        sketch.uv_reads[cell] = 0;
                    }
                    sketch.uv_reads[cell] += 1;
                }
            }
        }
    }

    fn budget_left(&self) -> f64 {
        f64::from(self.remaining)
    }
}
