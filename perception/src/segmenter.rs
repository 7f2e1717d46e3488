//! The rock segmenter: superpixels, normalisation, descriptors, classification, rock instances.

use std::sync::Arc;

use hal::{CameraModel, FeatureThresholds, Frame};
use opencv::core::{Mat, Size, BORDER_DEFAULT};
use opencv::imgproc;
use opencv::prelude::*;

use crate::classify::{classify, GroundModel, SuperpixelClass};
use crate::config::{Classifier, PerceptionConfig, RockConfig};
use crate::descriptors::{describe, Descriptors};
use crate::error::{CvContext as _, PerceptionError};
use crate::learned::{self, builtin_model, CompiledModel, FeatureVector, SuperpixelModel};
use crate::raster::{bgr_mat, check_colour_frame};
use crate::rocks::{instances, Measure, RockDetection};
use crate::superpixel::{self, Superpixels};

/// The outcome of segmenting one frame.
#[derive(Debug, Clone)]
pub struct Segmentation {
    /// Frame width, pixels.
    pub width: u32,
    /// Frame height, pixels.
    pub height: u32,
    /// The rocks, top to bottom and left to right.
    pub rocks: Vec<RockDetection>,
    /// One label per frame pixel, row-major: 0 for no rock, `k` for `rocks[k - 1]`.
    pub rock_labels: Vec<u16>,
    /// The superpixels, on the working image (the frame shrunk by the configured downscale).
    pub superpixels: Superpixels,
    /// The class of every superpixel.
    pub classes: Vec<SuperpixelClass>,
    /// How features were measured, to measure other masks of the same frame alike.
    gain: Vec<f32>,
    ground_level: f32,
    ground_sampling_m: f64,
    rocks_config: RockConfig,
    thresholds: FeatureThresholds,
}

impl Segmentation {
    /// A 0/255 mask of the rock pixels of the frame.
    pub fn rock_mask(&self) -> Vec<u8> {
        self.rock_labels
            .iter()
            .map(|&l| if l > 0 { 255 } else { 0 })
            .collect()
    }

    /// A 0/255 mask of the frame pixels in superpixels classified as shadow.
    pub fn shadow_mask(&self) -> Vec<u8> {
        self.per_frame_pixel(|label| {
            if self.classes[label as usize] == SuperpixelClass::Shadow {
                255
            } else {
                0
            }
        })
    }

    /// A 0/255 mask of the superpixel boundaries, at the frame's resolution.
    pub fn boundary_mask(&self) -> Vec<u8> {
        let work = self.superpixels.boundary_mask();
        let (w, h) = (self.width as usize, self.height as usize);
        let (ww, wh) = (self.superpixels.width, self.superpixels.height);
        let mut out = vec![0u8; w * h];
        for y in 0..h {
            let wy = (y * wh / h).min(wh - 1);
            for x in 0..w {
                let wx = (x * ww / w).min(ww - 1);
                out[y * w + x] = work[wy * ww + wx];
            }
        }
        out
    }

    /// The rocks of another mask of the same frame (one byte per pixel, each 8-connected
    /// region of non-zero pixels one rock, no smoothing, no smallest size), measured exactly as
    /// detections are: under the same illumination model. Used to measure labelled rocks.
    pub fn measure_mask(
        &self,
        frame: &Frame,
        mask: &[u8],
    ) -> Result<Vec<RockDetection>, PerceptionError> {
        check_colour_frame(frame, "frame")?;
        if (frame.width, frame.height) != (self.width, self.height)
            || mask.len() != self.rock_labels.len()
        {
            return Err(PerceptionError::SizeMismatch {
                what: "the frame and mask (against their segmentation)".to_string(),
                expected_w: self.width,
                expected_h: self.height,
                found_w: frame.width,
                found_h: frame.height,
            });
        }
        let binary: Vec<u8> = mask.iter().map(|&m| if m != 0 { 255 } else { 0 }).collect();
        let mat =
            Mat::new_rows_cols_with_data::<u8>(self.height as i32, self.width as i32, &binary)
                .cv("mask")?;
        let bgr = bgr_mat(frame)?;
        let measure = Measure {
            bgr: bgr.data_bytes().cv("frame data")?,
            labels: &self.superpixels.labels,
            gain: &self.gain,
            work: (self.superpixels.width, self.superpixels.height),
            ground_level: self.ground_level,
            ground_albedo: self.rocks_config.ground_albedo,
            ground_sampling_m: self.ground_sampling_m,
            min_area_px: 1,
            max_area_m2: f64::INFINITY,
            min_share_of_largest: 0.0,
            max_frame_share: 1.0,
            thresholds: &self.thresholds,
        };
        Ok(instances(&mat, &measure)?.0)
    }

    /// Superpixels per class: ground, rock, shadow.
    pub fn class_counts(&self) -> [usize; 3] {
        let mut counts = [0usize; 3];
        for c in &self.classes {
            counts[*c as usize] += 1;
        }
        counts
    }

    fn per_frame_pixel(&self, f: impl Fn(u32) -> u8) -> Vec<u8> {
        let (w, h) = (self.width as usize, self.height as usize);
        let (ww, wh) = (self.superpixels.width, self.superpixels.height);
        let mut out = vec![0u8; w * h];
        for y in 0..h {
            let wy = (y * wh / h).min(wh - 1);
            for x in 0..w {
                let wx = (x * ww / w).min(ww - 1);
                out[y * w + x] = f(self.superpixels.labels[wy * ww + wx]);
            }
        }
        out
    }
}

/// The working image of a frame: BGR bytes and the smoothed Lab image SLIC runs on.
struct Working {
    full_bgr: Mat,
    bgr: Vec<u8>,
    lab: Mat,
    width: usize,
    height: usize,
}

/// Finds rocks in arm-camera frames. Built once from a configuration and, optionally, a frame of
/// bare ground to compare against; without one, each frame is compared with its own majority.
#[derive(Debug, Clone)]
pub struct RockSegmenter {
    config: PerceptionConfig,
    ground: Option<(GroundModel, u32, u32)>,
    learned: Option<Arc<CompiledModel>>,
}

/// The superpixels of one labelled frame as training samples.
#[derive(Debug, Clone, Default)]
pub struct TrainingSamples {
    /// The features of each superpixel.
    pub features: Vec<FeatureVector>,
    /// The fraction of each superpixel's pixels that the mask calls rock.
    pub rock_fraction: Vec<f32>,
    /// Each superpixel's pixels.
    pub pixels: Vec<u32>,
}

impl RockSegmenter {
    /// A segmenter; `ground` is a training frame of bare ground of the size of future frames.
    pub fn new(config: PerceptionConfig, ground: Option<&Frame>) -> Result<Self, PerceptionError> {
        config.validate()?;
        let learned = match (config.classifier, &config.model) {
            (Classifier::Thresholds, _) => None,
            (Classifier::Learned, Some(path)) => {
                Some(Arc::new(CompiledModel::new(SuperpixelModel::load(path)?)?))
            }
            (Classifier::Learned, None) => Some(builtin_model()?),
        };
        let mut segmenter = Self {
            config,
            ground: None,
            learned,
        };
        if let Some(frame) = ground {
            check_colour_frame(frame, "ground frame")?;
            let work = segmenter.prepare(frame)?;
            let c = &segmenter.config;
            let sp = superpixel::compute(&work.lab, work.width, work.height, &c.slic)?;
            let desc = describe(&work.bgr, &sp, &c.classify, c.slic.downscale)?;
            segmenter.ground = Some((GroundModel::from_training(&desc), frame.width, frame.height));
        }
        Ok(segmenter)
    }

    /// This segmenter with a learned superpixel classifier in place of the thresholds (the
    /// thresholds still tell shadow from ground among the superpixels it does not call rock).
    pub fn with_model(mut self, model: SuperpixelModel) -> Result<Self, PerceptionError> {
        self.learned = Some(Arc::new(CompiledModel::new(model)?));
        Ok(self)
    }

    /// The learned classifier in use, if any.
    pub fn model(&self) -> Option<&SuperpixelModel> {
        self.learned.as_deref().map(CompiledModel::model)
    }

    /// The superpixels of a frame as training samples against its rock mask (one byte per
    /// frame pixel, non-zero for rock).
    pub fn training_samples(
        &self,
        frame: &Frame,
        mask: &[u8],
    ) -> Result<TrainingSamples, PerceptionError> {
        check_colour_frame(frame, "frame")?;
        if mask.len() != frame.width as usize * frame.height as usize {
            return Err(PerceptionError::InvalidFrame {
                detail: format!(
                    "a mask of {} pixels for a frame of {}x{}",
                    mask.len(),
                    frame.width,
                    frame.height
                ),
            });
        }
        let (_, sp, desc, model) = self.describe_frame(frame)?;
        let features = learned::features(&desc, &model, sp.height);
        let mut rock = vec![0u32; sp.count];
        let mut pixels = vec![0u32; sp.count];
        let d = self.config.slic.downscale.max(1) as usize;
        let fw = frame.width as usize;
        for y in 0..sp.height {
            for x in 0..sp.width {
                let l = sp.labels[y * sp.width + x] as usize;
                let m = mask[(y * d).min(frame.height as usize - 1) * fw + (x * d).min(fw - 1)];
                pixels[l] += 1;
                rock[l] += u32::from(m != 0);
            }
        }
        let rock_fraction = rock
            .iter()
            .zip(&pixels)
            .map(|(&r, &p)| r as f32 / p.max(1) as f32)
            .collect();
        Ok(TrainingSamples {
            features,
            rock_fraction,
            pixels,
        })
    }

    /// Superpixels, descriptors and the ground model of a frame.
    fn describe_frame(
        &self,
        frame: &Frame,
    ) -> Result<(Working, Superpixels, Descriptors, GroundModel), PerceptionError> {
        let config = &self.config;
        let work = self.prepare(frame)?;
        let sp = superpixel::compute(&work.lab, work.width, work.height, &config.slic)?;
        let desc = describe(&work.bgr, &sp, &config.classify, config.slic.downscale)?;
        let own = GroundModel::self_calibrated(&desc, &config.classify);
        let model = match &self.ground {
            Some((trained, _, _)) => trained.recentred_on(&own),
            None => own,
        };
        Ok((work, sp, desc, model))
    }

    /// The configuration in use.
    pub fn config(&self) -> &PerceptionConfig {
        &self.config
    }

    /// True when a training frame of bare ground was given.
    pub fn has_ground_reference(&self) -> bool {
        self.ground.is_some()
    }

    /// The superpixel stage alone, on the working image of a frame.
    pub fn superpixels(&self, frame: &Frame) -> Result<Superpixels, PerceptionError> {
        let work = self.prepare(frame)?;
        superpixel::compute(&work.lab, work.width, work.height, &self.config.slic)
    }

    /// Segments a frame taken by `camera` (whose size must be the frame's).
    pub fn detect(
        &self,
        frame: &Frame,
        camera: &CameraModel,
    ) -> Result<Segmentation, PerceptionError> {
        check_colour_frame(frame, "frame")?;
        if (camera.width, camera.height) != (frame.width, frame.height) {
            return Err(PerceptionError::SizeMismatch {
                what: "the frame (against its camera model)".to_string(),
                expected_w: camera.width,
                expected_h: camera.height,
                found_w: frame.width,
                found_h: frame.height,
            });
        }
        if !(camera.ground_sampling_m.is_finite() && camera.ground_sampling_m > 0.0) {
            return Err(PerceptionError::InvalidConfig {
                key: "camera.ground_sampling_m".to_string(),
                detail: format!("{} is not a positive length", camera.ground_sampling_m),
            });
        }
        if let Some((_, w, h)) = &self.ground {
            if (*w, *h) != (frame.width, frame.height) {
                return Err(PerceptionError::SizeMismatch {
                    what: "the frame (against the ground training frame)".to_string(),
                    expected_w: *w,
                    expected_h: *h,
                    found_w: frame.width,
                    found_h: frame.height,
                });
            }
        }
        let config = &self.config;
        let (work, sp, desc, model) = self.describe_frame(frame)?;
        let classes = match &self.learned {
            // The model decides rock; of the rest, what the thresholds call shadow is shadow
            // (the neighbourhood vote only settles rock against ground, which is decided).
            Some(learned) => {
                let features = learned::features(&desc, &model, sp.height);
                learned
                    .rocks(&features)
                    .into_iter()
                    .zip(&desc.stats)
                    .map(|(rock, s)| {
                        if rock {
                            SuperpixelClass::Rock
                        } else if model.threshold_class(s, &config.classify)
                            == Some(SuperpixelClass::Shadow)
                        {
                            SuperpixelClass::Shadow
                        } else {
                            SuperpixelClass::Ground
                        }
                    })
                    .collect()
            }
            None => classify(&desc, &model, &config.classify),
        };
        let mask = rock_mask(
            &sp,
            &classes,
            frame.width,
            frame.height,
            config.rocks.outline_smoothing_px,
        )?;
        let measure = Measure {
            bgr: work.full_bgr.data_bytes().cv("frame data")?,
            labels: &sp.labels,
            gain: &desc.gain,
            work: (sp.width, sp.height),
            ground_level: model.ground_level(),
            ground_albedo: config.rocks.ground_albedo,
            ground_sampling_m: camera.ground_sampling_m,
            min_area_px: config.rocks.min_area_px,
            max_area_m2: config.rocks.max_area_m2,
            min_share_of_largest: config.rocks.min_share_of_largest,
            max_frame_share: config.rocks.max_frame_share,
            thresholds: &config.feature_thresholds,
        };
        let (rocks, rock_labels) = instances(&mask, &measure)?;
        Ok(Segmentation {
            width: frame.width,
            height: frame.height,
            rocks,
            rock_labels,
            superpixels: sp,
            classes,
            ground_level: model.ground_level(),
            gain: desc.gain,
            ground_sampling_m: camera.ground_sampling_m,
            rocks_config: config.rocks,
            thresholds: config.feature_thresholds,
        })
    }

    fn prepare(&self, frame: &Frame) -> Result<Working, PerceptionError> {
        let slic = &self.config.slic;
        let full_bgr = bgr_mat(frame)?;
        let d = slic.downscale.max(1);
        let width = (frame.width / d) as usize;
        let height = (frame.height / d) as usize;
        let min = slic.region_size_px as usize;
        if width < min || height < min {
            return Err(PerceptionError::InvalidFrame {
                detail: format!(
                    "{}x{} pixels is too small to segment: the working image ({width}x{height}) \
                     must be at least one superpixel ({min} pixels) on each side",
                    frame.width, frame.height
                ),
            });
        }
        let small = if d > 1 {
            let mut small = Mat::default();
            imgproc::resize(
                &full_bgr,
                &mut small,
                Size::new(width as i32, height as i32),
                0.0,
                0.0,
                imgproc::INTER_AREA,
            )
            .cv("downscaling")?;
            small
        } else {
            full_bgr.clone()
        };
        let mut blurred = Mat::default();
        imgproc::gaussian_blur(
            &small,
            &mut blurred,
            Size::new(3, 3),
            0.0,
            0.0,
            BORDER_DEFAULT,
        )
        .cv("smoothing")?;
        let mut lab = Mat::default();
        imgproc::cvt_color_def(&blurred, &mut lab, imgproc::COLOR_BGR2Lab).cv("Lab conversion")?;
        let bgr = small.data_bytes().cv("working image")?.to_vec();
        Ok(Working {
            full_bgr,
            bgr,
            lab,
            width,
            height,
        })
    }
}

/// The rock superpixels as a 0/255 mask at the frame's resolution, with outlines smoothed by a
/// Gaussian-like filter of standard deviation `smoothing_px` (frame pixels) and a threshold at
/// half: superpixel boundaries zig-zag at the pixel scale, which would inflate perimeters and
/// deflate circularity.
fn rock_mask(
    sp: &Superpixels,
    classes: &[SuperpixelClass],
    width: u32,
    height: u32,
    smoothing_px: f64,
) -> Result<Mat, PerceptionError> {
    let work: Vec<u8> = sp
        .labels
        .iter()
        .map(|&l| {
            if classes[l as usize] == SuperpixelClass::Rock {
                255
            } else {
                0
            }
        })
        .collect();
    let small = Mat::new_rows_cols_with_data::<u8>(sp.height as i32, sp.width as i32, &work)
        .cv("rock mask")?;
    let mut full = Mat::default();
    if sp.width == width as usize && sp.height == height as usize {
        small.copy_to(&mut full).cv("rock mask")?;
    } else {
        imgproc::resize(
            &small,
            &mut full,
            Size::new(width as i32, height as i32),
            0.0,
            0.0,
            imgproc::INTER_LINEAR,
        )
        .cv("rock mask upsampling")?;
    }
    // Two passes of a box filter whose width gives the Gaussian's variance: as smooth, and
    // cheaper at this size.
    let side = (((6.0 * smoothing_px * smoothing_px + 1.0).sqrt().round() as i32) | 1).max(1);
    let smooth = if smoothing_px > 0.0 && side > 1 {
        let mut once = Mat::default();
        let mut twice = Mat::default();
        imgproc::blur(
            &full,
            &mut once,
            Size::new(side, side),
            opencv::core::Point::new(-1, -1),
            BORDER_DEFAULT,
        )
        .cv("rock mask smoothing")?;
        imgproc::blur(
            &once,
            &mut twice,
            Size::new(side, side),
            opencv::core::Point::new(-1, -1),
            BORDER_DEFAULT,
        )
        .cv("rock mask smoothing")?;
        twice
    } else {
        full
    };
    let mut out = Mat::default();
    imgproc::threshold(&smooth, &mut out, 127.0, 255.0, imgproc::THRESH_BINARY)
        .cv("rock mask threshold")?;
    Ok(out)
}
