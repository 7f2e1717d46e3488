//! Superpixels against bare ground: the ground model, the thresholds that classify most
//! superpixels as rock, ground or shadow, and the neighbourhood vote that settles the rest.

use serde::{Deserialize, Serialize};

use crate::config::ClassifyConfig;
use crate::descriptors::{median, Descriptors, SpStats, BINS};

/// What a superpixel shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SuperpixelClass {
    /// Bare ground.
    Ground,
    /// Part of a rock.
    Rock,
    /// Ground in a cast shadow.
    Shadow,
}

/// A robust location and scale (median and scaled median absolute deviation).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Robust {
    centre: f32,
    scale: f32,
}

impl Robust {
    /// The median and scaled MAD of `values`; the scale is at least `floor` and at least
    /// `relative_floor` times the median's magnitude.
    fn of(mut values: Vec<f32>, floor: f32, relative_floor: f32) -> Self {
        let centre = median(&mut values).unwrap_or(0.0);
        for v in &mut values {
            *v = (*v - centre).abs();
        }
        let mad = median(&mut values).unwrap_or(0.0);
        Self {
            centre,
            scale: (1.4826 * mad).max(floor).max(relative_floor * centre.abs()),
        }
    }

    fn z(&self, value: f32) -> f32 {
        (value - self.centre) / self.scale
    }
}

/// Hellinger distance between two normalised histograms (0 identical, 1 disjoint).
fn hellinger(a: &[f32; BINS], b: &[f32; BINS]) -> f32 {
    let bc: f32 = a.iter().zip(b).map(|(x, y)| (x * y).sqrt()).sum();
    (1.0 - bc.min(1.0)).sqrt()
}

/// How far a superpixel's histogram is from ground's, as a goodness-of-fit statistic:
/// `sqrt(n) * Hellinger distance`, whose spread on ground does not depend on the superpixel's
/// size `n` (`8 n H^2` is about chi-squared), so small superpixels are not rock by chance.
fn histogram_statistic(s: &SpStats, reference: &[f32; BINS]) -> f32 {
    (s.count as f32).sqrt() * hellinger(&s.hist, reference)
}

/// Pearson correlation of two histograms: how alike two textures are.
fn correlation(a: &[f32; BINS], b: &[f32; BINS]) -> f32 {
    let n = BINS as f32;
    let (ma, mb) = (a.iter().sum::<f32>() / n, b.iter().sum::<f32>() / n);
    let (mut sab, mut saa, mut sbb) = (0.0f32, 0.0f32, 0.0f32);
    for (x, y) in a.iter().zip(b) {
        let (dx, dy) = (x - ma, y - mb);
        sab += dx * dy;
        saa += dx * dx;
        sbb += dy * dy;
    }
    if saa <= 0.0 || sbb <= 0.0 {
        0.0
    } else {
        sab / (saa * sbb).sqrt()
    }
}

/// What bare ground looks like, descriptor by descriptor.
#[derive(Debug, Clone, PartialEq)]
pub struct GroundModel {
    intensity: Robust,
    texture: Robust,
    edges: Robust,
    lab_a: Robust,
    lab_b: Robust,
    chroma_r: Robust,
    chroma_g: Robust,
    hist: [f32; BINS],
    hist_distance: Robust,
}

impl GroundModel {
    /// The model of the given superpixels, all taken to be ground.
    fn of(stats: &[&SpStats]) -> Self {
        let pick = |f: fn(&SpStats) -> f32| stats.iter().map(|s| f(s)).collect::<Vec<f32>>();
        let mut hist = [0.0f32; BINS];
        for s in stats {
            for (h, v) in hist.iter_mut().zip(&s.hist) {
                *h += v;
            }
        }
        let total: f32 = hist.iter().sum();
        if total > 0.0 {
            for h in &mut hist {
                *h /= total;
            }
        }
        let distances = stats
            .iter()
            .map(|s| histogram_statistic(s, &hist))
            .collect();
        Self {
            intensity: Robust::of(pick(|s| s.intensity), 0.02, 0.0),
            texture: Robust::of(pick(|s| s.texture), 0.001, 0.05),
            edges: Robust::of(pick(|s| s.edges), 0.05, 0.0),
            lab_a: Robust::of(pick(|s| s.lab[1]), 0.75, 0.0),
            lab_b: Robust::of(pick(|s| s.lab[2]), 0.75, 0.0),
            chroma_r: Robust::of(pick(|s| s.chroma[0]), 0.003, 0.0),
            chroma_g: Robust::of(pick(|s| s.chroma[1]), 0.003, 0.0),
            hist,
            hist_distance: Robust::of(distances, 0.05, 0.0),
        }
    }

    /// The model of a training image of bare ground: every superpixel is ground.
    pub fn from_training(desc: &Descriptors) -> Self {
        Self::of(&desc.stats.iter().collect::<Vec<_>>())
    }

    /// The model of a frame without a training image: the robust statistics of all its
    /// superpixels, refined on those that then look like ground (most of a frame is ground).
    pub fn self_calibrated(desc: &Descriptors, config: &ClassifyConfig) -> Self {
        let all: Vec<&SpStats> = desc.stats.iter().collect();
        let first = Self::of(&all);
        let ground: Vec<&SpStats> = desc
            .stats
            .iter()
            .filter(|s| first.dissimilarity(s) <= config.ground_score_max as f32)
            .collect();
        if ground.len() * 4 >= all.len() {
            Self::of(&ground)
        } else {
            first
        }
    }

    /// The normalised intensity of bare ground.
    pub fn ground_level(&self) -> f32 {
        self.intensity.centre
    }

    /// The robust z-scores of a superpixel's descriptors against ground.
    pub fn z_scores(&self, s: &SpStats) -> ZScores {
        let zr = self.chroma_r.z(s.chroma[0]);
        let zg = self.chroma_g.z(s.chroma[1]);
        ZScores {
            intensity: self.intensity.z(s.intensity),
            texture: self.texture.z(s.texture),
            edges: self.edges.z(s.edges),
            lab_a: self.lab_a.z(s.lab[1]),
            lab_b: self.lab_b.z(s.lab[2]),
            histogram: self.hist_distance.z(histogram_statistic(s, &self.hist)),
            chroma: (zr * zr + zg * zg).sqrt(),
        }
    }

    /// This training model with the colour and brightness centres of a frame's own model: the
    /// training frame says what ground's texture and spread are, the frame what its ground's
    /// colour is under the current white balance and exposure.
    pub fn recentred_on(&self, frame: &GroundModel) -> GroundModel {
        let mut out = self.clone();
        out.intensity.centre = frame.intensity.centre;
        out.lab_a.centre = frame.lab_a.centre;
        out.lab_b.centre = frame.lab_b.centre;
        out.chroma_r.centre = frame.chroma_r.centre;
        out.chroma_g.centre = frame.chroma_g.centre;
        out
    }

    /// Root sum of squares of the robust z-scores of a superpixel's descriptors; only more
    /// edges and a more different histogram than ground's count.
    pub fn dissimilarity(&self, s: &SpStats) -> f32 {
        let z = self.z_scores(s);
        let ze = z.edges.max(0.0);
        let zh = z.histogram.max(0.0);
        (z.intensity * z.intensity
            + z.texture * z.texture
            + ze * ze
            + z.lab_a * z.lab_a
            + z.lab_b * z.lab_b
            + zh * zh)
            .sqrt()
    }

    /// Dissimilarity from ground in what a shadow does not change: the chromaticity, and the
    /// fine-grain texture where it is smoother than ground's (sensor noise makes shadows look
    /// grainier, never smoother). A shadow's soft edge crosses its superpixels, so their edges
    /// and histograms are not ground's and are left out.
    pub fn shade_dissimilarity(&self, s: &SpStats) -> f32 {
        let z = self.z_scores(s);
        let smoother = z.texture.min(0.0);
        (smoother * smoother + z.chroma * z.chroma).sqrt()
    }

    /// The class a superpixel gets from the thresholds, `None` when uncertain. A superpixel
    /// darker than ground but like ground in everything a shadow does not change is shadow
    /// (or ground, when only a little darker): darkness alone never makes a rock.
    pub fn threshold_class(&self, s: &SpStats, config: &ClassifyConfig) -> Option<SuperpixelClass> {
        if s.intensity < self.intensity.centre
            && self.shade_dissimilarity(s) <= config.shadow_score_max as f32
        {
            return Some(
                if s.intensity < config.shadow_intensity_max as f32 * self.intensity.centre {
                    SuperpixelClass::Shadow
                } else {
                    SuperpixelClass::Ground
                },
            );
        }
        let d = self.dissimilarity(s);
        if d >= config.rock_score_min as f32 {
            Some(SuperpixelClass::Rock)
        } else if d <= config.ground_score_max as f32 {
            Some(SuperpixelClass::Ground)
        } else {
            None
        }
    }
}

/// Robust z-scores of one superpixel's descriptors against ground.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ZScores {
    /// Normalised intensity.
    pub intensity: f32,
    /// Texture (coefficient of variation).
    pub texture: f32,
    /// Edge density.
    pub edges: f32,
    /// Lab a*.
    pub lab_a: f32,
    /// Lab b*.
    pub lab_b: f32,
    /// Hellinger distance of the intensity histogram to ground's.
    pub histogram: f32,
    /// Distance of the chromaticity (both coordinates together).
    pub chroma: f32,
}

/// Classifies every superpixel: thresholds first, then rounds of a vote among the neighbours of
/// the uncertain ones, each neighbour weighted by its shared boundary and by how well its
/// intensity histogram correlates with the uncertain superpixel's.
pub fn classify(
    desc: &Descriptors,
    model: &GroundModel,
    config: &ClassifyConfig,
) -> Vec<SuperpixelClass> {
    let mut class: Vec<Option<SuperpixelClass>> = desc
        .stats
        .iter()
        .map(|s| model.threshold_class(s, config))
        .collect();
    for _ in 0..config.vote_rounds {
        let before = class.clone();
        let mut changed = false;
        for (i, c) in class.iter_mut().enumerate() {
            if before[i].is_some() {
                continue;
            }
            let mut votes = [0.0f32; 3];
            for &(j, len) in &desc.adjacency[i] {
                if let Some(cj) = before[j as usize] {
                    let rho = correlation(&desc.stats[i].hist, &desc.stats[j as usize].hist);
                    votes[cj as usize] += len as f32 * rho.max(0.0);
                }
            }
            let best = (0..3).max_by(|&a, &b| votes[a].total_cmp(&votes[b]));
            if let Some(b) = best.filter(|&b| votes[b] > 0.0) {
                *c = Some(
                    [
                        SuperpixelClass::Ground,
                        SuperpixelClass::Rock,
                        SuperpixelClass::Shadow,
                    ][b],
                );
                changed = true;
            }
        }
        if !changed {
            break;
        }
    }
    class
        .into_iter()
        .map(|c| c.unwrap_or(SuperpixelClass::Ground))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn stats(intensity: f32, texture: f32, chroma_r: f32, hist_peak: usize) -> SpStats {
        let mut hist = [0.0f32; BINS];
        hist[hist_peak] = 0.6;
        hist[hist_peak + 1] = 0.2;
        hist[hist_peak - 1] = 0.2;
        SpStats {
            count: 100,
            centroid: (0.0, 0.0),
            intensity,
            texture,
            edges: 0.05,
            lab: [128.0, 140.0, 150.0],
            chroma: [chroma_r, 0.32],
            hist,
        }
    }

    #[test]
    fn thresholds_then_the_vote_follow_the_most_correlated_neighbour() {
        // Ten ground superpixels (0..10) with a little spread, a bright smooth rock (10), a
        // shadow (11), and a tiny superpixel (12) between the rock and a ground superpixel,
        // with the rock's histogram but otherwise close to ground.
        let mut all: Vec<SpStats> = (0..10)
            .map(|i| stats(1.0 + 0.01 * (i as f32 - 4.5), 0.1, 0.45, 8))
            .collect();
        all.push(stats(1.6, 0.03, 0.40, 9));
        all.push(stats(0.55, 0.1, 0.45, 8));
        // A single pixel's worth of histogram evidence: not enough to be rock by itself.
        all.push(SpStats {
            count: 1,
            ..stats(1.25, 0.1, 0.45, 9)
        });
        let mut adjacency = vec![Vec::new(); all.len()];
        for (a, b, len) in [(12, 10, 10), (12, 3, 10), (10, 3, 5), (11, 4, 5)] {
            adjacency[a].push((b as u32, len));
            adjacency[b].push((a as u32, len));
        }
        let desc = Descriptors {
            stats: all,
            adjacency,
            gain: Vec::new(),
        };
        let config = ClassifyConfig {
            rock_score_min: 60.0,
            ground_score_max: 5.0,
            ..ClassifyConfig::default()
        };
        let model = GroundModel::self_calibrated(&desc, &config);
        let (d_rock, d_mid) = (
            model.dissimilarity(&desc.stats[10]),
            model.dissimilarity(&desc.stats[12]),
        );
        assert!(d_rock >= 60.0, "the rock is rock by threshold: {d_rock}");
        assert!(
            d_mid > 5.0 && d_mid < 60.0,
            "superpixel 12 must be uncertain: {d_mid}"
        );
        assert_eq!(model.threshold_class(&desc.stats[12], &config), None);
        let class = classify(&desc, &model, &config);
        assert!(class[..10].iter().all(|&c| c == SuperpixelClass::Ground));
        assert_eq!(class[10], SuperpixelClass::Rock);
        assert_eq!(class[11], SuperpixelClass::Shadow);
        assert_eq!(
            class[12],
            SuperpixelClass::Rock,
            "its histogram correlates with the rock's, not the ground's"
        );
        // Without the rock next to it, it follows the ground.
        let mut alone = desc.clone();
        alone.adjacency[12].retain(|&(j, _)| j != 10);
        assert_eq!(
            classify(&alone, &model, &config)[12],
            SuperpixelClass::Ground
        );
    }
}
