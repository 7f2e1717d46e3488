//! SLIC and SLICO (Achanta et al., 2012) in plain Rust.
//!
//! The same algorithm as OpenCV's: a regular grid of seeds moved to the lowest gradient of their
//! 3x3 neighbourhood, then `iterations` rounds of assigning each pixel to the nearest centre in a
//! `2S x 2S` window (distance `dc^2 / m_c^2 + ds^2 / S^2`, with `m_c` the ruler for SLIC and the
//! cluster's largest colour distance of the previous round for SLICO) and moving each centre to
//! the mean of its pixels, and finally merging fragments smaller than a quarter of a superpixel
//! into a neighbour. It is faster than OpenCV's mostly by working on `f32` with row slices and
//! by running single-threaded without OpenCV's per-call overheads.

use super::Superpixels;
use crate::config::{SlicAlgorithm, SlicConfig};

#[derive(Debug, Clone, Copy)]
struct Centre {
    l: f32,
    a: f32,
    b: f32,
    x: f32,
    y: f32,
}

/// The image as three planes (structure of arrays, so the inner loops vectorise).
struct Planes {
    l: Vec<f32>,
    a: Vec<f32>,
    b: Vec<f32>,
}

/// Superpixels of a row-major Lab image of 3 bytes per pixel.
pub(super) fn compute(lab: &[u8], width: usize, height: usize, config: &SlicConfig) -> Superpixels {
    let n = width * height;
    let mut planes = Planes {
        l: Vec::with_capacity(n),
        a: Vec::with_capacity(n),
        b: Vec::with_capacity(n),
    };
    for p in lab.chunks_exact(3) {
        planes.l.push(f32::from(p[0]));
        planes.a.push(f32::from(p[1]));
        planes.b.push(f32::from(p[2]));
    }
    let region = config.region_size_px.max(1) as f32;
    let nx = ((width as f32 / region).round() as usize).max(1);
    let ny = ((height as f32 / region).round() as usize).max(1);
    let step_x = width as f32 / nx as f32;
    let step_y = height as f32 / ny as f32;
    let mut centres = seeds(&planes, width, height, nx, ny, step_x, step_y);
    let k = centres.len();
    let reach = step_x.max(step_y).ceil() as isize;
    let inv_area = 1.0 / (step_x * step_y);
    let adaptive = config.algorithm != SlicAlgorithm::Slic;
    let ruler2 = (config.ruler * config.ruler).max(f32::MIN_POSITIVE);
    // SLICO starts every cluster at a colour scale of 10, as Achanta's reference code does.
    let mut max_colour2 = vec![100.0f32; k];
    let mut labels = vec![0u32; n];
    let mut dist = vec![f32::INFINITY; n];
    let mut dx2 = Vec::with_capacity(2 * reach as usize + 1);
    let iterations = config.iterations.max(1);
    for iteration in 0..iterations {
        dist.fill(f32::INFINITY);
        for (ci, c) in centres.iter().enumerate() {
            let colour_weight = if adaptive {
                1.0 / max_colour2[ci].max(1.0)
            } else {
                1.0 / ruler2
            };
            let cx = c.x.round() as isize;
            let cy = c.y.round() as isize;
            let x0 = (cx - reach).max(0) as usize;
            let x1 = ((cx + reach + 1).max(0) as usize).min(width);
            let y0 = (cy - reach).max(0) as usize;
            let y1 = ((cy + reach + 1).max(0) as usize).min(height);
            if x0 >= x1 || y0 >= y1 {
                continue;
            }
            dx2.clear();
            dx2.extend((x0..x1).map(|x| {
                let d = x as f32 - c.x;
                d * d * inv_area
            }));
            let span_len = x1 - x0;
            let label = ci as u32;
            for y in y0..y1 {
                let dy = y as f32 - c.y;
                let dy2 = dy * dy * inv_area;
                let row = y * width + x0;
                let pl = &planes.l[row..row + span_len];
                let pa = &planes.a[row..row + span_len];
                let pb = &planes.b[row..row + span_len];
                let sx = &dx2[..span_len];
                let drow = &mut dist[row..row + span_len];
                let lrow = &mut labels[row..row + span_len];
                // Branch-free so that the loop vectorises.
                for j in 0..span_len {
                    let dl = pl[j] - c.l;
                    let da = pa[j] - c.a;
                    let db = pb[j] - c.b;
                    let total = (dl * dl + da * da + db * db) * colour_weight + sx[j] + dy2;
                    let keep = 0u32.wrapping_sub(u32::from(total >= drow[j]));
                    lrow[j] = (lrow[j] & keep) | (label & !keep);
                    drow[j] = total.min(drow[j]);
                }
            }
        }
        // The centres after the last assignment are not needed.
        if iteration + 1 < iterations {
            update(&planes, width, &labels, &mut centres, &mut max_colour2);
        }
    }
    let min_size = ((step_x * step_y) / 4.0) as usize;
    let labels = enforce_connectivity(&labels, width, height, min_size);
    Superpixels::from_sparse(width, height, labels)
}

fn seeds(
    planes: &Planes,
    width: usize,
    height: usize,
    nx: usize,
    ny: usize,
    step_x: f32,
    step_y: f32,
) -> Vec<Centre> {
    let intensity = |x: usize, y: usize| planes.l[y * width + x];
    let gradient = |x: usize, y: usize| {
        let (xl, xr) = (x.saturating_sub(1), (x + 1).min(width - 1));
        let (yu, yd) = (y.saturating_sub(1), (y + 1).min(height - 1));
        let gx = intensity(xr, y) - intensity(xl, y);
        let gy = intensity(x, yd) - intensity(x, yu);
        gx * gx + gy * gy
    };
    let mut centres = Vec::with_capacity(nx * ny);
    for j in 0..ny {
        for i in 0..nx {
            let x = (((i as f32 + 0.5) * step_x) as usize).min(width - 1);
            let y = (((j as f32 + 0.5) * step_y) as usize).min(height - 1);
            let mut best = (gradient(x, y), x, y);
            for yy in y.saturating_sub(1)..=(y + 1).min(height - 1) {
                for xx in x.saturating_sub(1)..=(x + 1).min(width - 1) {
                    let g = gradient(xx, yy);
                    if g < best.0 {
                        best = (g, xx, yy);
                    }
                }
            }
            let p = best.2 * width + best.1;
            centres.push(Centre {
                l: planes.l[p],
                a: planes.a[p],
                b: planes.b[p],
                x: best.1 as f32,
                y: best.2 as f32,
            });
        }
    }
    centres
}

fn update(
    planes: &Planes,
    width: usize,
    labels: &[u32],
    centres: &mut [Centre],
    max_colour2: &mut [f32],
) {
    let k = centres.len();
    let mut sums = vec![[0.0f32; 5]; k];
    let mut counts = vec![0u32; k];
    max_colour2.fill(1.0);
    for (y, row_labels) in labels.chunks_exact(width).enumerate() {
        let row = y * width;
        let (pl, pa, pb) = (
            &planes.l[row..row + width],
            &planes.a[row..row + width],
            &planes.b[row..row + width],
        );
        let fy = y as f32;
        for (x, &label) in row_labels.iter().enumerate() {
            let ci = label as usize;
            let c = &centres[ci];
            let (l, a, b) = (pl[x], pa[x], pb[x]);
            let d = (l - c.l) * (l - c.l) + (a - c.a) * (a - c.a) + (b - c.b) * (b - c.b);
            max_colour2[ci] = max_colour2[ci].max(d);
            let s = &mut sums[ci];
            s[0] += l;
            s[1] += a;
            s[2] += b;
            s[3] += x as f32;
            s[4] += fy;
            counts[ci] += 1;
        }
    }
    for ((c, s), &n) in centres.iter_mut().zip(&sums).zip(&counts) {
        if n > 0 {
            let inv = 1.0 / n as f32;
            *c = Centre {
                l: s[0] * inv,
                a: s[1] * inv,
                b: s[2] * inv,
                x: s[3] * inv,
                y: s[4] * inv,
            };
        }
    }
}

/// Relabels 4-connected fragments, merging those of at most `min_size` pixels into the fragment
/// left of or above their first pixel in raster order (Achanta's rule), by two-pass connected
/// component labelling with union-find.
fn enforce_connectivity(labels: &[u32], width: usize, height: usize, min_size: usize) -> Vec<u32> {
    let n = width * height;
    let mut comp = vec![0u32; n];
    let mut parent: Vec<u32> = Vec::new();
    fn find(parent: &mut [u32], mut x: u32) -> u32 {
        while parent[x as usize] != x {
            let p = parent[x as usize];
            parent[x as usize] = parent[p as usize];
            x = p;
        }
        x
    }
    for y in 0..height {
        let row = y * width;
        for x in 0..width {
            let i = row + x;
            let l = labels[i];
            let left = x > 0 && labels[i - 1] == l;
            let up = y > 0 && labels[i - width] == l;
            comp[i] = match (left, up) {
                (true, true) => {
                    let (a, b) = (
                        find(&mut parent, comp[i - 1]),
                        find(&mut parent, comp[i - width]),
                    );
                    if a != b {
                        let (lo, hi) = (a.min(b), a.max(b));
                        parent[hi as usize] = lo;
                    }
                    a.min(b)
                }
                (true, false) => comp[i - 1],
                (false, true) => comp[i - width],
                (false, false) => {
                    let id = parent.len() as u32;
                    parent.push(id);
                    id
                }
            };
        }
    }
    // Dense component numbers in the order of their first pixel, their sizes and the
    // neighbouring component (left of, else above, the first pixel).
    let mut dense = vec![u32::MAX; parent.len()];
    let mut size: Vec<usize> = Vec::new();
    let mut neighbour: Vec<Option<u32>> = Vec::new();
    for i in 0..n {
        let root = find(&mut parent, comp[i]) as usize;
        if dense[root] == u32::MAX {
            dense[root] = size.len() as u32;
            size.push(0);
            let (x, y) = (i % width, i / width);
            let before = if x > 0 {
                Some(i - 1)
            } else if y > 0 {
                Some(i - width)
            } else {
                None
            };
            neighbour.push(before.map(|j| comp[j]));
        }
        let d = dense[root];
        comp[i] = d;
        size[d as usize] += 1;
    }
    // Small fragments take the final label of their neighbour, which comes earlier in raster
    // order and so is already final.
    let mut final_label = vec![0u32; size.len()];
    let mut next = 0u32;
    for c in 0..size.len() {
        final_label[c] = match neighbour[c] {
            Some(nb) if size[c] <= min_size => final_label[nb as usize],
            _ => {
                next += 1;
                next - 1
            }
        };
    }
    comp.iter().map(|&c| final_label[c as usize]).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::SuperpixelBackend;

    fn config(iterations: u32) -> SlicConfig {
        SlicConfig {
            backend: SuperpixelBackend::Rust,
            algorithm: SlicAlgorithm::Slico,
            region_size_px: 8,
            ruler: 10.0,
            iterations,
            downscale: 1,
        }
    }

    #[test]
    fn a_uniform_image_gives_the_seed_grid_and_a_disc_gets_its_own_superpixels() {
        let (w, h) = (64, 48);
        let flat = vec![128u8; w * h * 3];
        let sp = compute(&flat, w, h, &config(5));
        assert_eq!(sp.count, 8 * 6, "one superpixel per grid cell");
        // A bright disc of radius 10 at (30, 22) on a dark ground: no superpixel straddles it.
        let mut img = vec![40u8; w * h * 3];
        for y in 0..h {
            for x in 0..w {
                let (dx, dy) = (x as f32 - 30.0, y as f32 - 22.0);
                if dx * dx + dy * dy <= 100.0 {
                    img[(y * w + x) * 3] = 220;
                }
            }
        }
        let sp = compute(&img, w, h, &config(10));
        let mut inside = vec![0usize; sp.count];
        let mut total = vec![0usize; sp.count];
        for y in 0..h {
            for x in 0..w {
                let l = sp.labels[y * w + x] as usize;
                total[l] += 1;
                if img[(y * w + x) * 3] == 220 {
                    inside[l] += 1;
                }
            }
        }
        let mixed = (0..sp.count)
            .filter(|&l| inside[l] > 0 && inside[l] < total[l])
            .map(|l| inside[l].min(total[l] - inside[l]))
            .sum::<usize>();
        assert!(
            mixed <= 8,
            "{mixed} pixels on the wrong side of the disc edge"
        );
    }

    #[test]
    fn fragments_are_merged_and_labels_are_dense() {
        // Labels: a 3-pixel island of label 1 inside label 0, and label 2 on the right half.
        let (w, h) = (8, 4);
        let mut labels = vec![0u32; w * h];
        for y in 0..h {
            for x in 4..w {
                labels[y * w + x] = 2;
            }
        }
        labels[w + 1] = 1;
        labels[w + 2] = 1;
        labels[2 * w + 1] = 1;
        let out = enforce_connectivity(&labels, w, h, 4);
        assert_eq!(out[w + 1], out[0], "the island joins its neighbour");
        let mut seen: Vec<u32> = out.clone();
        seen.sort_unstable();
        seen.dedup();
        assert_eq!(seen, vec![0, 1]);
    }
}
