//! Settings of the perception pipeline, with the defaults the rover uses.
//!
//! Every struct deserialises from TOML or JSON with unknown keys rejected and missing keys taking
//! their defaults, so a configuration file names only what it changes.

use serde::{Deserialize, Serialize};

use crate::error::PerceptionError;
use crate::levels::LevelThresholds;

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
    /// The reference: OpenCV SLICO at full resolution, 16-pixel regions, 10 iterations.
    pub fn reference() -> Self {
        Self {
            backend: SuperpixelBackend::OpenCv,
            algorithm: SlicAlgorithm::Slico,
            region_size_px: 16,
            ruler: 10.0,
            iterations: 10,
            downscale: 1,
        }
    }

    /// The rover's default: the Rust SLICO kernel at half resolution (8-pixel regions there,
    /// the same superpixels per frame as the reference), 5 iterations.
    pub fn fast() -> Self {
        Self {
            backend: SuperpixelBackend::Rust,
            algorithm: SlicAlgorithm::Slico,
            region_size_px: 8,
            ruler: 10.0,
            iterations: 5,
            downscale: 2,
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
    /// A superpixel darker than this fraction of the local ground intensity ...
    pub shadow_intensity_max: f64,
    /// ... whose chromaticity is within this many robust z-scores of ground's ...
    pub shadow_chroma_z_max: f64,
    /// ... and whose texture is within this many robust z-scores of ground's, is shadow.
    pub shadow_texture_z_max: f64,
    /// Rounds of neighbourhood voting for uncertain superpixels (left-overs become ground).
    pub vote_rounds: u32,
}

impl Default for ClassifyConfig {
    fn default() -> Self {
        Self {
            illumination_cell_px: 80,
            canny_low: 30.0,
            canny_high: 60.0,
            rock_score_min: 6.0,
            ground_score_max: 3.5,
            shadow_intensity_max: 0.8,
            shadow_chroma_z_max: 4.0,
            shadow_texture_z_max: 3.0,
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
}

impl Default for RockConfig {
    fn default() -> Self {
        Self { min_area_px: 200 }
    }
}

/// The cut points of the three rock features (the network's `Z1`, `Z2`, `Z3`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FeatureThresholds {
    /// Circularity `4 pi A / P^2` (1 for a disc).
    pub circularity: LevelThresholds,
    /// Area on the ground, square metres.
    pub size_m2: LevelThresholds,
    /// Red chromaticity `R / (R + G + B)` (1/3 for grey).
    pub colour: LevelThresholds,
}

impl Default for FeatureThresholds {
    fn default() -> Self {
        Self {
            circularity: LevelThresholds::new(0.65, 0.8),
            size_m2: LevelThresholds::new(0.001, 0.004),
            colour: LevelThresholds::new(0.39, 0.43),
        }
    }
}

/// Everything the perception pipeline can be told.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PerceptionConfig {
    /// The superpixel stage.
    pub slic: SlicConfig,
    /// Superpixel classification.
    pub classify: ClassifyConfig,
    /// Rock instances.
    pub rocks: RockConfig,
    /// Discretisation of the rock features.
    pub feature_thresholds: FeatureThresholds,
    /// Discretisation of the UV blue-to-red ratio.
    pub uv_thresholds: LevelThresholds,
}

impl Default for PerceptionConfig {
    fn default() -> Self {
        Self {
            slic: SlicConfig::default(),
            classify: ClassifyConfig::default(),
            rocks: RockConfig::default(),
            feature_thresholds: FeatureThresholds::default(),
            uv_thresholds: LevelThresholds::new(1.0, 1.5),
        }
    }
}

fn invalid(key: &str, detail: String) -> PerceptionError {
    PerceptionError::InvalidConfig {
        key: key.to_string(),
        detail,
    }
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
        positive("classify.canny_low", c.canny_low)?;
        positive("classify.canny_high", c.canny_high)?;
        positive("classify.rock_score_min", c.rock_score_min)?;
        positive("classify.ground_score_max", c.ground_score_max)?;
        positive("classify.shadow_intensity_max", c.shadow_intensity_max)?;
        positive("classify.shadow_chroma_z_max", c.shadow_chroma_z_max)?;
        positive("classify.shadow_texture_z_max", c.shadow_texture_z_max)?;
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
        let f = &self.feature_thresholds;
        f.circularity
            .validate("feature_thresholds.circularity")?;
        f.size_m2.validate("feature_thresholds.size_m2")?;
        f.colour.validate("feature_thresholds.colour")?;
        self.uv_thresholds.validate("uv_thresholds")?;
        Ok(())
    }
}
