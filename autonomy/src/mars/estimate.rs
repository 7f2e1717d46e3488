//! The Mars study's gain model for informed MCTS: a deterministic estimate of the expected
//! information gain of an action, cheap enough to score every action of every rollout step.
//!
//! Both sensors inform `L` of the cell they read and, through the spatial kernel, of the cells
//! around it; what they can still teach there is bounded by the entropy around the cell. So
//! each decision precomputes, per cell, the kernel-weighted entropy around it, `A(c) = sum_k w_k
//! H(c + k)` (`around`), and scales it by the mutual information one observation carries at the
//! prior, relative to the prior entropy:
//!
//! * camera: `sum over footprint cells c of fresh(c) * density * I(L; rock) / H0 * A(c)`, where
//!   `fresh(c)` counts the rock cells of `c` in the footprint not seen before (in reality or
//!   earlier in the sketched sequence): unseen ground, each cell of it holding a rock with the
//!   prior density;
//! * UV: `I(L; U) / H0 * A(c) * 0.5^reads`, halved for every reading of the cell before (a second
//!   reading of the same powder teaches less than the first).
//!
//! The planner calibrates both against sampled gains at every decision, so these constants only
//! need the right shape; entropies are those of the decision's belief (a sketched sequence does
//! not lower them), which rules out counting the same ground twice but not diminishing returns
//! within a region.

use super::belief::MarsBelief;
use super::domain::MarsDomain;
use super::geometry::{GridPose, MarsAction, Sensor};
use super::model::{MarsModel, LOCATION_TYPES};
use crate::belief::entropy;
use crate::plan::{Estimate, GainModel};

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
    around: Vec<f64>,
    camera_weight: f64,
    uv_weight: f64,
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

    fn uv_reads(&self, sketch: &MarsSketch, cell: usize) -> u32 {
        let sketched = if sketch.uv_stamp[cell] == sketch.stamp {
            sketch.uv_reads[cell]
        } else {
            0
        };
        self.belief.uv_reads(cell) + sketched
    }
}

/// The kernel-weighted entropy around every cell of a belief.
fn entropy_around(belief: &MarsBelief, kernel: &crate::belief::SpatialKernel) -> Vec<f64> {
    let (g, h) = (belief.grid() as i32, belief.rows() as i32);
    let mut around = vec![0.0; (g * h) as usize];
    for y in 0..h {
        for x in 0..g {
            let mut a = 0.0;
            for &(dx, dy, w) in kernel.offsets() {
                let (tx, ty) = (x + dx, y + dy);
                if (0..g).contains(&tx) && (0..h).contains(&ty) {
                    a += w * belief.cell_entropy((ty * g + tx) as usize);
                }
            }
            around[(y * g + x) as usize] = a;
        }
    }
    around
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
            around: entropy_around(self.belief, &self.setting.kernel),
            camera_weight: self.setting.config.rock_density * rock / h0,
            uv_weight: uv / h0,
        }
    }

    fn reset_sketch(&self, sketch: &mut MarsSketch) {
        sketch.pose = self.pose;
        sketch.remaining = self.remaining;
        sketch.stamp = sketch.stamp.wrapping_add(1);
        if sketch.stamp == 0 {
            sketch.seen_stamp.fill(0);
            sketch.uv_stamp.fill(0);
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
                    value += f64::from(fresh) * sketch.around[cell];
                }
                Estimate {
                    value: value * sketch.camera_weight,
                    class: CAMERA_CLASS,
                }
            }
            Sensor::Uv => {
                let value = self.setting.uv_cell(next).map_or(0.0, |cell| {
                    let reads = self.uv_reads(sketch, cell).min(60) as i32;
                    sketch.around[cell] * sketch.uv_weight * 0.5f64.powi(reads)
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
                    for (s, m) in sketch.seen[cell * w..(cell + 1) * w]
                        .iter_mut()
                        .zip(&fc.mask)
                    {
                        *s |= m;
                    }
                }
            }
            Sensor::Uv => {
                if let Some(cell) = self.setting.uv_cell(next) {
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
