//! What an evaluation reports: the pooled scores of a labelled set ([`summarise`]), the camera's
//! confusion between feature levels, and the feature thresholds that calibrate a camera to the
//! network's levels ([`fit_thresholds`]).

use hal::{FeatureThresholds, LevelThresholds};
use serde::{Deserialize, Serialize};

use super::{FeaturePair, ImageScore};

/// Accuracy of each discretised feature over matched rocks (`None` without matches).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FeatureAccuracy {
    /// Circularity levels that agree.
    pub circularity: Option<f64>,
    /// Size levels that agree.
    pub size: Option<f64>,
    /// Colour levels that agree.
    pub colour: Option<f64>,
}

/// What the camera really delivers to a mission, as the planner's camera model needs it: per
/// feature (circularity, size, colour), `P(detected level | true level)` over the matched rocks
/// wholly inside their frames (rows with no such rock are uniform), and the mean number of whole
/// rocks detected per frame. A mission registers only whole rocks (a rock cut by the border has
/// neither its outline nor its size), so rocks cut by the border count in neither.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CameraConfusion {
    /// Row-normalised confusion of each feature, `[feature][true][detected]`.
    pub confusion: [[[f64; 3]; 3]; 3],
    /// Matched whole rocks behind each feature's rows, `[feature][true]`.
    pub support: [[usize; 3]; 3],
    /// Mean whole rocks detected per frame (true and false detections alike).
    pub detected_rocks_per_frame: f64,
    /// Per feature, `P(registered | true level)`: of the labelled rocks whose true centre is in
    /// the frame, the share matched to a whole detection, `[feature][true]`. A large rock is
    /// cut by the border more often than a small one, so the rocks a mission registers are not
    /// a fair sample of the ground's. `None` when the labels give no centres.
    #[serde(default)]
    pub detection: Option<[[f64; 3]; 3]>,
    /// Labelled rocks centred in the frame behind each of `detection`'s rates.
    #[serde(default)]
    pub detection_support: [[usize; 3]; 3],
}

/// The scores of a labelled set.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EvalReport {
    /// Per frame.
    pub images: Vec<ImageScore>,
    /// Pixel IoU pooled over the frames.
    pub pixel_iou: f64,
    /// Mean of the frames' IoUs.
    pub mean_image_iou: f64,
    /// Matched detections over detections.
    pub precision: f64,
    /// Matched true rocks over true rocks.
    pub recall: f64,
    /// Feature-level accuracy over matched rocks.
    pub feature_accuracy: FeatureAccuracy,
    /// The confusion of each discretised feature and the detections per frame.
    pub camera: CameraConfusion,
    /// The detection thresholds that would misread the fewest matched whole rocks, per feature
    /// (`None` where a true level has no such rock).
    #[serde(default)]
    pub fitted_thresholds: FittedThresholds,
    /// Mean time to segment a frame, milliseconds.
    pub mean_detect_ms: f64,
}

fn ratio(num: usize, den: usize) -> f64 {
    if den == 0 {
        1.0
    } else {
        num as f64 / den as f64
    }
}

/// Pools per-frame scores.
pub fn summarise(images: Vec<ImageScore>) -> EvalReport {
    let n = images.len().max(1) as f64;
    let inter: u64 = images.iter().map(|s| s.intersection_px).sum();
    let union: u64 = images.iter().map(|s| s.union_px).sum();
    let matched: usize = images.iter().map(|s| s.matched).sum();
    let truth: usize = images.iter().map(|s| s.truth_rocks).sum();
    let detected: usize = images.iter().map(|s| s.detected_rocks).sum();
    let agree = |f: usize| -> Option<f64> {
        (matched > 0).then(|| {
            images
                .iter()
                .map(|s| s.feature_agreements[f])
                .sum::<usize>() as f64
                / matched as f64
        })
    };
    EvalReport {
        pixel_iou: if union == 0 {
            1.0
        } else {
            inter as f64 / union as f64
        },
        mean_image_iou: images.iter().map(ImageScore::iou).sum::<f64>() / n,
        precision: ratio(matched, detected),
        recall: ratio(matched, truth),
        feature_accuracy: FeatureAccuracy {
            circularity: agree(0),
            size: agree(1),
            colour: agree(2),
        },
        camera: camera_confusion(&images),
        fitted_thresholds: fit_thresholds(images.iter().flat_map(|s| &s.whole_pairs)),
        mean_detect_ms: images.iter().map(|s| s.detect_ms).sum::<f64>() / n,
        images,
    }
}

/// Per feature, the calibrated detection thresholds [`fit_thresholds`] found.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct FittedThresholds {
    /// Circularity.
    pub circularity: Option<FittedCut>,
    /// Area, square metres.
    pub size_m2: Option<FittedCut>,
    /// Brightness.
    pub colour: Option<FittedCut>,
}

/// Thresholds fitted on labelled rocks, with how many rocks they misread and how many the
/// network's own thresholds misread.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FittedCut {
    /// The two cut points, lower first.
    pub thresholds: [f64; 2],
    /// Rocks whose level the fitted thresholds misread.
    pub misread: usize,
    /// Rocks whose level the network's own thresholds misread.
    pub misread_at_network_levels: usize,
    /// Rocks fitted on.
    pub rocks: usize,
}

/// Per feature, the two cut points on the measured values that misread the fewest rocks'
/// true levels (the network's levels of their true features), by exhaustive search over the
/// midpoints between measured values (of equally good cuts, the nearest to the network's): the
/// camera's calibration for
/// `feature_thresholds`, as `uv_thresholds` is for the UV lamp. A feature is left out (`None`)
/// when one of its true levels has no rock. Written by hand: a 1-D, two-cut, 0-1-loss fit over a
/// few hundred points is a few lines of prefix sums, and no crate offers it.
pub fn fit_thresholds<'a>(pairs: impl IntoIterator<Item = &'a FeaturePair>) -> FittedThresholds {
    let network = FeatureThresholds::default();
    let mut per: [Vec<(f64, usize)>; 3] = [Vec::new(), Vec::new(), Vec::new()];
    for p in pairs {
        let t = p.truth.levels(&network).as_array();
        let m = [
            p.measured.circularity,
            p.measured.area_m2,
            p.measured.colour,
        ];
        for f in 0..3 {
            if m[f].is_finite() {
                per[f].push((m[f], t[f].index()));
            }
        }
    }
    let cuts = [network.circularity, network.size_m2, network.colour];
    let mut out = [None; 3];
    for f in 0..3 {
        out[f] = fit_cut(&mut per[f], cuts[f].as_pair());
    }
    FittedThresholds {
        circularity: out[0],
        size_m2: out[1],
        colour: out[2],
    }
}

fn fit_cut(points: &mut [(f64, usize)], network: [f64; 2]) -> Option<FittedCut> {
    let mut present = [false; 3];
    for &(_, y) in points.iter() {
        present[y] = true;
    }
    if present.contains(&false) {
        return None;
    }
    points.sort_by(|a, b| a.0.total_cmp(&b.0));
    let n = points.len();
    // below[k][i]: points among the first i (lowest measured values) with true level k.
    let mut below = [
        vec![0usize; n + 1],
        vec![0usize; n + 1],
        vec![0usize; n + 1],
    ];
    for (i, &(_, y)) in points.iter().enumerate() {
        for (k, b) in below.iter_mut().enumerate() {
            b[i + 1] = b[i] + usize::from(k == y);
        }
    }
    // Cut positions: between distinct neighbouring values (or at either end).
    let positions: Vec<usize> = (0..=n)
        .filter(|&i| i == 0 || i == n || points[i - 1].0 < points[i].0)
        .collect();
    let value_at = |i: usize| -> f64 {
        match i {
            0 => points[0].0 - 1e-9,
            i if i == n => points[n - 1].0 + 1e-9,
            // Above the value below the cut and at most the one above it, so that the value
            // below stays below (`level` puts a value equal to a cut above it).
            i => {
                let (a, b) = (points[i - 1].0, points[i].0);
                let mid = a + 0.5 * (b - a);
                if mid > a {
                    mid
                } else {
                    b
                }
            }
        }
    };
    // Of equally good cuts, the one that moves least from the network's.
    let change =
        |i: usize, j: usize| (value_at(i) - network[0]).abs() + (value_at(j) - network[1]).abs();
    let mut best = (usize::MAX, 0, 0);
    for (a, &i) in positions.iter().enumerate() {
        for &j in &positions[a..] {
            // Low below i, medium in [i, j), high from j.
            let right = below[0][i] + (below[1][j] - below[1][i]) + (below[2][n] - below[2][j]);
            let misread = n - right;
            if misread < best.0 || (misread == best.0 && change(i, j) < change(best.1, best.2)) {
                best = (misread, i, j);
            }
        }
    }
    let network_cut = LevelThresholds::new(network[0], network[1]);
    let misread_at_network_levels = points
        .iter()
        .filter(|&&(m, y)| network_cut.level(m).index() != y)
        .count();
    Some(FittedCut {
        thresholds: [value_at(best.1), value_at(best.2)],
        misread: best.0,
        misread_at_network_levels,
        rocks: n,
    })
}

/// Pools the frames' confusion counts into [`CameraConfusion`].
pub(super) fn camera_confusion(images: &[ImageScore]) -> CameraConfusion {
    let mut counts = [[[0usize; 3]; 3]; 3];
    for s in images {
        for (f, feature) in s.whole_feature_confusion.iter().enumerate() {
            for (t, row) in feature.iter().enumerate() {
                for (d, c) in row.iter().enumerate() {
                    counts[f][t][d] += c;
                }
            }
        }
    }
    let mut confusion = [[[1.0 / 3.0; 3]; 3]; 3];
    let mut support = [[0usize; 3]; 3];
    for f in 0..3 {
        for t in 0..3 {
            let total: usize = counts[f][t].iter().sum();
            support[f][t] = total;
            if total > 0 {
                for d in 0..3 {
                    confusion[f][t][d] = counts[f][t][d] as f64 / total as f64;
                }
            }
        }
    }
    let whole: usize = images.iter().map(|s| s.whole_rocks).sum();
    let mut centred = [[[0usize; 2]; 3]; 3];
    for s in images {
        for (f, feature) in s.whole_detection.iter().enumerate() {
            for (t, [n, k]) in feature.iter().enumerate() {
                centred[f][t][0] += n;
                centred[f][t][1] += k;
            }
        }
    }
    let detection_support = centred.map(|feature| feature.map(|[n, _]| n));
    let any_centred = detection_support.iter().flatten().any(|&n| n > 0);
    // A level without rocks takes its feature's pooled rate.
    let detection = any_centred.then(|| {
        centred.map(|feature| {
            let (n, k) = feature.iter().fold((0, 0), |(n, k), [a, b]| (n + a, k + b));
            feature.map(|[a, b]| if a > 0 { ratio(b, a) } else { ratio(k, n) })
        })
    });
    CameraConfusion {
        confusion,
        support,
        detected_rocks_per_frame: whole as f64 / images.len().max(1) as f64,
        detection,
        detection_support,
    }
}
