//! Settings of the perception pipeline, with the defaults the rover uses.
//!
//! Every struct deserialises from TOML or JSON with unknown keys rejected and missing keys taking
//! their defaults, so a configuration file names only what it changes.

use serde::{Deserialize, Serialize};

use hal::{FeatureThresholds, LevelThresholds};

use crate::error::PerceptionError;

/// Which implementation computes the superpixels.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SuperpixelBackend {
    /// OpenCV's `ximgproc::SuperpixelSLIC`: the reference.
    OpenCv,
    /// This crate's SLIC kernel in Rust (SLIC and SLICO only).
    Rust,
}

/// The SLIC variant (OpenCV's names).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SlicAlgorithm {
    /// SLIC with a fixed compactness (`ruler`).
    Slic,
    /// SLIC with a compactness adapted per superpixel (`ruler` is not used).
    Slico,
    /// Manifold SLIC (OpenCV backend only).
    Mslic,
}

/// The superpixel stage.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SlicConfig {
    /// The implementation.
    pub backend: SuperpixelBackend,
    /// The SLIC variant.
    pub algorithm: SlicAlgorithm,
    /// Average superpixel width, pixels of the working image.
    pub region_size_px: u32,
    /// Compactness of `slic` (larger: squarer superpixels); unused by `slico`.
    pub ruler: f32,
    /// Assignment / update iterations.
    pub iterations: u32,
    /// The pipeline works on the frame shrunk by this factor in width and height (1 = full
    /// resolution); rock masks and features are reported at the frame's resolution.
    pub downscale: u32,
}

impl SlicConfig {
    /// The reference: OpenCV SLICO at full resolution, 10-pixel regions (OpenCV's default),
    /// 10 iterations.
    pub fn reference() -> Self {
        Self {
            backend: SuperpixelBackend::OpenCv,
            algorithm: SlicAlgorithm::Slico,
            region_size_px: 10,
            ruler: 10.0,
            iterations: 10,
            downscale: 1,
        }
    }

    /// The rover's default: this crate's Rust SLICO kernel with the reference's resolution and
    /// regions, and 3 iterations (where the reference's segmentation quality already holds).
    pub fn fast() -> Self {
        Self {
            backend: SuperpixelBackend::Rust,
            iterations: 3,
            ..Self::reference()
        }
    }
}

impl Default for SlicConfig {
    fn default() -> Self {
        Self::fast()
    }
}

/// How superpixels are compared with bare ground and classified.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ClassifyConfig {
    /// Side of the cells over which the illumination is estimated, pixels of the frame.
    pub illumination_cell_px: u32,
    /// Standard deviation of the camera's noise, grey levels: removed from the texture, so that
    /// dark surfaces do not look grainier than they are (0 leaves the texture as measured).
    pub sensor_noise_std: f64,
    /// Canny hysteresis thresholds on the normalised intensity (bare ground at 128).
    pub canny_low: f64,
    /// The upper Canny threshold.
    pub canny_high: f64,
    /// A superpixel whose dissimilarity from ground (root sum of squared robust z-scores of its
    /// descriptors) reaches this is rock.
    pub rock_score_min: f64,
    /// A superpixel whose dissimilarity is at most this is ground; in between it is uncertain
    /// and its neighbours vote.
    pub ground_score_max: f64,
    /// A superpixel darker than ground whose dissimilarity in what a shadow does not change
    /// (fine-grain texture and chromaticity) is at most this is shadow ...
    pub shadow_score_max: f64,
    /// ... when darker than this fraction of ground's normalised intensity (ground otherwise).
    pub shadow_intensity_max: f64,
    /// Rounds of neighbourhood voting for uncertain superpixels (left-overs become ground).
    pub vote_rounds: u32,
}

impl Default for ClassifyConfig {
    fn default() -> Self {
        Self {
            illumination_cell_px: 80,
            sensor_noise_std: 3.0,
            canny_low: 30.0,
            canny_high: 60.0,
            rock_score_min: 6.0,
            ground_score_max: 3.5,
            shadow_score_max: 3.5,
            shadow_intensity_max: 0.85,
            vote_rounds: 3,
        }
    }
}

/// Which connected rock regions are reported.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RockConfig {
    /// Smallest rock reported, pixels of the frame.
    pub min_area_px: u32,
    /// Largest rock reported, square metres of ground (no limit by default: a physical cap
    /// silently dropped the large rocks of real frames; the learned classifier tells a change
    /// of terrain from a rock, and `max_frame_share` bounds what a rock can be).
    pub max_area_m2: f64,
    /// A region smaller than this share of the largest region of its frame is not a rock but
    /// a fragment of the classifier's noise: the rock population of a frame sets the scale,
    /// whatever the camera's resolution and distance (0 keeps all).
    pub min_share_of_largest: f64,
    /// A region covering more than this share of the frame is ground of another look, not a
    /// rock (1 keeps all).
    pub max_frame_share: f64,
    /// Standard deviation of the Gaussian that smooths rock outlines, pixels of the frame.
    pub outline_smoothing_px: f64,
    /// Rec. 601 luma of the bare ground's albedo, 0 to 1: a rock's colour is its brightness
    /// relative to the ground around it times this (the Mars Lab's sand is about 0.48).
    pub ground_albedo: f64,
}

impl Default for RockConfig {
    fn default() -> Self {
        Self {
            min_area_px: 200,
            max_area_m2: f64::INFINITY,
            min_share_of_largest: 0.02,
            max_frame_share: 0.9,
            outline_smoothing_px: 4.0,
            ground_albedo: 0.48,
        }
    }
}

/// How superpixels are told apart.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Classifier {
    /// Robust thresholds on the descriptors against a ground model, and a neighbourhood vote.
    Thresholds,
    /// A classifier learned from labelled frames (`continuum perceive train`): `model`, or the
    /// built-in one.
    Learned,
}

/// Everything the perception pipeline can be told.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PerceptionConfig {
    /// The superpixel stage.
    pub slic: SlicConfig,
    /// How superpixels are classified: `learned` (the default) or `thresholds`.
    pub classifier: Classifier,
    /// The model file of the `learned` classifier (JSON from `continuum perceive train`); none:
    /// the built-in model, trained on real Mastcam frames, the simulated lab's and the
    /// synthetic generator's (`docs/perception.md`).
    pub model: Option<std::path::PathBuf>,
    /// Superpixel classification.
    pub classify: ClassifyConfig,
    /// Rock instances.
    pub rocks: RockConfig,
    /// Discretisation of the measured rock features into the network's levels, calibrated for
    /// the simulated lab's camera (circularity 0.75 / 0.88, size as the network's, colour
    /// 0.33 / 0.45: the thresholds that misread fewest whole rocks of lab 7, `continuum perceive
    /// eval` on `sim labelled-set --seed 7`; the network's own 0.38 / 0.52 read most
    /// medium and high rocks one level darker, because shading darkens a rendered rock).
    pub feature_thresholds: FeatureThresholds,
    /// Discretisation of the UV blue-to-red ratio (1.52 and 2.16: the thresholds that misread
    /// fewest frames of the simulated lab, `cargo run --release --example lab_sensors`; the
    /// earlier 1.0 and 1.5 read almost every frame one level too high).
    pub uv_thresholds: LevelThresholds,
}

impl Default for PerceptionConfig {
    fn default() -> Self {
        Self {
            slic: SlicConfig::default(),
            classifier: Classifier::Learned,
            model: None,
            classify: ClassifyConfig::default(),
            rocks: RockConfig::default(),
            feature_thresholds: FeatureThresholds {
                circularity: LevelThresholds::new(0.75, 0.88),
                colour: LevelThresholds::new(0.33, 0.45),
                ..FeatureThresholds::default()
            },
            uv_thresholds: LevelThresholds::new(1.52, 2.16),
        }
    }
}

fn invalid(key: &str, detail: String) -> PerceptionError {
    PerceptionError::InvalidConfig {
        key: key.to_string(),
        detail,
    }
}

/// Checks that a pair of cut points makes levels; `key` names them in the error.
pub(crate) fn check_thresholds(t: &LevelThresholds, key: &str) -> Result<(), PerceptionError> {
    t.check().map_err(|e| invalid(key, e.to_string()))
}

fn positive(key: &str, value: f64) -> Result<(), PerceptionError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(invalid(key, format!("{value} is not a positive number")))
    }
}

impl PerceptionConfig {
    /// Checks every value against its range; the error names the key.
    pub fn validate(&self) -> Result<(), PerceptionError> {
        let s = &self.slic;
        if !(4..=256).contains(&s.region_size_px) {
            return Err(invalid(
                "slic.region_size_px",
                format!("{} is outside 4..=256", s.region_size_px),
            ));
        }
        if !(1..=100).contains(&s.iterations) {
            return Err(invalid(
                "slic.iterations",
                format!("{} is outside 1..=100", s.iterations),
            ));
        }
        if !(1..=8).contains(&s.downscale) {
            return Err(invalid(
                "slic.downscale",
                format!("{} is outside 1..=8", s.downscale),
            ));
        }
        positive("slic.ruler", f64::from(s.ruler))?;
        if s.backend == SuperpixelBackend::Rust && s.algorithm == SlicAlgorithm::Mslic {
            return Err(invalid(
                "slic.algorithm",
                "mslic needs the opencv backend".to_string(),
            ));
        }
        let c = &self.classify;
        if c.illumination_cell_px < 8 {
            return Err(invalid(
                "classify.illumination_cell_px",
                format!("{} is below 8", c.illumination_cell_px),
            ));
        }
        if !(c.sensor_noise_std.is_finite() && (0.0..=64.0).contains(&c.sensor_noise_std)) {
            return Err(invalid(
                "classify.sensor_noise_std",
                format!("{} is outside 0..=64", c.sensor_noise_std),
            ));
        }
        positive("classify.canny_low", c.canny_low)?;
        positive("classify.canny_high", c.canny_high)?;
        positive("classify.rock_score_min", c.rock_score_min)?;
        positive("classify.ground_score_max", c.ground_score_max)?;
        positive("classify.shadow_score_max", c.shadow_score_max)?;
        positive("classify.shadow_intensity_max", c.shadow_intensity_max)?;
        if c.ground_score_max > c.rock_score_min {
            return Err(invalid(
                "classify.ground_score_max",
                format!(
                    "{} is above rock_score_min {}",
                    c.ground_score_max, c.rock_score_min
                ),
            ));
        }
        if c.canny_low > c.canny_high {
            return Err(invalid(
                "classify.canny_low",
                format!("{} is above canny_high {}", c.canny_low, c.canny_high),
            ));
        }
        if !(self.rocks.outline_smoothing_px.is_finite()
            && (0.0..=50.0).contains(&self.rocks.outline_smoothing_px))
        {
            return Err(invalid(
                "rocks.outline_smoothing_px",
                format!("{} is outside 0..=50", self.rocks.outline_smoothing_px),
            ));
        }
        for (key, v) in [
            (
                "rocks.min_share_of_largest",
                self.rocks.min_share_of_largest,
            ),
            ("rocks.max_frame_share", self.rocks.max_frame_share),
        ] {
            if !(v.is_finite() && (0.0..=1.0).contains(&v)) {
                return Err(invalid(key, format!("{v} is not a share in [0, 1]")));
            }
        }
        if self.rocks.max_area_m2.is_nan() || self.rocks.max_area_m2 <= 0.0 {
            return Err(invalid(
                "rocks.max_area_m2",
                format!("{} is not a positive area", self.rocks.max_area_m2),
            ));
        }
        let albedo = self.rocks.ground_albedo;
        if !(albedo.is_finite() && albedo > 0.0 && albedo <= 1.0) {
            return Err(invalid(
                "rocks.ground_albedo",
                format!("{albedo} is outside (0, 1]"),
            ));
        }
        let f = &self.feature_thresholds;
        check_thresholds(&f.circularity, "feature_thresholds.circularity")?;
        check_thresholds(&f.size_m2, "feature_thresholds.size_m2")?;
        check_thresholds(&f.colour, "feature_thresholds.colour")?;
        check_thresholds(&self.uv_thresholds, "uv_thresholds")?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cut_points_read_as_a_pair_or_a_named_table_and_bad_ones_name_their_key() {
        let config: PerceptionConfig = serde_json::from_str(
            r#"{"uv_thresholds": {"low_max": 1.4, "medium_max": 2.0},
                "feature_thresholds": {"colour": [0.30, 0.55]}}"#,
        )
        .unwrap();
        assert_eq!(config.uv_thresholds, LevelThresholds::new(1.4, 2.0));
        assert_eq!(
            config.feature_thresholds.colour,
            LevelThresholds::new(0.30, 0.55)
        );
        assert_eq!(
            config.feature_thresholds.size_m2,
            FeatureThresholds::default().size_m2
        );
        // Written as the pair, and read back the same.
        let text = serde_json::to_string(&config.feature_thresholds).unwrap();
        assert!(text.contains(r#""colour":[0.3,0.55]"#), "{text}");
        assert_eq!(
            serde_json::from_str::<FeatureThresholds>(&text).unwrap(),
            config.feature_thresholds
        );
        let bad = PerceptionConfig {
            uv_thresholds: LevelThresholds::new(2.5, 2.0),
            ..PerceptionConfig::default()
        };
        assert_eq!(
            bad.validate().unwrap_err().to_string(),
            "configuration `uv_thresholds`: low_max 2.5 is above medium_max 2"
        );
    }
}
