//! The MVP study's gain model for informed MCTS.
//!
//! An action's estimate is its exact one-step expected information gain on `W` from the
//! decision's belief: the simulator plays the action with every outcome of its readings (three
//! camera readings for a move; three camera and three spectrometer readings for `Nss`), each
//! weighted by its probability under the belief, and measures the gain over the whole map. So
//! the estimate sees what a reading teaches about the terrain-water correlation through the
//! Dirichlet counts, as Greedy's sampled gains do, without their noise. What it does not see is
//! how the sequence itself changes the belief: the value of a cell is that of the decision's
//! belief, halved for every earlier reading of that cell with that sensor in the sketched
//! sequence (and zero for a repeat when repeated readings tell nothing new).
//!
//! Values are computed when a sketch first asks for them and kept for the decision; a search
//! asks for the cells within reach of its tree and rollouts, a few dozen.

use std::cell::{Cell, RefCell};

use super::domain::{MvpAction, MvpDomain, MvpSim};
use super::world::CLASSES;
use planning::{Estimate, GainModel, InfoDomain};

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
    /// Per cell, the expected gain of a move into it and of a spectrometer reading at it (NaN
    /// until asked).
    moves: Vec<Cell<f64>>,
    readings: Vec<Cell<f64>>,
    scratch: RefCell<Option<MvpSim>>,
}

impl MvpDomain<'_> {
    /// The exact expected gain of reading `cell` from the decision's belief: the camera alone
    /// (a move into it) or the spectrometer and the camera (`nss`).
    fn expected_gain(&self, sim: &mut MvpSim, cell: usize, nss: bool) -> f64 {
        let s = self.setting;
        let joint = self.belief.joint(cell);
        let (seen_camera, seen_nss) = self.belief.seen(cell);
        let repeats = self.belief.repeats_informative();
        let camera_reads = repeats || !seen_camera;
        let nss_reads = nss && (repeats || !seen_nss);
        let cameras: &[Option<usize>] = if camera_reads {
            &[Some(0), Some(1), Some(2)]
        } else {
            &[None]
        };
        let spectrometers: &[Option<usize>] = if nss_reads {
            &[Some(0), Some(1), Some(2)]
        } else {
            &[None]
        };
        let mut value = 0.0;
        for &zc in cameras {
            for &zn in spectrometers {
                let mut p = 0.0;
                for t in 0..CLASSES {
                    for w in 0..CLASSES {
                        let pc = zc.map_or(1.0, |z| s.camera_model[t * CLASSES + z]);
                        let pn = zn.map_or(1.0, |z| s.nss_model[w * CLASSES + z]);
                        p += joint[t * CLASSES + w] * pc * pn;
                    }
                }
                if p <= 1e-12 {
                    continue;
                }
                self.reset(sim);
                self.read(sim, cell, nss, zc, zn);
                value += p * self.gain(sim);
            }
        }
        value.max(0.0)
    }

    fn cached(&self, sketch: &MvpSketch, cell: usize, nss: bool) -> f64 {
        let slot = if nss {
            &sketch.readings[cell]
        } else {
            &sketch.moves[cell]
        };
        if slot.get().is_nan() {
            let mut scratch = sketch.scratch.borrow_mut();
            let sim = scratch.get_or_insert_with(|| self.new_sim());
            slot.set(self.expected_gain(sim, cell, nss));
        }
        slot.get()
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
        MvpSketch {
            cell: self.cell,
            remaining: self.remaining,
            stamp: 1,
            visit_stamp: vec![0; cells],
            camera_reads: vec![0; cells],
            nss_reads: vec![0; cells],
            moves: (0..cells).map(|_| Cell::new(f64::NAN)).collect(),
            readings: (0..cells).map(|_| Cell::new(f64::NAN)).collect(),
            scratch: RefCell::new(None),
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
        match action {
            MvpAction::Move(_) => Estimate {
                value: self.cached(sketch, next, false) * worth(seen_camera, camera_reads),
                class: MOVE_CLASS,
            },
            MvpAction::Nss => Estimate {
                value: self.cached(sketch, next, true) * worth(seen_nss, nss_reads),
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
