//! The features of a superpixel for the learned classifier: its descriptors, their robust
//! z-scores against the frame's ground model and ranks within the frame, and the same averaged
//! over its neighbours.

use crate::classify::GroundModel;
use crate::descriptors::{Descriptors, SpStats, BINS};

/// Features per superpixel.
pub const FEATURES: usize = 40;

/// The names of the features, in order (stored in a model to check it fits this code).
pub const FEATURE_NAMES: [&str; FEATURES] = [
    "intensity",
    "texture",
    "edges",
    "lab_l",
    "lab_a",
    "lab_b",
    "chroma_r",
    "chroma_g",
    "z_intensity",
    "z_texture",
    "z_edges",
    "z_lab_a",
    "z_lab_b",
    "z_histogram",
    "z_chroma",
    "dissimilarity",
    "shade_dissimilarity",
    "row",
    "hist_spread",
    "raw_luma_ratio",
    "intensity_rank",
    "texture_rank",
    "n1_z_intensity",
    "n1_z_texture",
    "n1_z_edges",
    "n1_z_lab_b",
    "n1_dissimilarity",
    "n1_intensity_contrast",
    "n2_z_intensity",
    "n2_z_texture",
    "n2_z_edges",
    "n2_z_lab_b",
    "n2_dissimilarity",
    "n2_intensity_contrast",
    "n1_texture_contrast",
    "n2_texture_contrast",
    "n1_edges_contrast",
    "size",
    "n1_spread",
    "z_hist_spread",
];

/// The features of one superpixel.
pub type FeatureVector = [f32; FEATURES];

fn hist_spread(s: &SpStats) -> f32 {
    let centres = (0..BINS).map(|b| (b as f32 + 0.5) / BINS as f32);
    let mean: f32 = s.hist.iter().zip(centres.clone()).map(|(h, c)| h * c).sum();
    let var: f32 = s
        .hist
        .iter()
        .zip(centres)
        .map(|(h, c)| h * (c - mean) * (c - mean))
        .sum();
    var.max(0.0).sqrt()
}

/// Ranks of `values` within the frame, 0 (lowest) to 1 (highest).
fn ranks(values: &[f32]) -> Vec<f32> {
    let mut order: Vec<usize> = (0..values.len()).collect();
    order.sort_by(|&a, &b| values[a].total_cmp(&values[b]));
    let mut out = vec![0.0; values.len()];
    let denom = (values.len().max(2) - 1) as f32;
    for (r, &i) in order.iter().enumerate() {
        out[i] = r as f32 / denom;
    }
    out
}

/// Boundary-weighted means of per-superpixel values over each superpixel's neighbours (its own
/// value where it has none).
fn smooth(desc: &Descriptors, values: &[[f32; 6]]) -> Vec<[f32; 6]> {
    (0..values.len())
        .map(|i| {
            let mut total = 0.0f32;
            let mut acc = [0.0f32; 6];
            for &(j, len) in &desc.adjacency[i] {
                let w = len as f32;
                total += w;
                for (a, v) in acc.iter_mut().zip(&values[j as usize]) {
                    *a += w * v;
                }
            }
            if total > 0.0 {
                acc.map(|a| a / total)
            } else {
                values[i]
            }
        })
        .collect()
}

/// The neighbourhood means of per-superpixel values: over the neighbours (ring 1), and those
/// means smoothed once more (ring 2, reaching the neighbours' neighbours).
fn neighbour_means(desc: &Descriptors, values: &[[f32; 6]]) -> (Vec<[f32; 6]>, Vec<[f32; 6]>) {
    let ring1 = smooth(desc, values);
    let ring2 = smooth(desc, &ring1);
    (ring1, ring2)
}

/// The features of every superpixel of a frame whose working image is `height` rows high.
pub fn features(desc: &Descriptors, model: &GroundModel, height: usize) -> Vec<FeatureVector> {
    let k = desc.stats.len();
    let z: Vec<_> = desc.stats.iter().map(|s| model.z_scores(s)).collect();
    let dis: Vec<f32> = desc.stats.iter().map(|s| model.dissimilarity(s)).collect();
    let raw: Vec<f32> = desc
        .stats
        .iter()
        .zip(&desc.gain)
        .map(|(s, &g)| if g > 0.0 { s.intensity / g } else { 0.0 })
        .collect();
    let mut sorted = raw.clone();
    sorted.sort_by(f32::total_cmp);
    let median_raw = sorted
        .get(sorted.len() / 2)
        .copied()
        .unwrap_or(1.0)
        .max(1e-3);
    let intensity: Vec<f32> = desc.stats.iter().map(|s| s.intensity).collect();
    let texture: Vec<f32> = desc.stats.iter().map(|s| s.texture).collect();
    let spread: Vec<f32> = desc.stats.iter().map(hist_spread).collect();
    let mut sorted_spread = spread.clone();
    sorted_spread.sort_by(f32::total_cmp);
    let median_spread = sorted_spread.get(k / 2).copied().unwrap_or(0.0);
    let mad_spread = {
        let mut d: Vec<f32> = spread.iter().map(|s| (s - median_spread).abs()).collect();
        d.sort_by(f32::total_cmp);
        (1.4826 * d.get(k / 2).copied().unwrap_or(0.0)).max(1e-3)
    };
    let intensity_rank = ranks(&intensity);
    let texture_rank = ranks(&texture);
    let mean_count = desc.stats.iter().map(|s| s.count as f32).sum::<f32>() / k.max(1) as f32;
    let context: Vec<[f32; 6]> = (0..k)
        .map(|i| {
            [
                z[i].intensity,
                z[i].texture,
                z[i].edges,
                z[i].lab_b,
                dis[i],
                desc.stats[i].intensity,
            ]
        })
        .collect();
    let (ring1, ring2) = neighbour_means(desc, &context);
    let spread_ctx: Vec<[f32; 6]> = (0..k)
        .map(|i| [spread[i], texture[i], desc.stats[i].edges, 0.0, 0.0, 0.0])
        .collect();
    let (spread1, spread2) = neighbour_means(desc, &spread_ctx);
    let h = height.max(1) as f32;
    (0..k)
        .map(|i| {
            let s = &desc.stats[i];
            [
                s.intensity,
                s.texture,
                s.edges,
                s.lab[0],
                s.lab[1],
                s.lab[2],
                s.chroma[0],
                s.chroma[1],
                z[i].intensity,
                z[i].texture,
                z[i].edges,
                z[i].lab_a,
                z[i].lab_b,
                z[i].histogram,
                z[i].chroma,
                dis[i],
                model.shade_dissimilarity(s),
                s.centroid.1 / h,
                spread[i],
                raw[i] / median_raw,
                intensity_rank[i],
                texture_rank[i],
                ring1[i][0],
                ring1[i][1],
                ring1[i][2],
                ring1[i][3],
                ring1[i][4],
                s.intensity - ring1[i][5],
                ring2[i][0],
                ring2[i][1],
                ring2[i][2],
                ring2[i][3],
                ring2[i][4],
                s.intensity - ring2[i][5],
                texture[i] - spread1[i][1],
                texture[i] - spread2[i][1],
                s.edges - spread1[i][2],
                s.count as f32 / mean_count.max(1.0),
                spread[i] - spread1[i][0],
                (spread[i] - median_spread) / mad_spread,
            ]
        })
        .collect()
}
