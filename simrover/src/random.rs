//! Seeded random streams and the few distributions the lab needs (rand's `Rng` on ChaCha8).

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::texture::mix64;

/// The independent random streams of one lab, each derived from the lab's seed and a name, so
/// that e.g. turning on faults does not change the rock layout or the sensor noise.
pub(crate) fn stream(seed: u64, name: &str) -> ChaCha8Rng {
    let tag = name.bytes().fold(0xCBF2_9CE4_8422_2325u64, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x100_0000_01B3)
    });
    ChaCha8Rng::seed_from_u64(mix64(seed ^ mix64(tag)))
}

/// A standard normal sample (Box-Muller).
pub(crate) fn gauss<R: Rng + ?Sized>(rng: &mut R) -> f64 {
    let u1: f64 = rng.random::<f64>().max(1e-300);
    let u2: f64 = rng.random::<f64>();
    (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
}

/// An index drawn with probability proportional to `weights` (non-negative, positive sum).
pub(crate) fn categorical<R: Rng + ?Sized>(rng: &mut R, weights: &[f64]) -> usize {
    let total: f64 = weights.iter().sum();
    let mut x = rng.random::<f64>() * total;
    for (i, w) in weights.iter().enumerate() {
        if x < *w {
            return i;
        }
        x -= w;
    }
    weights.iter().rposition(|w| *w > 0.0).unwrap_or(0)
}

/// A uniform value in `[range[0], range[1]]`.
pub(crate) fn uniform<R: Rng + ?Sized>(rng: &mut R, range: [f64; 2]) -> f64 {
    range[0] + (range[1] - range[0]) * rng.random::<f64>()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn streams_are_independent_and_reproducible() {
        let a: u64 = stream(7, "rocks").random();
        assert_eq!(a, stream(7, "rocks").random::<u64>());
        assert_ne!(a, stream(7, "faults").random::<u64>());
        assert_ne!(a, stream(8, "rocks").random::<u64>());
    }

    #[test]
    fn distributions_have_their_moments() {
        let mut rng = stream(1, "test");
        let n = 20_000;
        let xs: Vec<f64> = (0..n).map(|_| gauss(&mut rng)).collect();
        let mean = xs.iter().sum::<f64>() / n as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64;
        assert!(
            mean.abs() < 0.03 && (var - 1.0).abs() < 0.04,
            "{mean} {var}"
        );
        let mut counts = [0usize; 3];
        for _ in 0..n {
            counts[categorical(&mut rng, &[0.2, 0.0, 0.8])] += 1;
        }
        assert_eq!(counts[1], 0);
        assert!(
            (counts[0] as f64 / n as f64 - 0.2).abs() < 0.015,
            "{counts:?}"
        );
    }
}
