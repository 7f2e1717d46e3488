//! Procedural noise: hash-based value noise (seeded), fractal sums, and the tileable textures the
//! renderer precomputes once (ground grain, rock grain, powder grains).

/// SplitMix64 finaliser: a well-mixed 64-bit hash.
pub(crate) fn mix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// A uniform value in [0, 1) for an integer lattice point.
fn lattice(ix: i64, iy: i64, seed: u64) -> f64 {
    let h = mix64(seed ^ mix64((ix as u64).wrapping_mul(0x1F1F_1F1F) ^ (iy as u64) << 32));
    (h >> 11) as f64 / (1u64 << 53) as f64
}

fn smooth(t: f64) -> f64 {
    t * t * (3.0 - 2.0 * t)
}

/// Value noise in [0, 1) with unit lattice spacing; `period` (cells) makes it tile.
fn value_noise(x: f64, y: f64, seed: u64, period: Option<i64>) -> f64 {
    let (fx, fy) = (x.floor(), y.floor());
    let (tx, ty) = (smooth(x - fx), smooth(y - fy));
    let (ix, iy) = (fx as i64, fy as i64);
    let wrap = |i: i64| match period {
        Some(p) => i.rem_euclid(p),
        None => i,
    };
    let (x0, x1, y0, y1) = (wrap(ix), wrap(ix + 1), wrap(iy), wrap(iy + 1));
    let a = lattice(x0, y0, seed);
    let b = lattice(x1, y0, seed);
    let c = lattice(x0, y1, seed);
    let d = lattice(x1, y1, seed);
    let top = a + (b - a) * tx;
    let bottom = c + (d - c) * tx;
    top + (bottom - top) * ty
}

/// Fractal value noise in [0, 1): `octaves` layers, each at twice the frequency and half the
/// amplitude of the last, the first with lattice spacing `scale`.
pub(crate) fn fbm(x: f64, y: f64, scale: f64, octaves: u32, seed: u64) -> f64 {
    let (mut sum, mut amp, mut norm, mut freq) = (0.0, 1.0, 0.0, 1.0 / scale);
    for k in 0..octaves {
        sum += amp * value_noise(x * freq, y * freq, seed.wrapping_add(u64::from(k)), None);
        norm += amp;
        amp *= 0.5;
        freq *= 2.0;
    }
    sum / norm
}

/// A smooth scalar field over the arena, sampled on a coarse lattice and interpolated
/// bilinearly: low-frequency noise (region warp, floor shading) costs a few thousand noise
/// evaluations instead of one per 2 cm cell.
pub(crate) struct CoarseField {
    inv_step: f64,
    cols: usize,
    rows: usize,
    values: Vec<f64>,
}

impl CoarseField {
    pub(crate) fn new(
        width_m: f64,
        height_m: f64,
        step_m: f64,
        f: impl Fn(f64, f64) -> f64,
    ) -> Self {
        let cols = (width_m / step_m).ceil() as usize + 2;
        let rows = (height_m / step_m).ceil() as usize + 2;
        let mut values = Vec::with_capacity(cols * rows);
        for j in 0..rows {
            for i in 0..cols {
                values.push(f(i as f64 * step_m, j as f64 * step_m));
            }
        }
        Self {
            inv_step: 1.0 / step_m,
            cols,
            rows,
            values,
        }
    }

    pub(crate) fn at(&self, x: f64, y: f64) -> f64 {
        let fx = (x * self.inv_step).clamp(0.0, (self.cols - 2) as f64);
        let fy = (y * self.inv_step).clamp(0.0, (self.rows - 2) as f64);
        let (i, j) = (fx as usize, fy as usize);
        let (tx, ty) = (fx - i as f64, fy - j as f64);
        let v = |i: usize, j: usize| self.values.get(j * self.cols + i).copied().unwrap_or(0.0);
        let top = v(i, j) + (v(i + 1, j) - v(i, j)) * tx;
        let bottom = v(i, j + 1) + (v(i + 1, j + 1) - v(i, j + 1)) * tx;
        top + (bottom - top) * ty
    }
}

/// A square tileable texture of `size x size` texels with values around 0 (roughly in -1..1).
#[derive(Debug, Clone)]
pub(crate) struct Tile {
    size: usize,
    texels: Vec<f32>,
}

impl Tile {
    /// Fractal noise with `cells` lattice cells across the first octave (must divide `size`, a
    /// power of two),
    /// plus `speckle` fraction of texels set to +-1 (grains), from `seed`.
    pub(crate) fn noise(size: usize, cells: i64, octaves: u32, speckle: f64, seed: u64) -> Self {
        let mut texels = Vec::with_capacity(size * size);
        for j in 0..size {
            for i in 0..size {
                let (mut sum, mut amp, mut norm) = (0.0, 1.0, 0.0);
                let mut period = cells;
                for k in 0..octaves {
                    let f = period as f64 / size as f64;
                    let s = seed.wrapping_add(u64::from(k) * 7919);
                    sum += amp * value_noise(i as f64 * f, j as f64 * f, s, Some(period));
                    norm += amp;
                    amp *= 0.5;
                    period *= 2;
                }
                let mut v = 2.0 * (sum / norm) - 1.0;
                let h = lattice(i as i64, j as i64, seed ^ 0x5EED);
                if h < speckle / 2.0 {
                    v = -1.0;
                } else if h < speckle {
                    v = 1.0;
                }
                texels.push(v as f32);
            }
        }
        Self { size, texels }
    }

    /// Uniform values in [0, 1) per texel (for thresholding powder grains); `size` a power of two.
    pub(crate) fn uniform(size: usize, seed: u64) -> Self {
        let texels = (0..size * size)
            .map(|k| lattice((k % size) as i64, (k / size) as i64, seed) as f32)
            .collect();
        Self { size, texels }
    }

    /// The texel at integer coordinates, wrapped (sizes are powers of two).
    #[inline]
    pub(crate) fn at(&self, i: i64, j: i64) -> f32 {
        let mask = self.size as i64 - 1;
        let idx = ((j & mask) * self.size as i64 + (i & mask)) as usize;
        self.texels.get(idx).copied().unwrap_or(0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn noise_is_deterministic_bounded_and_tiles() {
        let a = fbm(1.3, 2.7, 0.5, 3, 42);
        assert_eq!(a, fbm(1.3, 2.7, 0.5, 3, 42));
        assert_ne!(a, fbm(1.3, 2.7, 0.5, 3, 43));
        assert!((0.0..1.0).contains(&a));
        let tile = Tile::noise(64, 8, 3, 0.02, 7);
        assert_eq!(tile.at(3, 5), tile.at(3 + 64, 5 - 128));
        assert_eq!(tile.at(-1, 0), tile.at(63, 0));
        let field = CoarseField::new(2.0, 1.0, 0.1, |x, y| 3.0 * x - y);
        assert!((field.at(0.55, 0.33) - (1.65 - 0.33)).abs() < 1e-12);
        let mean: f64 = (0..64 * 64)
            .map(|k| f64::from(tile.at(k % 64, k / 64)))
            .sum::<f64>()
            / 4096.0;
        assert!(mean.abs() < 0.2, "{mean}");
        // Tiling is seamless: neighbours across the seam differ as little as inside.
        let seam: f64 = (0..64)
            .map(|j| f64::from((tile.at(63, j) - tile.at(64, j)).abs()))
            .sum::<f64>();
        let inner: f64 = (0..64)
            .map(|j| f64::from((tile.at(31, j) - tile.at(32, j)).abs()))
            .sum::<f64>();
        assert!(seam < 3.0 * inner + 1.0, "{seam} vs {inner}");
    }
}
