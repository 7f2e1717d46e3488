//! The MVP study's gain model for informed MCTS.
//!
//! Each decision precomputes, from the current belief and `E[theta]`, the exact expected
//! reduction of the entropy of `W` that one observation would bring (the per-cell tables):
//!
//! * `camera[c]`: a terrain reading `Z_I` at `c`, spread over the kernel's cells, summed over
//!   them (three outcomes, each cell's joint recomputed);
//! * `nss[c]`: a spectrometer reading `Z_S` at `c` (three outcomes).
//!
//! An action's estimate is the camera's table at the cell it ends in, plus the spectrometer's for
//! `Nss`, halved for every time the sketched sequence has read that cell with that sensor before
//! (and zero for a repeat when repeated readings tell nothing new). What these tables miss is
//! learning: a reading also moves the Dirichlet counts and so the belief in `W` everywhere. The
//! planner's calibration against sampled gains (which do learn, over the whole map) scales each
//! sensor's estimates to what a reading is worth now, so the spectrometer is valued with the
//! correlation it teaches at this point of the mission.

use super::belief::{cell_joint, water_marginal, Joint};
use super::domain::{MvpAction, MvpDomain};
use super::world::CLASSES;
use crate::belief::entropy;
use crate::plan::{Estimate, GainModel};

/// Calibration class of moves (a camera reading at the new cell).
pub const MOVE_CLASS: usize = 0;
/// Calibration class of spectrometer readings.
pub const NSS_CLASS: usize = 1;

/// Scratch of one estimated MVP sequence.
#[derive(Debug, Clone)]
pub struct MvpSketch {
    cell: usize,
    remaining: u32,
    stamp: u32,
    visit_stamp: Vec<u32>,
    camera_reads: Vec<u32>,
    nss_reads: Vec<u32>,
    camera: Vec<f64>,
    nss: Vec<f64>,
}

impl MvpDomain<'_> {
    /// Expected `W` entropy reduction, over the kernel's cells, of a camera reading at `cell`.
    fn camera_value(&self, cell: usize, theta: &Joint) -> f64 {
        let s = self.setting;
        let b = self.belief;
        let g = s.config.grid_cells as i32;
        let p_t = {
            let j = b.joint(cell);
            let mut m = [0.0; CLASSES];
            for t in 0..CLASSES {
                m[t] = (0..CLASSES).map(|w| j[t * CLASSES + w]).sum();
            }
            m
        };
        let (cx, cy) = ((cell as i32) % g, (cell as i32) / g);
        let mut value = 0.0;
        for z in 0..CLASSES {
            let pz: f64 = (0..CLASSES)
                .map(|t| p_t[t] * s.camera_model[t * CLASSES + z])
                .sum();
            if pz <= 0.0 {
                continue;
            }
            let ll = s.camera_log_likelihood(z);
            for &(dx, dy, w) in s.kernel.offsets() {
                let (x, y) = (cx + dx, cy + dy);
                if !((0..g).contains(&x) && (0..g).contains(&y)) {
                    continue;
                }
                let n = (y * g + x) as usize;
                let mut lt = *b.log_lambda_t(n);
                for (a, l) in lt.iter_mut().zip(&ll) {
                    *a += w * l;
                }
                let joint = cell_joint(b.log_prior_t(n), &lt, theta, b.lambda_w(n));
                value += pz * (b.water_entropy(n) - entropy(&water_marginal(&joint)));
            }
        }
        value.max(0.0)
    }

    /// Expected `W` entropy reduction at `cell` of a spectrometer reading there.
    fn nss_value(&self, cell: usize, theta: &Joint) -> f64 {
        let s = self.setting;
        let b = self.belief;
        let pw = b.water(cell);
        let mut value = 0.0;
        for z in 0..CLASSES {
            let pz: f64 = (0..CLASSES)
                .map(|w| pw[w] * s.nss_model[w * CLASSES + z])
                .sum();
            if pz <= 0.0 {
                continue;
            }
            let lik = s.nss_likelihood(z);
            let mut lw = *b.lambda_w(cell);
            for (a, l) in lw.iter_mut().zip(&lik) {
                *a *= l;
            }
            let joint = cell_joint(b.log_prior_t(cell), b.log_lambda_t(cell), theta, &lw);
            value += pz * (b.water_entropy(cell) - entropy(&water_marginal(&joint)));
        }
        value.max(0.0)
    }

    fn reads(stamp: u32, sketch: &MvpSketch, cell: usize) -> (u32, u32) {
        if sketch.visit_stamp[cell] == stamp {
            (sketch.camera_reads[cell], sketch.nss_reads[cell])
        } else {
            (0, 0)
        }
    }
}

impl GainModel for MvpDomain<'_> {
    type Sketch = MvpSketch;

    fn new_sketch(&self) -> MvpSketch {
        let cells = self.setting.config.grid_cells.pow(2);
        let theta = self.belief.theta();
        MvpSketch {
            cell: self.cell,
            remaining: self.remaining,
            stamp: 1,
            visit_stamp: vec![0; cells],
            camera_reads: vec![0; cells],
            nss_reads: vec![0; cells],
            camera: (0..cells).map(|c| self.camera_value(c, &theta)).collect(),
            nss: (0..cells).map(|c| self.nss_value(c, &theta)).collect(),
        }
    }

    fn reset_sketch(&self, sketch: &mut MvpSketch) {
        sketch.cell = self.cell;
        sketch.remaining = self.remaining;
        sketch.stamp = sketch.stamp.wrapping_add(1);
        if sketch.stamp == 0 {
            sketch.visit_stamp.fill(0);
            sketch.stamp = 1;
        }
    }

    fn sketch_feasible(&self, sketch: &MvpSketch, out: &mut Vec<MvpAction>) {
        self.setting
            .feasible_actions(sketch.cell, sketch.remaining, out);
    }

    fn estimate(&self, sketch: &MvpSketch, action: MvpAction) -> Estimate {
        let Some(next) = self.setting.next_cell(sketch.cell, action) else {
            return Estimate {
                value: 0.0,
                class: MOVE_CLASS,
            };
        };
        let (camera_reads, nss_reads) = Self::reads(sketch.stamp, sketch, next);
        let repeats = self.belief.repeats_informative();
        let (seen_camera, seen_nss) = self.belief.seen(next);
        let worth = |seen: bool, reads: u32| -> f64 {
            if !repeats && (seen || reads > 0) {
                0.0
            } else {
                0.5f64.powi(reads.min(60) as i32)
            }
        };
        let camera = sketch.camera[next] * worth(seen_camera, camera_reads);
        match action {
            MvpAction::Move(_) => Estimate {
                value: camera,
                class: MOVE_CLASS,
            },
            MvpAction::Nss => Estimate {
                value: camera + sketch.nss[next] * worth(seen_nss, nss_reads),
                class: NSS_CLASS,
            },
        }
    }

    fn advance(&self, sketch: &mut MvpSketch, action: MvpAction) {
        let cost = self.setting.cost(action);
        let Some(next) = self.setting.next_cell(sketch.cell, action) else {
            return;
        };
        if cost > sketch.remaining {
            return;
        }
        sketch.cell = next;
        sketch.remaining -= cost;
        if sketch.visit_stamp[next] != sketch.stamp {
            sketch.visit_stamp[next] = sketch.stamp;
            sketch.camera_reads[next] = 0;
            sketch.nss_reads[next] = 0;
        }
        sketch.camera_reads[next] += 1;
        if action == MvpAction::Nss {
            sketch.nss_reads[next] += 1;
        }
    }

    fn budget_left(&self) -> f64 {
        f64::from(self.remaining)
    }
}
