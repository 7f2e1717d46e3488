//! Adaptive normalisation and the per-superpixel descriptors compared with bare ground.
//!
//! Lighting is removed first: the log-brightness of the superpixels is fitted with a smooth
//! surface that ignores outliers (rocks and shadows are a minority and get no weight), and each
//! pixel is divided by it. Bare ground then has a normalised intensity near 1 anywhere in any
//! frame, whatever the sun, the lamp's fall-off or the exposure; shadows stay darker, because
//! they are outliers of the fit. The descriptors are computed on the normalised image.

use opencv::core::{Mat, Size, BORDER_DEFAULT};
use opencv::imgproc;
use opencv::prelude::*;

use crate::config::ClassifyConfig;
use crate::error::{CvContext as _, PerceptionError};
use crate::superpixel::Superpixels;

/// Bins of the relative-intensity histogram.
pub const BINS: usize = 16;

/// What one superpixel looks like after normalisation.
#[derive(Debug, Clone, PartialEq)]
pub struct SpStats {
    /// Pixels.
    pub count: u32,
    /// Centroid, working-image pixels (pixel centres at integers).
    pub centroid: (f32, f32),
    /// Mean normalised intensity, the Rec. 601 luma over the illumination (bare ground near 1).
    pub intensity: f32,
    /// Fine-grain intensity variation: the root mean square of the normalised intensity minus
    /// its 5x5 mean, less the camera's noise, over the superpixel's mean (sand is grainy, rock
    /// smoother; a shadow scales both terms alike and keeps it).
    pub texture: f32,
    /// Fraction of pixels on a Canny edge.
    pub edges: f32,
    /// CIE Lab of the superpixel's mean normalised colour (OpenCV's 8-bit scaling: L 0..255,
    /// a and b offset by 128).
    pub lab: [f32; 3],
    /// Mean red and green chromaticity (independent of the illumination).
    pub chroma: [f32; 2],
    /// Normalised histogram of the intensity relative to the superpixel's mean, over
    /// `[0.7, 1.3)`: the shape of its texture.
    pub hist: [f32; BINS],
}

/// The descriptors of every superpixel and which superpixels touch.
#[derive(Debug, Clone)]
pub struct Descriptors {
    /// One entry per superpixel label.
    pub stats: Vec<SpStats>,
    /// For each superpixel, its neighbours and the length of the shared boundary, pixels.
    pub adjacency: Vec<Vec<(u32, u32)>>,
    /// Per superpixel, the factor that normalises its luma (`1 / illumination` at its
    /// centroid; the illumination is smooth, so one factor serves all its pixels).
    pub gain: Vec<f32>,
}

/// Rec. 601 luma of a BGR pixel.
pub fn luma(bgr: &[u8]) -> f32 {
    0.114 * f32::from(bgr[0]) + 0.587 * f32::from(bgr[1]) + 0.299 * f32::from(bgr[2])
}

/// Computes the descriptors of the superpixels of a BGR working image.
pub fn describe(
    bgr: &[u8],
    sp: &Superpixels,
    config: &ClassifyConfig,
    downscale: u32,
) -> Result<Descriptors, PerceptionError> {
    let (w, h) = (sp.width, sp.height);
    let k = sp.count;
    let Pass1 {
        grey,
        count,
        centroid,
        mean_grey,
    } = first_pass(bgr, sp);
    let gain = superpixel_gain(&mean_grey, &centroid, w, h, config, downscale);

    // The normalised intensity, and its 8-bit copy for Canny (bare ground at 128; float to
    // integer casts saturate).
    let mut norm = vec![0f32; w * h];
    let mut norm_grey = vec![0u8; w * h];
    for ((n, ng), (&g, &l)) in norm
        .iter_mut()
        .zip(norm_grey.iter_mut())
        .zip(grey.iter().zip(&sp.labels))
    {
        *n = g * gain[l as usize];
        *ng = (*n * 128.0 + 0.5) as u8;
    }
    let edges = canny(&norm_grey, w, h, config)?;
    let local = box5(&norm, w, h)?;

    // Pass 2: the sums, the relative-intensity histogram (the superpixel's mean normalised
    // intensity is its mean luma times its gain) and the adjacency (boundary pixels counted
    // once per pair, under the lower label, in runs along rows).
    let hist_scale: Vec<f32> = (0..k)
        .map(|l| {
            let m = mean_grey[l] * gain[l];
            if m > 1e-6 {
                BINS as f32 / (m * HIST_WIDTH)
            } else {
                0.0
            }
        })
        .collect();
    let hist_offset = HIST_LOW / HIST_WIDTH * BINS as f32;
    let top = (BINS - 1) as f32;
    let mut acc = vec![Accum::default(); k];
    let mut half: Vec<Vec<(u32, u32)>> = vec![Vec::new(); k];
    for y in 0..h {
        let row = y * w;
        let labels = &sp.labels[row..row + w];
        let below = if y + 1 < h {
            &sp.labels[row + w..row + 2 * w]
        } else {
            labels
        };
        let (nrow, lrow, erow) = (
            &norm[row..row + w],
            &local[row..row + w],
            &edges[row..row + w],
        );
        let px = &bgr[row * 3..(row + w) * 3];
        let mut run: Option<(u32, u32, u32)> = None;
        for (x, p) in px.chunks_exact(3).enumerate() {
            let l = labels[x];
            let li = l as usize;
            let a = &mut acc[li];
            let n = nrow[x];
            let fine = n - lrow[x];
            a.v[0] += n;
            a.v[1] += fine * fine;
            a.v[2] += f32::from(u8::from(erow[x] != 0));
            a.v[3] += f32::from(p[0]);
            a.v[4] += f32::from(p[1]);
            a.v[5] += f32::from(p[2]);
            let bin = (n * hist_scale[li] - hist_offset).clamp(0.0, top);
            a.hist[bin as usize] += 1;
            if x + 1 < w && labels[x + 1] != l {
                touch(&mut half, l, labels[x + 1], 1);
            }
            let b = below[x];
            let pair = (b != l).then(|| (l.min(b), l.max(b)));
            run = match (run, pair) {
                (Some((p, q, len)), Some((r, s))) if (p, q) == (r, s) => Some((p, q, len + 1)),
                (previous, next) => {
                    if let Some((p, q, len)) = previous {
                        touch(&mut half, p, q, len);
                    }
                    next.map(|(r, s)| (r, s, 1))
                }
            };
        }
        if let Some((p, q, len)) = run {
            touch(&mut half, p, q, len);
        }
    }
    let adjacency = symmetric(half);
    // White sensor noise of standard deviation s adds 0.96 s^2 (the variance gain of x minus its
    // 5x5 mean) to the fine-grain variance, times the gain squared in normalised units.
    let noise2 = (0.96 * config.sensor_noise_std * config.sensor_noise_std) as f32;
    let stats = (0..k)
        .map(|l| acc[l].finish(count[l], centroid[l], noise2 * gain[l] * gain[l], gain[l]))
        .collect();
    Ok(Descriptors {
        stats,
        adjacency,
        gain,
    })
}

/// What the first pass over a working image finds: its luma, and per superpixel the pixel
/// count, the centroid and the mean luma.
struct Pass1 {
    grey: Vec<f32>,
    count: Vec<u32>,
    centroid: Vec<(f32, f32)>,
    mean_grey: Vec<f32>,
}

/// Pass 1: luma, and the mean luma and centroid of each superpixel.
fn first_pass(bgr: &[u8], sp: &Superpixels) -> Pass1 {
    let (w, h) = (sp.width, sp.height);
    let k = sp.count;
    let mut grey = vec![0f32; w * h];
    let mut first = vec![[0.0f32; 4]; k];
    for y in 0..h {
        let row = y * w;
        let labels = &sp.labels[row..row + w];
        let px = &bgr[row * 3..(row + w) * 3];
        let out = &mut grey[row..row + w];
        let fy = y as f32;
        for (x, ((&l, p), g)) in labels.iter().zip(px.chunks_exact(3)).zip(out).enumerate() {
            *g = luma(p);
            let a = &mut first[l as usize];
            a[0] += 1.0;
            a[1] += *g;
            a[2] += x as f32;
            a[3] += fy;
        }
    }
    let count: Vec<u32> = first.iter().map(|a| a[0] as u32).collect();
    let centroid: Vec<(f32, f32)> = first
        .iter()
        .map(|a| (a[2] / a[0].max(1.0), a[3] / a[0].max(1.0)))
        .collect();
    let mean_grey: Vec<f32> = first.iter().map(|a| a[1] / a[0].max(1.0)).collect();
    Pass1 {
        grey,
        count,
        centroid,
        mean_grey,
    }
}

/// The adjacency lists of both ends of every pair, from the pairs counted under their lower
/// label.
fn symmetric(half: Vec<Vec<(u32, u32)>>) -> Vec<Vec<(u32, u32)>> {
    let mut adjacency: Vec<Vec<(u32, u32)>> = half.clone();
    for (a, list) in half.iter().enumerate() {
        for &(b, len) in list {
            adjacency[b as usize].push((a as u32, len));
        }
    }
    adjacency
}

/// The relative-intensity histogram spans `[HIST_LOW, HIST_LOW + HIST_WIDTH)` of the mean.
const HIST_LOW: f32 = 0.7;
const HIST_WIDTH: f32 = 0.6;

/// Per-superpixel sums: normalised intensity, its fine-grain square, edge pixels, raw B, G, R;
/// and the histogram counts.
#[derive(Debug, Clone, Default)]
struct Accum {
    v: [f32; 6],
    hist: [u32; BINS],
}

impl Accum {
    fn finish(&self, count: u32, centroid: (f32, f32), noise2: f32, gain: f32) -> SpStats {
        let n = count.max(1) as f32;
        let v = &self.v;
        let mean = v[0] / n;
        let fine2 = (v[1] / n - noise2).max(0.0);
        let texture = if mean > 1e-6 {
            fine2.sqrt() / mean
        } else {
            0.0
        };
        let total = v[3] + v[4] + v[5];
        let chroma = if total > 0.0 {
            [v[5] / total, v[4] / total]
        } else {
            [1.0 / 3.0, 1.0 / 3.0]
        };
        let scale = gain * 128.0 / n;
        let lab = lab8([v[3] * scale, v[4] * scale, v[5] * scale]);
        let mut hist = [0.0f32; BINS];
        for (h, &c) in hist.iter_mut().zip(&self.hist) {
            *h = c as f32 / n;
        }
        SpStats {
            count,
            centroid,
            intensity: mean,
            texture,
            edges: v[2] / n,
            lab,
            chroma,
            hist,
        }
    }
}

/// CIE Lab (D65) of an 8-bit sRGB colour given as BGR, in OpenCV's 8-bit scaling.
pub fn lab8(bgr: [f32; 3]) -> [f32; 3] {
    fn linear(c: f32) -> f32 {
        let c = (c / 255.0).clamp(0.0, 1.0);
        if c <= 0.04045 {
            c / 12.92
        } else {
            ((c + 0.055) / 1.055).powf(2.4)
        }
    }
    fn f(t: f32) -> f32 {
        if t > 0.008856 {
            t.cbrt()
        } else {
            7.787 * t + 16.0 / 116.0
        }
    }
    let (b, g, r) = (linear(bgr[0]), linear(bgr[1]), linear(bgr[2]));
    let x = (0.412453 * r + 0.357580 * g + 0.180423 * b) / 0.950456;
    let y = 0.212671 * r + 0.715160 * g + 0.072169 * b;
    let z = (0.019334 * r + 0.119193 * g + 0.950227 * b) / 1.088754;
    let (fx, fy, fz) = (f(x), f(y), f(z));
    let l = if y > 0.008856 {
        116.0 * fy - 16.0
    } else {
        903.3 * y
    };
    [
        l * 255.0 / 100.0,
        500.0 * (fx - fy) + 128.0,
        200.0 * (fy - fz) + 128.0,
    ]
}

/// The 5x5 box mean of a float image (borders replicated).
fn box5(image: &[f32], w: usize, h: usize) -> Result<Vec<f32>, PerceptionError> {
    let src = Mat::new_rows_cols_with_data::<f32>(h as i32, w as i32, image).cv("box filter")?;
    let mut out = Mat::default();
    imgproc::blur(
        &src,
        &mut out,
        Size::new(5, 5),
        opencv::core::Point::new(-1, -1),
        opencv::core::BORDER_REPLICATE,
    )
    .cv("box filter")?;
    Ok(out.data_typed::<f32>().cv("box filter")?.to_vec())
}

/// Adds `len` boundary pixels between superpixels `a` and `b`, under the lower of the two.
fn touch(half: &mut [Vec<(u32, u32)>], a: u32, b: u32, len: u32) {
    let (lo, hi) = (a.min(b), a.max(b));
    let list = &mut half[lo as usize];
    match list.iter_mut().rev().find(|(n, _)| *n == hi) {
        Some(entry) => entry.1 += len,
        None => list.push((hi, len)),
    }
}

/// The gain `1 / illumination` of each superpixel.
///
/// The log-brightness of the superpixels is fitted with a quadratic surface by iteratively
/// re-weighted least squares (Tukey's biweight, so rocks and shadows get no weight), which
/// follows gradients and vignetting without the bias a windowed median has near the borders;
/// the median residual of each cell of a coarse grid (over its 3x3 neighbourhood) then adds
/// what a quadratic cannot follow, such as a lamp's spot.
fn superpixel_gain(
    mean_grey: &[f32],
    centroid: &[(f32, f32)],
    w: usize,
    h: usize,
    config: &ClassifyConfig,
    downscale: u32,
) -> Vec<f32> {
    let (sx, sy) = (2.0 / w as f64, 2.0 / h as f64);
    let points: Vec<(f64, f64, f64)> = mean_grey
        .iter()
        .zip(centroid)
        .map(|(&m, &(cx, cy))| {
            (
                f64::from(cx) * sx - 1.0,
                f64::from(cy) * sy - 1.0,
                f64::from(m.max(1.0)).ln(),
            )
        })
        .collect();
    let surface = robust_quadratic(&points);
    let cell = (config.illumination_cell_px as f32 / downscale.max(1) as f32).max(4.0);
    let gx = ((w as f32 / cell).round() as usize).max(1);
    let gy = ((h as f32 / cell).round() as usize).max(1);
    let (cw, ch) = (w as f32 / gx as f32, h as f32 / gy as f32);
    let mut members: Vec<Vec<f32>> = vec![Vec::new(); gx * gy];
    for (&(cx, cy), &(x, y, v)) in centroid.iter().zip(&points) {
        let i = ((cx / cw) as usize).min(gx - 1);
        let j = ((cy / ch) as usize).min(gy - 1);
        members[j * gx + i].push((v - surface.at(x, y)) as f32);
    }
    let mut residual = vec![0f32; gx * gy];
    let mut window: Vec<f32> = Vec::new();
    for j in 0..gy {
        for i in 0..gx {
            window.clear();
            for jj in j.saturating_sub(1)..=(j + 1).min(gy - 1) {
                for ii in i.saturating_sub(1)..=(i + 1).min(gx - 1) {
                    window.extend_from_slice(&members[jj * gx + ii]);
                }
            }
            residual[j * gx + i] = median(&mut window).unwrap_or(0.0);
        }
    }
    centroid
        .iter()
        .zip(&points)
        .map(|(&(cx, cy), &(x, y, _))| {
            let r = bilinear(&residual, gx, gy, cx / cw - 0.5, cy / ch - 0.5);
            (-(surface.at(x, y) + f64::from(r))).exp() as f32
        })
        .collect()
}

/// Bilinear interpolation in a row-major grid at fractional cell coordinates (clamped).
fn bilinear(grid: &[f32], gx: usize, gy: usize, x: f32, y: f32) -> f32 {
    let x = x.clamp(0.0, (gx - 1) as f32);
    let y = y.clamp(0.0, (gy - 1) as f32);
    let (x0, y0) = (x.floor() as usize, y.floor() as usize);
    let (x1, y1) = ((x0 + 1).min(gx - 1), (y0 + 1).min(gy - 1));
    let (tx, ty) = (x - x0 as f32, y - y0 as f32);
    let top = grid[y0 * gx + x0] * (1.0 - tx) + grid[y0 * gx + x1] * tx;
    let bottom = grid[y1 * gx + x0] * (1.0 - tx) + grid[y1 * gx + x1] * tx;
    top * (1.0 - ty) + bottom * ty
}

/// `c0 + c1 x + c2 y + c3 x^2 + c4 x y + c5 y^2`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Quadratic([f64; 6]);

impl Quadratic {
    fn at(&self, x: f64, y: f64) -> f64 {
        let c = &self.0;
        c[0] + c[1] * x + c[2] * y + c[3] * x * x + c[4] * x * y + c[5] * y * y
    }
}

fn terms(x: f64, y: f64) -> [f64; 6] {
    [1.0, x, y, x * x, x * y, y * y]
}

/// A quadratic surface through `(x, y, value)` points, robust to a minority of outliers.
fn robust_quadratic(points: &[(f64, f64, f64)]) -> Quadratic {
    let mut values: Vec<f32> = points.iter().map(|p| p.2 as f32).collect();
    let level = f64::from(median(&mut values).unwrap_or(0.0));
    let mut fit = Quadratic([level, 0.0, 0.0, 0.0, 0.0, 0.0]);
    if points.len() < 12 {
        return fit;
    }
    let mut residuals: Vec<f32> = Vec::with_capacity(points.len());
    for _ in 0..6 {
        residuals.clear();
        residuals.extend(
            points
                .iter()
                .map(|&(x, y, v)| (v - fit.at(x, y)).abs() as f32),
        );
        let scale = (1.4826 * f64::from(median(&mut residuals).unwrap_or(0.0))).max(0.01);
        let cutoff = 4.685 * scale;
        let mut ata = [[0.0f64; 6]; 6];
        let mut atb = [0.0f64; 6];
        for &(x, y, v) in points {
            let r = (v - fit.at(x, y)) / cutoff;
            if r.abs() >= 1.0 {
                continue;
            }
            let weight = (1.0 - r * r) * (1.0 - r * r);
            let t = terms(x, y);
            for a in 0..6 {
                atb[a] += weight * t[a] * v;
                for b in 0..6 {
                    ata[a][b] += weight * t[a] * t[b];
                }
            }
        }
        match solve6(ata, atb) {
            Some(c) => fit = Quadratic(c),
            None => break,
        }
    }
    fit
}

/// Solves the 6x6 normal equations (nalgebra's LU with partial pivoting); `None` when singular.
fn solve6(a: [[f64; 6]; 6], b: [f64; 6]) -> Option<[f64; 6]> {
    let m = nalgebra::Matrix6::from_fn(|r, c| a[r][c]);
    let x = m.lu().solve(&nalgebra::Vector6::from(b))?;
    x.iter()
        .all(|v| v.is_finite())
        .then(|| std::array::from_fn(|i| x[i]))
}

/// The median of a slice (reordered in place); `None` when empty.
pub(crate) fn median(values: &mut [f32]) -> Option<f32> {
    if values.is_empty() {
        return None;
    }
    let mid = values.len() / 2;
    let (_, m, _) = values.select_nth_unstable_by(mid, f32::total_cmp);
    Some(*m)
}

fn canny(
    grey: &[u8],
    w: usize,
    h: usize,
    config: &ClassifyConfig,
) -> Result<Vec<u8>, PerceptionError> {
    let src = Mat::new_rows_cols_with_data::<u8>(h as i32, w as i32, grey).cv("Canny input")?;
    let mut blurred = Mat::default();
    imgproc::gaussian_blur(
        &src,
        &mut blurred,
        Size::new(5, 5),
        1.4,
        1.4,
        BORDER_DEFAULT,
    )
    .cv("Canny smoothing")?;
    let mut edges = Mat::default();
    imgproc::canny(
        &blurred,
        &mut edges,
        config.canny_low,
        config.canny_high,
        3,
        true,
    )
    .cv("Canny")?;
    Ok(edges.data_bytes().cv("Canny output")?.to_vec())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lab_of_a_mean_colour_matches_opencv() {
        let colours: [[u8; 3]; 5] = [
            [95, 130, 185],
            [0, 0, 0],
            [255, 255, 255],
            [30, 200, 60],
            [128, 20, 240],
        ];
        let bytes: Vec<u8> = colours.iter().flatten().copied().collect();
        let src = Mat::new_rows_cols_with_bytes::<opencv::core::Vec3b>(1, 5, &bytes).unwrap();
        let mut lab = Mat::default();
        imgproc::cvt_color_def(&src, &mut lab, imgproc::COLOR_BGR2Lab).unwrap();
        let reference = lab.data_bytes().unwrap();
        for (i, c) in colours.iter().enumerate() {
            let ours = lab8([f32::from(c[0]), f32::from(c[1]), f32::from(c[2])]);
            for k in 0..3 {
                let diff = (ours[k] - f32::from(reference[i * 3 + k])).abs();
                assert!(
                    diff <= 1.0,
                    "{c:?}: {ours:?} against {:?}",
                    &reference[i * 3..i * 3 + 3]
                );
            }
        }
    }

    #[test]
    fn a_lighting_gradient_is_normalised_away() {
        // A flat grey ground under a left-to-right ramp of light from 0.5 to 1.5.
        let (w, h) = (160, 120);
        let mut bgr = vec![0u8; w * h * 3];
        for y in 0..h {
            for x in 0..w {
                let light = 0.5 + x as f32 / w as f32;
                for c in 0..3 {
                    bgr[(y * w + x) * 3 + c] = (120.0 * light) as u8;
                }
            }
        }
        // Superpixels: 10x10 squares.
        let labels = (0..w * h)
            .map(|i| ((i / w) / 10 * (w / 10) + (i % w) / 10) as u32)
            .collect();
        let sp = Superpixels::from_sparse(w, h, labels);
        let d = describe(&bgr, &sp, &ClassifyConfig::default(), 2).unwrap();
        let worst = d
            .stats
            .iter()
            .map(|s| (s.intensity - 1.0).abs())
            .fold(0.0f32, f32::max);
        assert!(worst < 0.08, "normalised intensity off by {worst}");
        assert_eq!(d.stats.len(), 16 * 12);
        // An inner square touches its four neighbours, each along 10 pixels.
        let inner = &d.adjacency[5 * 16 + 5];
        assert_eq!(inner.len(), 4);
        assert!(inner.iter().all(|&(_, len)| len == 10), "{inner:?}");
    }
}
