//! Pieces shared by the belief maps of every study: Shannon entropy, normalisation of log-beliefs,
//! the recognition score against ground truth, and the Gaussian spatial kernel of the paper's Sec. VI-B that lets one observation inform the
//! neighbours of the cell it was made in.

use serde::{Deserialize, Serialize};

/// Shannon entropy in nats; zero-probability states contribute nothing.
pub fn entropy(p: &[f64]) -> f64 {
    p.iter().filter(|&&x| x > 0.0).map(|&x| -x * x.ln()).sum()
}

/// Writes `exp(logits) / sum(exp(logits))` into `out`, stably.
pub fn softmax_into(logits: &[f64], out: &mut [f64]) {
    let max = logits.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let mut sum = 0.0;
    for (o, l) in out.iter_mut().zip(logits) {
        *o = (l - max).exp();
        sum += *o;
    }
    out.iter_mut().for_each(|o| *o /= sum);
}

/// The recognition score of a belief map: the mean belief in each cell's true class, over the
/// cells whose class is known. Each item is a cell's distribution and its true class (`None`
/// leaves the cell out); a class the distribution does not hold has belief 0. With no known
/// cell the score is 0.
pub fn recognition<'a>(cells: impl IntoIterator<Item = (&'a [f64], Option<usize>)>) -> f64 {
    let (mut total, mut known) = (0.0, 0usize);
    for (p, truth) in cells {
        if let Some(t) = truth {
            total += p.get(t).copied().unwrap_or(0.0);
            known += 1;
        }
    }
    if known == 0 {
        0.0
    } else {
        total / known as f64
    }
}

/// Settings of the spatial kernel, in location cells.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct KernelConfig {
    /// Standard deviation of the Gaussian weight, in cells.
    pub sigma_cells: f64,
    /// Cells farther than this (centre to centre) receive nothing.
    pub cutoff_cells: f64,
}

impl Default for KernelConfig {
    fn default() -> Self {
        Self {
            sigma_cells: 1.0,
            cutoff_cells: 2.0,
        }
    }
}

/// Why a kernel cannot be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("spatial kernel needs sigma_cells > 0 and cutoff_cells in 0..=256, both finite (got sigma {sigma}, cutoff {cutoff})")]
pub struct KernelError {
    /// The sigma given.
    pub sigma: f64,
    /// The cutoff given.
    pub cutoff: f64,
}

/// The weights with which an observation made in one cell reaches the cells around it.
///
/// A cell at offset `d` (in cells, centre to centre) receives weight `exp(-|d|^2 / (2 sigma^2))`
/// if `|d| <= cutoff`, and nothing otherwise; the cell itself has weight 1. A weight `w` applies a
/// likelihood message `m` as `m^w` (a tempered likelihood), so log-beliefs add `w * log m`; see
/// `docs/decisions/0002-spatial-kernel.md`.
#[derive(Debug, Clone, PartialEq)]
pub struct SpatialKernel {
    offsets: Vec<(i32, i32, f64)>,
}

impl SpatialKernel {
    /// Builds the kernel of a configuration.
    pub fn new(config: KernelConfig) -> Result<Self, KernelError> {
        let KernelConfig {
            sigma_cells: sigma,
            cutoff_cells: cutoff,
        } = config;
        // A cutoff of 256 cells already reaches 2e5 cells per reading; beyond it the kernel is
        // a request for unbounded work, not a setting.
        if !(sigma.is_finite()
            && sigma > 0.0
            && cutoff.is_finite()
            && (0.0..=256.0).contains(&cutoff))
        {
            return Err(KernelError { sigma, cutoff });
        }
        let reach = cutoff.floor() as i32;
        let mut offsets = Vec::new();
        for dy in -reach..=reach {
            for dx in -reach..=reach {
                let d2 = f64::from(dx * dx + dy * dy);
                if d2 <= cutoff * cutoff {
                    offsets.push((dx, dy, (-d2 / (2.0 * sigma * sigma)).exp()));
                }
            }
        }
        Ok(Self { offsets })
    }

    /// The kernel's `(dx, dy, weight)` triples, the centre included.
    pub fn offsets(&self) -> &[(i32, i32, f64)] {
        &self.offsets
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn recognition_is_the_mean_belief_in_the_truth_over_the_known_cells() {
        let cells: [&[f64]; 4] = [&[0.7, 0.2, 0.1], &[0.1, 0.1, 0.8], &[0.5, 0.5, 0.0], &[1.0]];
        let truth = [Some(0), Some(1), None, Some(2)];
        // (0.7 + 0.1 + 0) / 3: the unknown cell is left out, a class the cell's distribution
        // does not hold has belief 0.
        let score = recognition(cells.iter().copied().zip(truth));
        assert!((score - 0.8 / 3.0).abs() < 1e-15, "{score}");
        assert_eq!(recognition(cells.iter().copied().zip([None; 4])), 0.0);
        assert_eq!(recognition(std::iter::empty()), 0.0);
    }

    #[test]
    fn entropy_of_uniform_and_certain() {
        assert!((entropy(&[1.0 / 3.0; 3]) - 3f64.ln()).abs() < 1e-15);
        assert_eq!(entropy(&[1.0, 0.0, 0.0]), 0.0);
    }

    #[test]
    fn softmax_is_stable_for_large_logits() {
        let mut out = [0.0; 3];
        softmax_into(&[1000.0, 1000.0 + 2f64.ln(), 1000.0], &mut out);
        assert!((out[1] - 0.5).abs() < 1e-12 && (out[0] - 0.25).abs() < 1e-12);
    }

    #[test]
    fn kernel_weights_follow_the_gaussian_and_the_cutoff() {
        let k = SpatialKernel::new(KernelConfig {
            sigma_cells: 1.0,
            cutoff_cells: 2.0,
        })
        .unwrap();
        // |d| <= 2: the centre, 4 at 1, 4 at sqrt 2, 4 at 2.
        assert_eq!(k.offsets().len(), 13);
        let w = |dx, dy| {
            k.offsets()
                .iter()
                .find(|o| o.0 == dx && o.1 == dy)
                .map(|o| o.2)
        };
        assert_eq!(w(0, 0), Some(1.0));
        assert!((w(1, 1).unwrap() - (-1.0f64).exp()).abs() < 1e-15);
        assert!((w(0, -2).unwrap() - (-2.0f64).exp()).abs() < 1e-15);
        assert_eq!(w(2, 1), None);
        assert!(SpatialKernel::new(KernelConfig {
            sigma_cells: 0.0,
            cutoff_cells: 1.0
        })
        .is_err());
    }
}
