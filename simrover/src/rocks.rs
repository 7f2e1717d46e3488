//! Small rocks: their ground-truth description and the generation of an irregular outline with
//! an exact circularity and area.

use hal::FeatureLevels;
use rand::Rng;

use crate::geom::{self, P2};
use crate::kinds::{LocationType, RockKind};

/// Identifies a rock of the lab (its index in [`crate::MarsLab::rocks`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct RockId(pub u32);

/// A rock's physical features (the network's `F1`, `F2`, `F3` before discretisation), in the
/// units perception measures.
pub use hal::RockFeatures;

/// A small rock on the ground: ground truth for evaluation.
#[derive(Debug, Clone, PartialEq)]
pub struct Rock {
    /// Its identifier.
    pub id: RockId,
    /// Its kind (possibly one the network does not model).
    pub kind: RockKind,
    /// The location type under its centroid.
    pub location: LocationType,
    /// Centroid, world frame, metres, on the rock grid (2 cm by default).
    pub centre_m: (f64, f64),
    /// Outline, world frame, counter-clockwise, metres.
    pub outline_m: Vec<(f64, f64)>,
    /// Largest distance from the centroid to the outline, metres.
    pub radius_m: f64,
    /// Physical features.
    pub features: RockFeatures,
    /// Discretised features.
    pub levels: FeatureLevels,
    /// Albedo, RGB in 0..1.
    pub albedo_rgb: [f64; 3],
    /// Height above the ground, metres (sets its shadow).
    pub height_m: f64,
    /// Whether the robot must not drive over it.
    pub valuable: bool,
    /// Surface grain amplitude.
    pub(crate) grain: f64,
    /// Distance from the centroid to the outline at `RADIAL_SAMPLES` evenly spaced world angles.
    pub(crate) radial: Vec<f64>,
}

/// Number of directions in which a rock's radius is tabulated for shading.
pub(crate) const RADIAL_SAMPLES: usize = 32;

impl Rock {
    /// The radius of the outline in the world direction `angle` (interpolated).
    pub(crate) fn radius_towards(&self, angle: f64) -> f64 {
        let n = self.radial.len();
        if n == 0 {
            return self.radius_m;
        }
        let t = angle.rem_euclid(std::f64::consts::TAU) / std::f64::consts::TAU * n as f64;
        let i = (t.floor() as usize) % n;
        let f = t - t.floor();
        let (a, b) = (self.radial[i], self.radial[(i + 1) % n]);
        a + (b - a) * f
    }
}

/// Range of the number of vertices of a rock outline (fewer vertices: more angular facets).
const VERTICES: std::ops::Range<usize> = 9..17;

/// A random star-shaped outline around the origin, as a function of roughness `t` and
/// elongation `e`.
struct ShapeBasis {
    angles: Vec<f64>,
    perturbation: Vec<f64>,
}

impl ShapeBasis {
    fn random<R: Rng + ?Sized>(rng: &mut R, vertices: usize) -> Self {
        let step = std::f64::consts::TAU / vertices as f64;
        let angles: Vec<f64> = (0..vertices)
            .map(|i| (i as f64 + rng.random_range(-0.35..0.35)) * step)
            .collect();
        let harmonics: Vec<(f64, f64)> = (2..7)
            .map(|k| {
                (
                    rng.random::<f64>() / f64::from(k),
                    rng.random::<f64>() * std::f64::consts::TAU,
                )
            })
            .collect();
        let perturbation = angles
            .iter()
            .map(|&phi| {
                let smooth: f64 = harmonics
                    .iter()
                    .zip(2..)
                    .map(|(&(a, psi), k)| a * (f64::from(k) * phi + psi).cos())
                    .sum();
                smooth + 0.25 * rng.random_range(-1.0..1.0)
            })
            .collect();
        Self {
            angles,
            perturbation,
        }
    }

    fn outline(&self, roughness: f64, elongation: f64) -> Vec<P2> {
        self.angles
            .iter()
            .zip(&self.perturbation)
            .map(|(&phi, &p)| {
                let r = (1.0 + 0.35 * roughness * p).max(0.25);
                (r * phi.cos() * elongation, r * phi.sin())
            })
            .collect()
    }
}

/// Bisection for `f(x) = target` on `[lo, hi]` where `f` decreases.
fn solve_decreasing(f: impl Fn(f64) -> f64, target: f64, mut lo: f64, mut hi: f64) -> f64 {
    for _ in 0..50 {
        let mid = 0.5 * (lo + hi);
        if f(mid) > target {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// An irregular outline with circularity `circularity` (to 1e-6, when in 0.3..0.97) and area
/// `area_m2`, centred on its centroid at the origin, turned by a random angle.
pub(crate) fn outline<R: Rng + ?Sized>(rng: &mut R, circularity: f64, area_m2: f64) -> Vec<P2> {
    let mut vertices = rng.random_range(VERTICES);
    let mut basis = ShapeBasis::random(rng, vertices);
    // Few vertices cannot make a round outline: add vertices until the smoothest shape is round
    // enough.
    while geom::circularity(&basis.outline(0.0, 1.0)) < circularity && vertices < 64 {
        vertices += 3;
        basis = ShapeBasis::random(rng, vertices);
    }
    let mut roughness = rng.random_range(0.3..1.0);
    let at = |t: f64, e: f64| geom::circularity(&basis.outline(t, e));
    if at(roughness, 1.0) < circularity {
        // Too rough to be that round even unstretched: smooth it.
        roughness = solve_decreasing(|t| at(t, 1.0), circularity, 0.0, roughness);
    }
    let elongation = if at(roughness, 1.0) <= circularity {
        1.0
    } else {
        solve_decreasing(|e| at(roughness, e), circularity, 1.0, 8.0)
    };
    let raw = basis.outline(roughness, elongation);
    let c = geom::centroid(&raw);
    let scale = (area_m2 / geom::signed_area(&raw).abs().max(1e-18)).sqrt();
    let (s, co) = rng.random_range(0.0..std::f64::consts::TAU).sin_cos();
    raw.iter()
        .map(|&(x, y)| {
            let (x, y) = ((x - c.0) * scale, (y - c.1) * scale);
            (co * x - s * y, s * x + co * y)
        })
        .collect()
}

/// Distances from `centre` to the outline along `RADIAL_SAMPLES` evenly spaced directions.
pub(crate) fn radial_profile(outline: &[P2], centre: P2) -> Vec<f64> {
    let n = outline.len();
    (0..RADIAL_SAMPLES)
        .map(|k| {
            let phi = k as f64 / RADIAL_SAMPLES as f64 * std::f64::consts::TAU;
            let (dx, dy) = (phi.cos(), phi.sin());
            let mut best: f64 = 0.0;
            for i in 0..n {
                let (a, b) = (outline[i], outline[(i + 1) % n]);
                let (ax, ay) = (a.0 - centre.0, a.1 - centre.1);
                let (ex, ey) = (b.0 - a.0, b.1 - a.1);
                let denom = dx * ey - dy * ex;
                if denom.abs() < 1e-15 {
                    continue;
                }
                // Ray t * d meets segment a + s * e.
                let t = (ax * ey - ay * ex) / denom;
                let s = (ax * dy - ay * dx) / denom;
                if t > 0.0 && (0.0..=1.0).contains(&s) {
                    best = best.max(t);
                }
            }
            best
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::random::stream;

    #[test]
    fn outlines_hit_their_circularity_and_area() {
        let mut rng = stream(3, "outline");
        for &(c, a) in &[
            (0.58, 1.5e-4),
            (0.70, 4.0e-4),
            (0.80, 6.0e-4),
            (0.95, 1.5e-3),
        ] {
            for _ in 0..20 {
                let poly = outline(&mut rng, c, a);
                assert!((geom::circularity(&poly) - c).abs() < 1e-6, "{c}");
                assert!((geom::signed_area(&poly) - a).abs() < 1e-12, "{a}");
                let centre = geom::centroid(&poly);
                assert!(centre.0.abs() < 1e-12 && centre.1.abs() < 1e-12);
                let radial = radial_profile(&poly, centre);
                assert!(radial.iter().all(|&r| r > 0.0));
            }
        }
    }
}
