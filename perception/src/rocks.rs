//! Rock instances from the rock mask, their features, and where they are on the ground.

use hal::{CameraModel, FeatureLevels, FeatureThresholds, Pose2};
use opencv::core::{Mat, Point, Scalar, Vector, CV_16U};
use opencv::imgproc;
use opencv::prelude::*;
use serde::{Deserialize, Serialize};

use crate::descriptors::luma;
use crate::error::{CvContext as _, PerceptionError};

/// Bins of the per-rock brightness histogram over normalised intensity `[0, 4)`.
const BRIGHTNESS_BINS: usize = 512;
const BRIGHTNESS_BINS_PER_UNIT: f32 = 128.0;

/// Kulpa's correction of an 8-connected chain length to an unbiased perimeter estimate.
const KULPA: f64 = 0.948;

/// The raw features of a rock as perception measures them, in the simulator's units. The brightness is
/// estimated as the median luma of the rock's pixels relative to the ground around them (after
/// removing the lighting) times the ground's albedo ([`crate::RockConfig::ground_albedo`]); the
/// area is the pixels times the ground sampling distance squared.
pub use hal::RockFeatures;

/// An axis-aligned box of pixels.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct PixelBox {
    /// Left column.
    pub u0: u32,
    /// Top row.
    pub v0: u32,
    /// Width, pixels.
    pub width: u32,
    /// Height, pixels.
    pub height: u32,
}

/// One rock found in a frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RockDetection {
    /// Centroid in image coordinates (`u` right, `v` down, pixel centres at `+0.5`), the
    /// convention of [`hal::CameraModel::pixel_to_world`].
    pub centroid_px: (f64, f64),
    /// Area, pixels of the frame.
    pub area_px: f64,
    /// Length of the outline, pixels (Kulpa-corrected chain length).
    pub perimeter_px: f64,
    /// Bounding box of the rock's mask.
    pub mask_bbox: PixelBox,
    /// True when the rock touches the frame's edge: it is cut off, so its size and shape are
    /// those of the visible part only.
    pub touches_border: bool,
    /// Raw features.
    pub features: RockFeatures,
    /// Discretised features.
    pub levels: FeatureLevels,
}

/// The ground points, in the world frame, under the centroids of rocks seen by `camera` from a
/// rover at `pose`.
pub fn rock_ground_positions(
    rocks: &[RockDetection],
    camera: &CameraModel,
    pose: Pose2,
) -> Vec<(f64, f64)> {
    rocks
        .iter()
        .map(|r| camera.pixel_to_world(pose, r.centroid_px.0, r.centroid_px.1))
        .collect()
}

/// What rock features are measured with.
pub(crate) struct Measure<'a> {
    /// The frame, BGR.
    pub bgr: &'a [u8],
    /// The superpixel labels of the working image.
    pub labels: &'a [u32],
    /// The luma gain of each superpixel (see `descriptors::Descriptors::gain`).
    pub gain: &'a [f32],
    /// Working-image width and height.
    pub work: (usize, usize),
    /// Normalised luma of bare ground.
    pub ground_level: f32,
    /// Albedo (luma) of bare ground.
    pub ground_albedo: f64,
    /// Metres per pixel.
    pub ground_sampling_m: f64,
    /// Smallest rock kept, pixels.
    pub min_area_px: u32,
    /// Largest rock kept, square metres.
    pub max_area_m2: f64,
    /// A region smaller than this share of the frame's largest region is not kept.
    pub min_share_of_largest: f64,
    /// A region larger than this share of the frame is not kept.
    pub max_frame_share: f64,
    /// Feature thresholds.
    pub thresholds: &'a FeatureThresholds,
}

/// Rock instances of a full-resolution 0/255 mask: each outer outline, filled (so holes of
/// misclassified superpixels inside a rock close), is one rock. Returns the rocks, sorted top to
/// bottom and left to right, and the instance label image (0 background, `k` for `rocks[k-1]`).
pub(crate) fn instances(
    mask: &(impl opencv::core::ToInputArray + MatTraitConst),
    m: &Measure<'_>,
) -> Result<(Vec<RockDetection>, Vec<u16>), PerceptionError> {
    let (w, h) = (mask.cols(), mask.rows());
    let mut contours = Vector::<Vector<Point>>::new();
    imgproc::find_contours_def(
        mask,
        &mut contours,
        imgproc::RETR_EXTERNAL,
        imgproc::CHAIN_APPROX_NONE,
    )
    .cv("rock outlines")?;
    let mut filled =
        Mat::new_rows_cols_with_default(h, w, CV_16U, Scalar::all(0.0)).cv("rock labels")?;
    // At most 65535 outlines are told apart; a frame has tens of rocks.
    let n = contours.len().min(usize::from(u16::MAX));
    for k in 0..n {
        imgproc::draw_contours(
            &mut filled,
            &contours,
            k as i32,
            Scalar::all((k + 1) as f64),
            imgproc::FILLED,
            imgproc::LINE_8,
            &opencv::core::no_array(),
            0,
            Point::new(0, 0),
        )
        .cv("rock fill")?;
    }
    let labels = filled.data_typed::<u16>().cv("rock labels")?;
    let (w, h) = (w as usize, h as usize);
    let mut acc = vec![Acc::new(); n + 1];
    for y in 0..h {
        for x in 0..w {
            let l = usize::from(labels[y * w + x]);
            if l == 0 {
                continue;
            }
            let a = &mut acc[l];
            a.count += 1;
            a.sx += x as f64;
            a.sy += y as f64;
            a.u0 = a.u0.min(x);
            a.v0 = a.v0.min(y);
            a.u1 = a.u1.max(x);
            a.v1 = a.v1.max(y);
        }
    }
    let mut rocks: Vec<(usize, RockDetection)> = Vec::new();
    let frame_px = (w * h) as f64;
    let largest = acc[1..]
        .iter()
        .map(|a| a.count)
        .filter(|&c| (c as f64) <= m.max_frame_share * frame_px)
        .max()
        .unwrap_or(0) as f64;
    for k in 0..n {
        let a = &acc[k + 1];
        let area_m2 = a.count as f64 * m.ground_sampling_m * m.ground_sampling_m;
        let count = a.count as f64;
        if a.count < u64::from(m.min_area_px.max(1))
            || area_m2 > m.max_area_m2
            || count > m.max_frame_share * frame_px
            || count < m.min_share_of_largest * largest
        {
            continue;
        }
        let contour = contours.get(k).cv("rock outline")?;
        let chain = imgproc::arc_length(&contour, true).cv("rock perimeter")?;
        let polygon = imgproc::contour_area(&contour, false).cv("rock area")?;
        let perimeter = KULPA * chain;
        let circularity = if perimeter > 0.0 {
            (4.0 * std::f64::consts::PI * polygon / (perimeter * perimeter)).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let count = a.count as f64;
        // The median, not the mean: a rock's own dark side and its darkened outline pull the
        // mean below its albedo.
        let median = median_brightness(labels, (k + 1) as u16, a, w, h, m);
        let relative = median / f64::from(m.ground_level.max(1e-6));
        let features = RockFeatures {
            circularity,
            area_m2,
            colour: relative * m.ground_albedo,
        };
        rocks.push((
            k + 1,
            RockDetection {
                centroid_px: (a.sx / count + 0.5, a.sy / count + 0.5),
                area_px: count,
                perimeter_px: perimeter,
                mask_bbox: PixelBox {
                    u0: a.u0 as u32,
                    v0: a.v0 as u32,
                    width: (a.u1 - a.u0 + 1) as u32,
                    height: (a.v1 - a.v0 + 1) as u32,
                },
                touches_border: a.u0 == 0 || a.v0 == 0 || a.u1 + 1 == w || a.v1 + 1 == h,
                levels: features.levels(m.thresholds),
                features,
            },
        ));
    }
    rocks.sort_by(|(_, a), (_, b)| {
        (a.centroid_px.1, a.centroid_px.0)
            .partial_cmp(&(b.centroid_px.1, b.centroid_px.0))
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    let mut relabel = vec![0u16; n + 1];
    for (new, (old, _)) in rocks.iter().enumerate() {
        relabel[*old] = (new + 1) as u16;
    }
    let out = labels.iter().map(|&l| relabel[usize::from(l)]).collect();
    Ok((rocks.into_iter().map(|(_, r)| r).collect(), out))
}

/// The median normalised luma of the pixels of label `label` (within its bounding box).
fn median_brightness(
    labels: &[u16],
    label: u16,
    a: &Acc,
    w: usize,
    h: usize,
    m: &Measure<'_>,
) -> f64 {
    let (ww, wh) = m.work;
    let mut hist = [0u32; BRIGHTNESS_BINS];
    for y in a.v0..=a.v1 {
        let wy = (y * wh / h).min(wh - 1);
        for x in a.u0..=a.u1 {
            if labels[y * w + x] != label {
                continue;
            }
            let p = (y * w + x) * 3;
            let wx = (x * ww / w).min(ww - 1);
            let gain = m.gain[m.labels[wy * ww + wx] as usize];
            let b = luma(&m.bgr[p..p + 3]) * gain;
            hist[((b * BRIGHTNESS_BINS_PER_UNIT) as usize).min(BRIGHTNESS_BINS - 1)] += 1;
        }
    }
    let half = a.count.div_ceil(2);
    let mut seen = 0u64;
    let bin = hist
        .iter()
        .position(|&c| {
            seen += u64::from(c);
            seen >= half
        })
        .unwrap_or(0);
    (bin as f64 + 0.5) / f64::from(BRIGHTNESS_BINS_PER_UNIT)
}

#[derive(Debug, Clone, Copy)]
struct Acc {
    count: u64,
    sx: f64,
    sy: f64,
    u0: usize,
    v0: usize,
    u1: usize,
    v1: usize,
}

impl Acc {
    fn new() -> Self {
        Self {
            count: 0,
            sx: 0.0,
            sy: 0.0,
            u0: usize::MAX,
            v0: usize::MAX,
            u1: 0,
            v1: 0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use hal::Level;

    fn disc_mask(w: i32, h: i32, discs: &[(f64, f64, f64)]) -> Mat {
        let mut m =
            Mat::new_rows_cols_with_default(h, w, opencv::core::CV_8U, Scalar::all(0.0)).unwrap();
        for y in 0..h {
            for x in 0..w {
                for &(cx, cy, r) in discs {
                    let (dx, dy) = (f64::from(x) + 0.5 - cx, f64::from(y) + 0.5 - cy);
                    if dx * dx + dy * dy <= r * r {
                        *m.at_2d_mut::<u8>(y, x).unwrap() = 255;
                    }
                }
            }
        }
        m
    }

    #[test]
    fn a_disc_and_a_bar_have_the_circularity_area_and_centroid_of_their_geometry() {
        let (w, h) = (200, 120);
        let mut mask = disc_mask(w, h, &[(60.0, 50.0, 30.0)]);
        // A 100 x 10 bar: circularity 4 pi 1000 / 220^2 = 0.2596.
        for y in 100..110 {
            for x in 90..190 {
                *mask.at_2d_mut::<u8>(y, x).unwrap() = 255;
            }
        }
        let bgr = vec![100u8; (w * h * 3) as usize];
        let t = FeatureThresholds::default();
        // Half-resolution superpixels (all one) whose gain makes the grey 100 twice the
        // ground's level of 0.5.
        let labels = vec![0u32; (w * h / 4) as usize];
        let gain = vec![0.01f32];
        let m = Measure {
            bgr: &bgr,
            labels: &labels,
            gain: &gain,
            work: ((w / 2) as usize, (h / 2) as usize),
            ground_level: 0.5,
            ground_albedo: 0.3,
            ground_sampling_m: 0.001,
            min_area_px: 10,
            max_area_m2: f64::INFINITY,
            min_share_of_largest: 0.0,
            max_frame_share: 1.0,
            thresholds: &t,
        };
        let (rocks, labels) = instances(&mask, &m).unwrap();
        assert_eq!(rocks.len(), 2);
        let disc = &rocks[0];
        assert!(
            (disc.centroid_px.0 - 60.0).abs() < 0.05,
            "{:?}",
            disc.centroid_px
        );
        assert!(
            (disc.centroid_px.1 - 50.0).abs() < 0.05,
            "{:?}",
            disc.centroid_px
        );
        let area = std::f64::consts::PI * 900.0;
        assert!(
            (disc.area_px - area).abs() / area < 0.01,
            "{}",
            disc.area_px
        );
        assert!((disc.features.area_m2 - disc.area_px * 1e-6).abs() < 1e-12);
        assert!(
            disc.features.circularity > 0.95,
            "{}",
            disc.features.circularity
        );
        assert_eq!(disc.levels.circularity, Level::High);
        let bar = &rocks[1];
        assert_eq!(bar.area_px, 1000.0);
        assert!(
            (bar.features.circularity - 0.2596).abs() < 0.03,
            "{}",
            bar.features.circularity
        );
        // The median comes from a histogram: exact to half a bin, scaled by albedo / ground.
        let half_bin = 0.5 / f64::from(BRIGHTNESS_BINS_PER_UNIT) * 0.3 / 0.5;
        assert!(
            (bar.features.colour - 0.6).abs() <= half_bin + 1e-9,
            "{}",
            bar.features.colour
        );
        assert_eq!(labels.iter().filter(|&&l| l == 2).count(), 1000);
        assert!(!bar.touches_border);

        // With the largest rock at 0.002 m^2, the disc (0.0028 m^2) is ground: not reported,
        // its pixels unlabelled; the bar (0.001 m^2) stays.
        let m = Measure {
            max_area_m2: 0.002,
            min_share_of_largest: 0.0,
            max_frame_share: 1.0,
            ..m
        };
        let (rocks, labels) = instances(&mask, &m).unwrap();
        assert_eq!(rocks.len(), 1);
        assert_eq!(rocks[0].area_px, 1000.0);
        assert_eq!(labels.iter().filter(|&&l| l != 0).count(), 1000);
    }

    #[test]
    fn ground_positions_follow_the_camera_geometry() {
        let camera = CameraModel {
            width: 640,
            height: 480,
            ground_sampling_m: 0.001,
            centre_x_m: 0.5,
            centre_y_m: 0.0,
        };
        let rock = |u: f64, v: f64| RockDetection {
            centroid_px: (u, v),
            area_px: 1.0,
            perimeter_px: 1.0,
            mask_bbox: PixelBox {
                u0: 0,
                v0: 0,
                width: 1,
                height: 1,
            },
            touches_border: false,
            features: RockFeatures {
                circularity: 1.0,
                area_m2: 1e-6,
                colour: 0.4,
            },
            levels: FeatureLevels {
                circularity: Level::High,
                size: Level::Low,
                colour: Level::Medium,
            },
        };
        // A rock at the image centre and one 100 px above and 40 px left of it, seen from a
        // rover at (1, 2) facing +y: forward is +y, left is -x in the world.
        let rocks = [rock(320.0, 240.0), rock(280.0, 140.0)];
        let pose = Pose2::new(1.0, 2.0, std::f64::consts::FRAC_PI_2);
        let p = rock_ground_positions(&rocks, &camera, pose);
        assert!(
            (p[0].0 - 1.0).abs() < 1e-12 && (p[0].1 - 2.5).abs() < 1e-12,
            "{p:?}"
        );
        // 0.1 m farther forward (+y) and 0.04 m farther left (-x).
        assert!(
            (p[1].0 - 0.96).abs() < 1e-12 && (p[1].1 - 2.6).abs() < 1e-12,
            "{p:?}"
        );
    }
}
