//! Adaptive normalisation and the per-superpixel descriptors compared with bare ground.
//!
//! Lighting is removed first: the illumination of every cell of a coarse grid is the median
//! brightness of the superpixels around it (rocks and shadows are a minority there, so the
//! median follows the ground), and each pixel is divided by the grid interpolated bilinearly.
//! Bare ground then has a normalised intensity near 1 anywhere in any frame, whatever the sun,
//! the lamp's fall-off or the exposure; shadows stay darker, because they are smaller than the
//! median's window. The descriptors are computed on the normalised image.

use opencv::core::{Mat, Size, BORDER_DEFAULT, CV_32F};
use opencv::imgproc;
use opencv::prelude::*;

use crate::config::ClassifyConfig;
use crate::error::{CvContext as _, PerceptionError};
use crate::superpixel::Superpixels;

/// Bins of the normalised-intensity histogram, over `[0, 2)` (bare ground near the middle).
pub(crate) const BINS: usize = 16;

/// What one superpixel looks like after normalisation.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct SpStats {
    /// Pixels.
    pub count: u32,
    /// Centroid, working-image pixels (pixel centres at integers).
    pub centroid: (f32, f32),
    /// Mean normalised intensity (bare ground near 1).
    pub intensity: f32,
    /// Coefficient of variation of the normalised intensity: the texture.
    pub texture: f32,
    /// Fraction of pixels on a Canny edge.
    pub edges: f32,
    /// Mean CIE Lab colour of the normalised image (OpenCV's 8-bit scaling).
    pub lab: [f32; 3],
    /// Mean red and green chromaticity of the raw image (independent of the illumination).
    pub chroma: [f32; 2],
    /// Normalised histogram of the normalised intensity.
    pub hist: [f32; BINS],
}

/// The descriptors of every superpixel and which superpixels touch.
#[derive(Debug, Clone)]
pub(crate) struct Descriptors {
    /// One entry per superpixel label.
    pub stats: Vec<SpStats>,
    /// For each superpixel, its neighbours and the length of the shared boundary, pixels.
    pub adjacency: Vec<Vec<(u32, u32)>>,
}

/// Computes the descriptors of the superpixels of a BGR working image.
pub(crate) fn describe(
    bgr: &[u8],
    sp: &Superpixels,
    config: &ClassifyConfig,
    downscale: u32,
) -> Result<Descriptors, PerceptionError> {
    let (w, h) = (sp.width, sp.height);
    let k = sp.count;
    let grey: Vec<f32> = bgr
        .chunks_exact(3)
        .map(|p| (f32::from(p[0]) + f32::from(p[1]) + f32::from(p[2])) / 3.0)
        .collect();
    // Pass 1: mean brightness and centroid of each superpixel.
    let mut count = vec![0u32; k];
    let mut sum_grey = vec![0.0f64; k];
    let mut sum_x = vec![0.0f64; k];
    let mut sum_y = vec![0.0f64; k];
    for (i, (&l, &g)) in sp.labels.iter().zip(&grey).enumerate() {
        let l = l as usize;
        count[l] += 1;
        sum_grey[l] += f64::from(g);
        sum_x[l] += (i % w) as f64;
        sum_y[l] += (i / w) as f64;
    }
    let centroid: Vec<(f32, f32)> = (0..k)
        .map(|l| {
            let n = f64::from(count[l].max(1));
            ((sum_x[l] / n) as f32, (sum_y[l] / n) as f32)
        })
        .collect();
    let mean_grey: Vec<f32> = (0..k)
        .map(|l| (sum_grey[l] / f64::from(count[l].max(1))) as f32)
        .collect();
    let gain = gain_image(&mean_grey, &centroid, w, h, config, downscale)?;

    // The normalised image: grey for Canny, colour for Lab.
    let mut norm_grey = vec![0u8; w * h];
    let mut norm_bgr = vec![0u8; w * h * 3];
    let mut norm = vec![0f32; w * h];
    for i in 0..w * h {
        let f = gain[i];
        let n = grey[i] * f;
        norm[i] = n;
        norm_grey[i] = (n * 128.0).round().clamp(0.0, 255.0) as u8;
        for c in 0..3 {
            norm_bgr[i * 3 + c] = (f32::from(bgr[i * 3 + c]) * f * 128.0)
                .round()
                .clamp(0.0, 255.0) as u8;
        }
    }
    let edges = canny(&norm_grey, w, h, config)?;
    let lab = to_lab(&norm_bgr, w, h)?;

    // Pass 2: the descriptors and the adjacency.
    let mut acc = vec![Accum::default(); k];
    let mut adjacency: Vec<Vec<(u32, u32)>> = vec![Vec::new(); k];
    for y in 0..h {
        for x in 0..w {
            let i = y * w + x;
            let l = sp.labels[i];
            let a = &mut acc[l as usize];
            let n = f64::from(norm[i]);
            a.sum += n;
            a.sum2 += n * n;
            a.hist[((norm[i] * (BINS as f32 / 2.0)) as usize).min(BINS - 1)] += 1;
            a.edges += u32::from(edges[i] != 0);
            for c in 0..3 {
                a.lab[c] += f64::from(lab[i * 3 + c]);
                a.bgr[c] += f64::from(bgr[i * 3 + c]);
            }
            if x + 1 < w && sp.labels[i + 1] != l {
                touch(&mut adjacency, l, sp.labels[i + 1]);
            }
            if y + 1 < h && sp.labels[i + w] != l {
                touch(&mut adjacency, l, sp.labels[i + w]);
            }
        }
    }
    let stats = (0..k)
        .map(|l| acc[l].finish(count[l], centroid[l]))
        .collect();
    Ok(Descriptors { stats, adjacency })
}

#[derive(Debug, Clone, Default)]
struct Accum {
    sum: f64,
    sum2: f64,
    hist: [u32; BINS],
    edges: u32,
    lab: [f64; 3],
    bgr: [f64; 3],
}

impl Accum {
    fn finish(&self, count: u32, centroid: (f32, f32)) -> SpStats {
        let n = f64::from(count.max(1));
        let mean = self.sum / n;
        let var = (self.sum2 / n - mean * mean).max(0.0);
        let texture = if mean > 1e-6 { var.sqrt() / mean } else { 0.0 };
        let total = self.bgr[0] + self.bgr[1] + self.bgr[2];
        let chroma = if total > 0.0 {
            [(self.bgr[2] / total) as f32, (self.bgr[1] / total) as f32]
        } else {
            [1.0 / 3.0, 1.0 / 3.0]
        };
        let mut hist = [0.0f32; BINS];
        for (h, &c) in hist.iter_mut().zip(&self.hist) {
            *h = (f64::from(c) / n) as f32;
        }
        SpStats {
            count,
            centroid,
            intensity: mean as f32,
            texture: texture as f32,
            edges: (f64::from(self.edges) / n) as f32,
            lab: self.lab.map(|v| (v / n) as f32),
            chroma,
            hist,
        }
    }
}

fn touch(adjacency: &mut [Vec<(u32, u32)>], a: u32, b: u32) {
    for (from, to) in [(a, b), (b, a)] {
        let list = &mut adjacency[from as usize];
        match list.iter_mut().find(|(n, _)| *n == to) {
            Some(entry) => entry.1 += 1,
            None => list.push((to, 1)),
        }
    }
}

/// The per-pixel gain `1 / illumination`, from the median brightness of the superpixels around
/// each cell of a coarse grid, interpolated bilinearly.
fn gain_image(
    mean_grey: &[f32],
    centroid: &[(f32, f32)],
    w: usize,
    h: usize,
    config: &ClassifyConfig,
    downscale: u32,
) -> Result<Vec<f32>, PerceptionError> {
    let cell = (config.illumination_cell_px as f32 / downscale.max(1) as f32).max(4.0);
    let gx = ((w as f32 / cell).round() as usize).max(1);
    let gy = ((h as f32 / cell).round() as usize).max(1);
    let (cw, ch) = (w as f32 / gx as f32, h as f32 / gy as f32);
    let mut members: Vec<Vec<f32>> = vec![Vec::new(); gx * gy];
    let mut all: Vec<f32> = Vec::with_capacity(mean_grey.len());
    for (&m, &(cx, cy)) in mean_grey.iter().zip(centroid) {
        let v = m.max(1.0).ln();
        let i = ((cx / cw) as usize).min(gx - 1);
        let j = ((cy / ch) as usize).min(gy - 1);
        members[j * gx + i].push(v);
        all.push(v);
    }
    let global = median(&mut all).unwrap_or(0.0);
    let mut grid = vec![0f32; gx * gy];
    let mut window: Vec<f32> = Vec::new();
    for j in 0..gy {
        for i in 0..gx {
            window.clear();
            for jj in j.saturating_sub(1)..=(j + 1).min(gy - 1) {
                for ii in i.saturating_sub(1)..=(i + 1).min(gx - 1) {
                    window.extend_from_slice(&members[jj * gx + ii]);
                }
            }
            let log_illum = median(&mut window).unwrap_or(global);
            grid[j * gx + i] = (-log_illum).exp();
        }
    }
    let small = Mat::new_rows_cols_with_data::<f32>(gy as i32, gx as i32, &grid)
        .cv("illumination grid")?;
    let mut full = Mat::default();
    imgproc::resize(
        &small,
        &mut full,
        Size::new(w as i32, h as i32),
        0.0,
        0.0,
        imgproc::INTER_LINEAR,
    )
    .cv("illumination interpolation")?;
    if full.typ() != CV_32F {
        return Err(PerceptionError::OpenCv {
            context: "illumination interpolation",
            message: "unexpected matrix type".to_string(),
        });
    }
    Ok(full.data_typed::<f32>().cv("illumination data")?.to_vec())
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

fn canny(grey: &[u8], w: usize, h: usize, config: &ClassifyConfig) -> Result<Vec<u8>, PerceptionError> {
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

fn to_lab(bgr: &[u8], w: usize, h: usize) -> Result<Vec<u8>, PerceptionError> {
    let src = Mat::new_rows_cols_with_bytes::<opencv::core::Vec3b>(h as i32, w as i32, bgr)
        .cv("Lab input")?;
    let mut lab = Mat::default();
    imgproc::cvt_color_def(&src, &mut lab, imgproc::COLOR_BGR2Lab).cv("Lab conversion")?;
    Ok(lab.data_bytes().cv("Lab output")?.to_vec())
}

#[cfg(test)]
mod tests {
    use super::*;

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
