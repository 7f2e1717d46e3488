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
//!   size and colour equal the true rock's levels under the same thresholds.

use std::path::{Path, PathBuf};
use std::time::Instant;

use hal::{CameraModel, FeatureLevels, FeatureThresholds, Frame, PixelEncoding};
use serde::{Deserialize, Serialize};

use crate::config::PerceptionConfig;
use crate::error::PerceptionError;
use crate::raster::{check_colour_frame, read_frame};
use crate::rocks::RockFeatures;
use crate::segmenter::{RockSegmenter, Segmentation};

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
}

/// The true rocks of a mask of a segmented frame (one byte per pixel, 0 for ground), with the
/// features of `labels` where given and measured on the mask, as detections are, otherwise.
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
            let features = match given {
                Some(g) => RockFeatures {
                    circularity: g.circularity,
                    area_m2: g.area_m2,
                    colour: g.colour,
                },
                None => rock.features,
            };
            out.push(TruthRock {
                label: value,
                centroid_px: rock.centroid_px,
                area_px: rock.area_px,
                levels: features.levels(thresholds),
                features,
            });
        }
    }
    Ok(out)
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
    let mut det_used = vec![false; seg.rocks.len()];
    let mut matched = 0;
    let mut agreements = [0usize; 3];
    let mut confusion = [[[0usize; 3]; 3]; 3];
    for (_, ti, di) in pairs {
        if truth_used[ti] || det_used[di] {
            continue;
        }
        truth_used[ti] = true;
        det_used[di] = true;
        matched += 1;
        let (t, d) = (truth[ti].levels.as_array(), seg.rocks[di].levels.as_array());
        for f in 0..3 {
            agreements[f] += usize::from(t[f] == d[f]);
            confusion[f][t[f].index()][d[f].index()] += 1;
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

/// What the camera really delivers, as the planner's camera model needs it: per feature
/// (circularity, size, colour), `P(detected level | true level)` over matched rocks (rows with no
/// matched rock are uniform), and the mean number of rocks detected per frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CameraConfusion {
    /// Row-normalised confusion of each feature, `[feature][true][detected]`.
    pub confusion: [[[f64; 3]; 3]; 3],
    /// Matched rocks behind each feature's rows, `[feature][true]`.
    pub support: [[usize; 3]; 3],
    /// Mean detected rocks per frame (true and false detections alike).
    pub detected_rocks_per_frame: f64,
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
        mean_detect_ms: images.iter().map(|s| s.detect_ms).sum::<f64>() / n,
        images,
    }
}

/// Pools the frames' confusion counts into [`CameraConfusion`].
fn camera_confusion(images: &[ImageScore]) -> CameraConfusion {
    let mut counts = [[[0usize; 3]; 3]; 3];
    for s in images {
        for (f, feature) in s.feature_confusion.iter().enumerate() {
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
    let detected: usize = images.iter().map(|s| s.detected_rocks).sum();
    CameraConfusion {
        confusion,
        support,
        detected_rocks_per_frame: detected as f64 / images.len().max(1) as f64,
    }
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
