//! Evaluation of the segmentation on labelled images.
//!
//! # The labelled-set layout
//!
//! A labelled set is a folder of files side by side:
//!
//! ```text
//! DIR/
//!   ground.png          optional: a frame of bare ground, the training image for every frame
//!   NAME.png            a frame (also .jpg, .jpeg, .bmp, .tif, .tiff), any NAME but `ground`
//!   NAME.mask.png       its rock mask: 8-bit grey, the size of the frame, 0 for ground and a
//!                       value k > 0 for the pixels of rock k (a plain 0/255 mask works too:
//!                       each 8-connected region of one value is one rock)
//!   NAME.rocks.json     optional: the rocks' true features, by mask value:
//!                       {"rocks": [{"label": 1, "circularity": 0.81, "area_m2": 0.0021,
//!                                   "colour": 0.41}, ...]} (the units of `RockFeatures`)
//! ```
//!
//! Rocks without an entry in `NAME.rocks.json` get the features measured on their true mask with
//! the same functions and illumination model as detections, so feature accuracy then measures
//! only the effect of segmentation errors.
//!
//! # The measures
//!
//! - Pixel IoU: rock pixels detected and true over rock pixels detected or true, pooled over all
//!   frames (the mean of per-frame IoUs is reported too).
//! - Rock-level precision and recall: a detection matches a true rock when its centroid is
//!   within half the rock's equivalent radius `sqrt(A / pi)` (at least 5 pixels) of the rock's
//!   centroid; pairs are matched one to one, closest first. Precision is matches over
//!   detections, recall matches over true rocks (1 when there are none).
//! - Feature-level accuracy: over matched pairs, the fraction whose discretised circularity,
//!   size and colour equal the true rock's levels. True features from `NAME.rocks.json` are cut
//!   at the network's levels ([`FeatureThresholds::default`]), detections at the segmenter's
//!   `feature_thresholds`: a camera whose measurements are biased (rendered shading darkens
//!   rocks, a lens blurs outlines) reads the network's levels once those thresholds are
//!   calibrated, and [`fit_thresholds`] finds the calibration from the labelled rocks.

use std::path::{Path, PathBuf};
use std::time::Instant;

use hal::{CameraModel, FeatureLevels, FeatureThresholds, Frame, PixelEncoding};
use serde::{Deserialize, Serialize};

use crate::config::PerceptionConfig;
use crate::error::PerceptionError;
use crate::raster::{check_colour_frame, read_frame};
use crate::rocks::RockFeatures;
use crate::segmenter::{RockSegmenter, Segmentation};

mod summary;
pub use summary::{
    fit_thresholds, summarise, CameraConfusion, EvalReport, FeatureAccuracy, FittedCut,
    FittedThresholds,
};

/// One frame of a labelled set and its label files.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LabelledImage {
    /// The frame's file name without its extension.
    pub name: String,
    /// The frame.
    pub image: PathBuf,
    /// Its rock mask.
    pub mask: PathBuf,
    /// Its rocks' features, if given.
    pub rocks: Option<PathBuf>,
}

/// A labelled set: the frames, their labels and an optional training frame of bare ground.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LabelledSet {
    /// The folder.
    pub dir: PathBuf,
    /// `ground.*`, if present.
    pub ground: Option<PathBuf>,
    /// The frames, sorted by name.
    pub images: Vec<LabelledImage>,
}

const IMAGE_EXTENSIONS: [&str; 6] = ["png", "jpg", "jpeg", "bmp", "tif", "tiff"];

impl LabelledSet {
    /// Lists a labelled set; every frame must have its mask.
    pub fn open(dir: &Path) -> Result<Self, PerceptionError> {
        let entries = std::fs::read_dir(dir).map_err(|error| PerceptionError::Io {
            path: dir.to_path_buf(),
            error,
        })?;
        let mut names: Vec<String> = Vec::new();
        for entry in entries {
            let entry = entry.map_err(|error| PerceptionError::Io {
                path: dir.to_path_buf(),
                error,
            })?;
            if let Some(name) = entry.file_name().to_str() {
                names.push(name.to_string());
            }
        }
        names.sort();
        let mut ground = None;
        let mut images = Vec::new();
        for file in &names {
            if file.ends_with(".mask.png") || file.ends_with(".rocks.json") {
                continue;
            }
            let Some((stem, ext)) = file.rsplit_once('.') else {
                continue;
            };
            if !IMAGE_EXTENSIONS.contains(&ext.to_ascii_lowercase().as_str()) {
                continue;
            }
            if stem == "ground" {
                ground = Some(dir.join(file));
                continue;
            }
            let mask = format!("{stem}.mask.png");
            if !names.contains(&mask) {
                return Err(PerceptionError::Dataset {
                    path: dir.join(file),
                    detail: format!("frame without its mask {mask}"),
                });
            }
            let rocks = format!("{stem}.rocks.json");
            images.push(LabelledImage {
                name: stem.to_string(),
                image: dir.join(file),
                mask: dir.join(mask),
                rocks: names.contains(&rocks).then(|| dir.join(rocks)),
            });
        }
        if images.is_empty() {
            return Err(PerceptionError::Dataset {
                path: dir.to_path_buf(),
                detail: "no labelled frames (NAME.png with NAME.mask.png)".to_string(),
            });
        }
        Ok(Self {
            dir: dir.to_path_buf(),
            ground,
            images,
        })
    }
}

/// The contents of a `NAME.rocks.json` file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RockLabels {
    /// The rocks.
    pub rocks: Vec<LabelledRock>,
}

/// The true features of the rock(s) of one mask value.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LabelledRock {
    /// The mask value.
    pub label: u8,
    /// `4 pi A / P^2`.
    pub circularity: f64,
    /// Area on the ground, square metres.
    pub area_m2: f64,
    /// Brightness (Rec. 601 luma of the albedo).
    pub colour: f64,
    /// Whether the rock lies wholly inside the frame (absent: it does). A rock cut by the
    /// border keeps its true features here, but is measured on its mask, as a detection of it
    /// would be.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub whole: Option<bool>,
    /// The rock's true centre in image coordinates, even where the frame cuts it (absent:
    /// unknown). With it, [`CameraConfusion::detection`] can count which rocks whose centre
    /// the frame shows a mission registers.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub centre_px: Option<[f64; 2]>,
}

/// A true rock of a labelled frame.
#[derive(Debug, Clone, PartialEq)]
pub struct TruthRock {
    /// Its mask value.
    pub label: u8,
    /// Centroid, image coordinates (pixel centres at `+0.5`).
    pub centroid_px: (f64, f64),
    /// Area, pixels.
    pub area_px: f64,
    /// Its features.
    pub features: RockFeatures,
    /// Its discretised features.
    pub levels: FeatureLevels,
    /// True when its features come from the set's labels, false when they were measured on
    /// the true mask.
    pub labelled: bool,
    /// The discretised true features from the labels, whole or cut, at the network's levels.
    pub true_levels: Option<FeatureLevels>,
    /// Whether the labels put its true centre inside the frame (`None`: they give no centre).
    pub centre_in_frame: Option<bool>,
}

/// The true rocks of a mask of a segmented frame (one byte per pixel, 0 for ground), with the
/// features of `labels` where given and measured on the mask, as detections are, otherwise.
/// Given features are cut into levels at the network's thresholds
/// ([`FeatureThresholds::default`]); measured ones at `thresholds`, the detections' own.
pub fn truth_rocks(
    segmentation: &Segmentation,
    frame: &Frame,
    mask: &[u8],
    labels: Option<&RockLabels>,
    thresholds: &FeatureThresholds,
) -> Result<Vec<TruthRock>, PerceptionError> {
    let mut present = [false; 256];
    for &v in mask {
        present[usize::from(v)] = true;
    }
    let mut out = Vec::new();
    let mut single = vec![0u8; mask.len()];
    for value in 1..=255u8 {
        if !present[usize::from(value)] {
            continue;
        }
        for (s, &m) in single.iter_mut().zip(mask) {
            *s = u8::from(m == value);
        }
        let rocks = segmentation.measure_mask(frame, &single)?;
        let given = labels.and_then(|l| l.rocks.iter().find(|r| r.label == value));
        for rock in rocks {
            // True features are cut at the network's levels; features measured on the true
            // mask share the detections' measurement and so their thresholds.
            let labelled_features = given.map(|g| RockFeatures {
                circularity: g.circularity,
                area_m2: g.area_m2,
                colour: g.colour,
            });
            let true_levels = labelled_features.map(|f| f.levels(&FeatureThresholds::default()));
            let (features, levels, labelled) = match (given, labelled_features, true_levels) {
                (Some(g), Some(f), Some(levels)) if g.whole != Some(false) => (f, levels, true),
                _ => (rock.features, rock.features.levels(thresholds), false),
            };
            let centre_in_frame = given.and_then(|g| g.centre_px).map(|[u, v]| {
                (0.0..f64::from(frame.width)).contains(&u)
                    && (0.0..f64::from(frame.height)).contains(&v)
            });
            out.push(TruthRock {
                label: value,
                centroid_px: rock.centroid_px,
                area_px: rock.area_px,
                levels,
                features,
                labelled,
                true_levels,
                centre_in_frame,
            });
        }
    }
    Ok(out)
}

/// The raw features of a true rock and of the detection matched to it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FeaturePair {
    /// The rock's true features.
    pub truth: RockFeatures,
    /// The features measured on the detection.
    pub measured: RockFeatures,
}

/// How one frame was segmented against its labels.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ImageScore {
    /// The frame's name.
    pub name: String,
    /// Pixels both detected and true rock.
    pub intersection_px: u64,
    /// Pixels detected or true rock.
    pub union_px: u64,
    /// True rocks.
    pub truth_rocks: usize,
    /// Detected rocks.
    pub detected_rocks: usize,
    /// Matched pairs.
    pub matched: usize,
    /// Matched pairs whose circularity, size and colour levels agree.
    pub feature_agreements: [usize; 3],
    /// Per feature (circularity, size, colour), matched pairs counted at
    /// `[true level][detected level]`.
    #[serde(default)]
    pub feature_confusion: [[[usize; 3]; 3]; 3],
    /// Detected rocks wholly inside the frame: the ones a mission registers (it drops rocks cut
    /// by the frame's border, whose outline and size are not those of the rock).
    #[serde(default)]
    pub whole_rocks: usize,
    /// As `feature_confusion`, over the matched pairs whose detected rock is whole.
    #[serde(default)]
    pub whole_feature_confusion: [[[usize; 3]; 3]; 3],
    /// Per feature and true level, `[rocks whose true centre is in the frame, of those the
    /// ones matched to a whole detection]`; zero where the labels give no centres.
    #[serde(default)]
    pub whole_detection: [[[usize; 2]; 3]; 3],
    /// The raw features of each matched pair whose detected rock is whole and whose true rock
    /// is labelled, true and measured: what [`fit_thresholds`] calibrates the camera's level
    /// thresholds on.
    #[serde(default)]
    pub whole_pairs: Vec<FeaturePair>,
    /// Time to segment the frame, milliseconds.
    pub detect_ms: f64,
}

impl ImageScore {
    /// Pixel IoU of the frame (1 when neither mask has a rock pixel).
    pub fn iou(&self) -> f64 {
        if self.union_px == 0 {
            1.0
        } else {
            self.intersection_px as f64 / self.union_px as f64
        }
    }
}

/// Segments a frame and scores it against its true mask (one byte per pixel: 0 ground, `k`
/// rock `k`) and, if given, its rocks' true features.
pub fn score_frame(
    segmenter: &RockSegmenter,
    name: &str,
    frame: &Frame,
    camera: &CameraModel,
    mask: &[u8],
    labels: Option<&RockLabels>,
) -> Result<ImageScore, PerceptionError> {
    let start = Instant::now();
    let seg = segmenter.detect(frame, camera)?;
    let detect_ms = start.elapsed().as_secs_f64() * 1e3;
    if mask.len() != seg.rock_labels.len() {
        return Err(PerceptionError::InvalidFrame {
            detail: format!(
                "a mask of {} pixels for a frame of {}",
                mask.len(),
                seg.rock_labels.len()
            ),
        });
    }
    let truth = truth_rocks(
        &seg,
        frame,
        mask,
        labels,
        &segmenter.config().feature_thresholds,
    )?;
    let (mut intersection, mut union) = (0u64, 0u64);
    for (&t, &d) in mask.iter().zip(&seg.rock_labels) {
        let (t, d) = (t != 0, d != 0);
        intersection += u64::from(t && d);
        union += u64::from(t || d);
    }
    let mut pairs: Vec<(f64, usize, usize)> = Vec::new();
    for (ti, t) in truth.iter().enumerate() {
        let tolerance = (0.5 * (t.area_px / std::f64::consts::PI).sqrt()).max(5.0);
        for (di, d) in seg.rocks.iter().enumerate() {
            let dist = (t.centroid_px.0 - d.centroid_px.0).hypot(t.centroid_px.1 - d.centroid_px.1);
            if dist <= tolerance {
                pairs.push((dist, ti, di));
            }
        }
    }
    pairs.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut truth_used = vec![false; truth.len()];
    // Whether each true rock was matched to a detection wholly inside the frame.
    let mut truth_whole = vec![false; truth.len()];
    let mut det_used = vec![false; seg.rocks.len()];
    let mut matched = 0;
    let mut agreements = [0usize; 3];
    let mut confusion = [[[0usize; 3]; 3]; 3];
    let mut whole_confusion = [[[0usize; 3]; 3]; 3];
    let mut whole_pairs = Vec::new();
    for (_, ti, di) in pairs {
        if truth_used[ti] || det_used[di] {
            continue;
        }
        truth_used[ti] = true;
        det_used[di] = true;
        matched += 1;
        let (t, d) = (truth[ti].levels.as_array(), seg.rocks[di].levels.as_array());
        let whole = !seg.rocks[di].touches_border;
        truth_whole[ti] = whole;
        // Only labelled truth calibrates: features measured on the mask share the detections'
        // bias.
        if whole && truth[ti].labelled {
            whole_pairs.push(FeaturePair {
                truth: truth[ti].features,
                measured: seg.rocks[di].features,
            });
        }
        for f in 0..3 {
            agreements[f] += usize::from(t[f] == d[f]);
            confusion[f][t[f].index()][d[f].index()] += 1;
            if whole {
                whole_confusion[f][t[f].index()][d[f].index()] += 1;
            }
        }
    }
    // Per label (a rock the frame cuts may show as several pieces): centred in the frame, and
    // registered if any piece matched a whole detection.
    let mut by_label: std::collections::BTreeMap<u8, (FeatureLevels, bool)> =
        std::collections::BTreeMap::new();
    for (t, &whole) in truth.iter().zip(&truth_whole) {
        if let (Some(levels), Some(true)) = (t.true_levels, t.centre_in_frame) {
            by_label.entry(t.label).or_insert((levels, false)).1 |= whole;
        }
    }
    let mut whole_detection = [[[0usize; 2]; 3]; 3];
    for (levels, registered) in by_label.values() {
        for (f, level) in levels.as_array().iter().enumerate() {
            let cell = &mut whole_detection[f][level.index()];
            cell[0] += 1;
            cell[1] += usize::from(*registered);
        }
    }
    Ok(ImageScore {
        name: name.to_string(),
        intersection_px: intersection,
        union_px: union,
        truth_rocks: truth.len(),
        detected_rocks: seg.rocks.len(),
        matched,
        feature_agreements: agreements,
        feature_confusion: confusion,
        whole_rocks: seg.rocks.iter().filter(|r| !r.touches_border).count(),
        whole_feature_confusion: whole_confusion,
        whole_detection,
        whole_pairs,
        detect_ms,
    })
}

/// Reads the rock mask of a frame (8-bit grey, the frame's size).
pub fn read_mask(path: &Path, frame: &Frame) -> Result<Vec<u8>, PerceptionError> {
    let mask = read_frame(path)?;
    if mask.encoding != PixelEncoding::Mono8 {
        return Err(PerceptionError::WrongChannels {
            what: path.display().to_string(),
            found: mask.encoding.channels(),
            expected: "1 (an 8-bit grey mask)".to_string(),
        });
    }
    if (mask.width, mask.height) != (frame.width, frame.height) {
        return Err(PerceptionError::SizeMismatch {
            what: path.display().to_string(),
            expected_w: frame.width,
            expected_h: frame.height,
            found_w: mask.width,
            found_h: mask.height,
        });
    }
    Ok(mask.data)
}

fn read_labels(path: &Path) -> Result<RockLabels, PerceptionError> {
    let text = std::fs::read_to_string(path).map_err(|error| PerceptionError::Io {
        path: path.to_path_buf(),
        error,
    })?;
    serde_json::from_str(&text).map_err(|e| PerceptionError::Dataset {
        path: path.to_path_buf(),
        detail: e.to_string(),
    })
}

/// The camera of a labelled frame: its size, the given ground sampling distance, centred.
pub fn camera_for(frame: &Frame, ground_sampling_m: f64) -> CameraModel {
    CameraModel {
        width: frame.width,
        height: frame.height,
        ground_sampling_m,
        centre_x_m: 0.0,
        centre_y_m: 0.0,
    }
}

/// Reads and scores one frame of a labelled set.
pub fn score_image(
    segmenter: &RockSegmenter,
    image: &LabelledImage,
    ground_sampling_m: f64,
) -> Result<ImageScore, PerceptionError> {
    let frame = read_frame(&image.image)?;
    check_colour_frame(&frame, &image.image.display().to_string())?;
    let mask = read_mask(&image.mask, &frame)?;
    let labels = image.rocks.as_deref().map(read_labels).transpose()?;
    let camera = camera_for(&frame, ground_sampling_m);
    score_frame(
        segmenter,
        &image.name,
        &frame,
        &camera,
        &mask,
        labels.as_ref(),
    )
}

/// The segmenter of a labelled set: the configuration, trained on the set's `ground` frame if
/// it has one.
pub fn segmenter_for(
    set: &LabelledSet,
    config: PerceptionConfig,
) -> Result<RockSegmenter, PerceptionError> {
    let ground = set.ground.as_deref().map(read_frame).transpose()?;
    RockSegmenter::new(config, ground.as_ref())
}

/// Scores every frame of a labelled set.
pub fn evaluate(
    set: &LabelledSet,
    config: PerceptionConfig,
    ground_sampling_m: f64,
) -> Result<EvalReport, PerceptionError> {
    let segmenter = segmenter_for(set, config)?;
    let scores = set
        .images
        .iter()
        .map(|image| score_image(&segmenter, image, ground_sampling_m))
        .collect::<Result<Vec<_>, _>>()?;
    Ok(summarise(scores))
}

#[cfg(test)]
mod tests {
    use super::summary::camera_confusion;
    use super::*;
    use hal::LevelThresholds;

    fn pair(truth_colour: f64, measured_colour: f64) -> FeaturePair {
        let rock = |colour| RockFeatures {
            circularity: 0.8,
            area_m2: 5.0e-4,
            colour,
        };
        FeaturePair {
            truth: rock(truth_colour),
            measured: rock(measured_colour),
        }
    }

    #[test]
    fn a_camera_that_reads_rocks_darker_is_calibrated_by_the_fitted_thresholds() {
        // True brightness spread over the three levels of the network (0.38 / 0.52); the camera
        // measures 85% of it, so at the network's thresholds most medium and high rocks read a
        // level too dark.
        let pairs: Vec<FeaturePair> = (0..300)
            .map(|i| {
                let truth = 0.25 + 0.45 * f64::from(i) / 299.0;
                pair(truth, 0.85 * truth)
            })
            .collect();
        let fit = fit_thresholds(&pairs).colour.unwrap();
        assert_eq!(fit.misread, 0);
        assert!(fit.misread_at_network_levels > 100, "{fit:?}");
        let [low, high] = fit.thresholds;
        assert!((low - 0.85 * 0.38).abs() < 0.005, "{fit:?}");
        assert!((high - 0.85 * 0.52).abs() < 0.005, "{fit:?}");
        // Circularity and size read true: their fit keeps every rock right, but neither has
        // rocks at all three levels here, so neither is fitted.
        let fitted = fit_thresholds(&pairs);
        assert!(fitted.circularity.is_none() && fitted.size_m2.is_none());
    }

    #[test]
    fn the_fit_minimises_misreads_when_levels_overlap() {
        // Low rocks measured at 0.1..0.4, medium at 0.3..0.6, high at 0.5..0.9: some overlap is
        // unavoidable; the fit must still beat thresholds placed at either end.
        let mut pairs = Vec::new();
        for i in 0..100 {
            let u = f64::from(i) / 99.0;
            pairs.push(pair(0.30, 0.1 + 0.3 * u));
            pairs.push(pair(0.45, 0.3 + 0.3 * u));
            pairs.push(pair(0.60, 0.5 + 0.4 * u));
        }
        let fit = fit_thresholds(&pairs).colour.unwrap();
        assert!(fit.misread <= 60, "{fit:?}");
        let [low, high] = fit.thresholds;
        assert!(
            low > 0.3 && low < 0.41 && high > 0.5 && high < 0.61,
            "{fit:?}"
        );
        let cut = LevelThresholds::new(low, high);
        let wrong = pairs
            .iter()
            .filter(|p| {
                cut.level(p.measured.colour) != p.truth.levels(&FeatureThresholds::default()).colour
            })
            .count();
        assert_eq!(wrong, fit.misread);
    }

    #[test]
    fn tied_measurements_are_never_split_by_a_cut() {
        // Every measured value occurs twice, once for a rock of each of two adjacent levels: a
        // cut may not fall between equal values, so each pair costs one misread.
        let mut pairs = Vec::new();
        for i in 0..30 {
            let m = 0.2 + 0.01 * f64::from(i);
            pairs.push(pair(0.30, m));
            pairs.push(pair(0.45, m));
        }
        pairs.push(pair(0.60, 0.9));
        let fit = fit_thresholds(&pairs).colour.unwrap();
        assert_eq!(fit.misread, 30, "{fit:?}");
        let cut = LevelThresholds::new(fit.thresholds[0], fit.thresholds[1]);
        let wrong = pairs
            .iter()
            .filter(|p| {
                cut.level(p.measured.colour) != p.truth.levels(&FeatureThresholds::default()).colour
            })
            .count();
        assert_eq!(wrong, 30);
        // Nothing to fit on.
        assert_eq!(fit_thresholds(&[]), FittedThresholds::default());
        assert!(fit_thresholds(&[pair(f64::NAN, 0.3)]).colour.is_none());
    }

    #[test]
    fn the_camera_model_counts_only_whole_rocks() {
        let score = |detected, whole| ImageScore {
            name: String::new(),
            intersection_px: 0,
            union_px: 0,
            truth_rocks: detected,
            detected_rocks: detected,
            matched: 0,
            feature_agreements: [0; 3],
            feature_confusion: [[[5; 3]; 3]; 3],
            whole_rocks: whole,
            whole_feature_confusion: [[[0, 1, 0], [0, 1, 0], [0, 0, 1]]; 3],
            whole_detection: [[[0; 2]; 3]; 3],
            whole_pairs: Vec::new(),
            detect_ms: 0.0,
        };
        let cam = camera_confusion(&[score(6, 2), score(4, 3)]);
        assert!((cam.detected_rocks_per_frame - 2.5).abs() < 1e-12);
        // The confusion is that of the whole rocks, not of every matched one.
        assert_eq!(cam.confusion[0][0], [0.0, 1.0, 0.0]);
        assert_eq!(cam.support[2][2], 2);
        // Labels without centres give no detection rates.
        assert_eq!(cam.detection, None);

        // Two frames: size low 8 of 10 registered, medium 3 of 5, high none labelled (its rate
        // is the feature's pooled 11 of 15).
        let mut a = score(6, 2);
        a.whole_detection[1] = [[6, 5], [2, 1], [0, 0]];
        let mut b = score(4, 3);
        b.whole_detection[1] = [[4, 3], [3, 2], [0, 0]];
        let cam = camera_confusion(&[a, b]);
        let size = cam.detection.unwrap()[1];
        assert!((size[0] - 0.8).abs() < 1e-12);
        assert!((size[1] - 0.6).abs() < 1e-12);
        assert!((size[2] - 11.0 / 15.0).abs() < 1e-12);
        assert_eq!(cam.detection_support[1], [10, 5, 0]);
    }
}
