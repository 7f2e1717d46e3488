//! The Mars Lab's configuration: arena, obstacles, regions, the generative model of rocks and UV
//! powder, the rover's drive, the camera and lighting, localisation noise and faults. Read from
//! TOML with unknown keys rejected; [`SimConfig::default`] is the embedded default (the same as
//! `simrover/marslab.toml`).

use std::path::Path;

use hal::{CameraModel, FeatureThresholds};
use serde::{Deserialize, Serialize};

use crate::error::SimError;
use crate::kinds::{LocationType, RockKind};

mod check;

/// Everything that defines a simulated Mars Lab, except the seed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct SimConfig {
    /// The arena and its walls.
    pub arena: ArenaConfig,
    /// Support structures and large rocks: the static obstacles.
    pub obstacles: ObstacleConfig,
    /// The layout of location-type regions.
    pub regions: RegionConfig,
    /// Rock placement and the thresholds of the feature levels.
    pub rocks: RockConfig,
    /// Per rock kind: feature-level distributions and looks.
    pub kinds: KindTable,
    /// Per location type: rock-kind mix, UV powder levels, ground colour.
    pub locations: LocationTable,
    /// UV-reflective powder.
    pub powder: PowderConfig,
    /// The rover's body and drive limits.
    pub rover: RoverConfig,
    /// Wheel slip.
    pub slip: SlipConfig,
    /// Physics stepping.
    pub physics: PhysicsConfig,
    /// The arm camera.
    pub camera: CameraConfig,
    /// Lab lighting and its variation between frames.
    pub lighting: LightingConfig,
    /// What the camera sees with the UV lamp on.
    pub uv: UvConfig,
    /// Localisation noise.
    pub localization: LocalizationConfig,
    /// Injected faults.
    pub faults: FaultConfig,
}

/// The arena: a rectangle from (0, 0) to (`width_m`, `height_m`) in the world frame, walled.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ArenaConfig {
    /// Extent along world x, metres.
    pub width_m: f64,
    /// Extent along world y, metres.
    pub height_m: f64,
    /// Thickness of the walls, inside the rectangle, metres.
    pub wall_thickness_m: f64,
}

impl Default for ArenaConfig {
    fn default() -> Self {
        Self {
            width_m: 20.0,
            height_m: 7.0,
            wall_thickness_m: 0.1,
        }
    }
}

/// A rectangular support structure (a pillar, a display stand).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SupportConfig {
    /// Centre, world x, metres.
    pub x_m: f64,
    /// Centre, world y, metres.
    pub y_m: f64,
    /// Extent along world x, metres.
    pub size_x_m: f64,
    /// Extent along world y, metres.
    pub size_y_m: f64,
}

/// The static obstacles besides the walls.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ObstacleConfig {
    /// Support structures at fixed places.
    pub supports: Vec<SupportConfig>,
    /// Number of large (untraversable) rocks placed at random.
    pub large_rocks: usize,
    /// Range of a large rock's radius, metres.
    #[serde(deserialize_with = "crate::arrays::exact")]
    pub large_rock_radius_m: [f64; 2],
    /// Smallest gap between a large rock and any other obstacle or wall, metres.
    pub clearance_m: f64,
    /// Cell size of the a-priori occupancy grid given to the robot, metres.
    pub occupancy_resolution_m: f64,
}

impl Default for ObstacleConfig {
    fn default() -> Self {
        let support = |x_m, y_m, size_x_m, size_y_m| SupportConfig {
            x_m,
            y_m,
            size_x_m,
            size_y_m,
        };
        Self {
            supports: vec![
                support(4.0, 2.3, 0.4, 0.4),
                support(8.0, 4.7, 0.4, 0.4),
                support(12.0, 2.3, 0.4, 0.4),
                support(16.0, 4.7, 0.4, 0.4),
                support(10.0, 6.15, 0.2, 1.5),
                // Two partition walls divide the lab into three bays, joined by passages of
                // 1.5 m (top, x = 7.2 m) and 1.6 m (bottom, x = 12.8 m): about one rover width
                // once the rover's size and localisation margin are taken off.
                support(7.2, 2.75, 0.2, 5.3),
                support(12.8, 4.3, 0.2, 5.2),
            ],
            large_rocks: 10,
            large_rock_radius_m: [0.25, 0.55],
            clearance_m: 1.0,
            occupancy_resolution_m: 0.05,
        }
    }
}

/// Location-type regions: a Voronoi partition of random sites with wavy boundaries.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RegionConfig {
    /// Number of regions (at least 3: every type occurs). 8: regions of about 17 m^2, 4 m
    /// across, as in the paper's lab (`docs/decisions/0009-mars-lab-scales.md`).
    pub count: usize,
    /// Amplitude of the boundary waviness, metres.
    pub boundary_warp_m: f64,
    /// Cell size of the location-type grid, metres (the paper's rock grid is 2 cm).
    pub grid_m: f64,
}

impl Default for RegionConfig {
    fn default() -> Self {
        Self {
            count: 8,
            boundary_warp_m: 0.35,
            grid_m: 0.02,
        }
    }
}

/// Where rocks go and how features map to levels.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RockConfig {
    /// Mean number of small rocks per square metre of free ground.
    pub density_per_m2: f64,
    /// Rock centroids are snapped to this grid, metres (the paper's 2 cm rock grid).
    pub grid_m: f64,
    /// Smallest gap between two rocks, metres.
    pub min_gap_m: f64,
    /// Fraction of rocks flagged valuable (the robot must not drive over them).
    pub valuable_fraction: f64,
    /// Level thresholds of the features.
    pub thresholds: FeatureThresholds,
    /// The ranges each level is drawn from: circularity.
    #[serde(deserialize_with = "crate::arrays::exact_rows")]
    pub circularity_ranges: [[f64; 2]; 3],
    /// The ranges each level is drawn from: area, square metres.
    #[serde(deserialize_with = "crate::arrays::exact_rows")]
    pub size_ranges_m2: [[f64; 2]; 3],
    /// The ranges each level is drawn from: brightness.
    #[serde(deserialize_with = "crate::arrays::exact_rows")]
    pub colour_ranges: [[f64; 2]; 3],
}

impl Default for RockConfig {
    fn default() -> Self {
        Self {
            density_per_m2: 40.0,
            grid_m: 0.02,
            min_gap_m: 0.008,
            valuable_fraction: 0.002,
            thresholds: FeatureThresholds::default(),
            circularity_ranges: [[0.55, 0.72], [0.72, 0.84], [0.84, 0.97]],
            size_ranges_m2: [[1.2e-4, 3.0e-4], [3.0e-4, 8.0e-4], [8.0e-4, 2.0e-3]],
            colour_ranges: [[0.24, 0.38], [0.38, 0.52], [0.52, 0.70]],
        }
    }
}

/// The generative model of one rock kind: P(level) of each feature, and how it looks.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct KindModel {
    /// P(circularity = low, medium, high).
    #[serde(deserialize_with = "crate::arrays::exact")]
    pub circularity: [f64; 3],
    /// P(size = low, medium, high).
    #[serde(deserialize_with = "crate::arrays::exact")]
    pub size: [f64; 3],
    /// P(colour = low, medium, high).
    #[serde(deserialize_with = "crate::arrays::exact")]
    pub colour: [f64; 3],
    /// Hue of the rock: RGB multipliers, rescaled so that their luma is 1.
    #[serde(deserialize_with = "crate::arrays::exact")]
    pub tint: [f64; 3],
    /// Amplitude of the rock's surface grain (relative albedo variation).
    pub grain: f64,
}

/// One [`KindModel`] per rock kind.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct KindTable {
    /// Sandstone (network state 0).
    pub sandstone: KindModel,
    /// Basalt (network state 1).
    pub basalt: KindModel,
    /// Conglomerate (network state 2).
    pub conglomerate: KindModel,
    /// Quartz (not in the network).
    pub quartz: KindModel,
    /// Scoria (not in the network).
    pub scoria: KindModel,
}

impl KindTable {
    /// The model of a kind.
    pub fn get(&self, kind: RockKind) -> &KindModel {
        match kind {
            RockKind::Sandstone => &self.sandstone,
            RockKind::Basalt => &self.basalt,
            RockKind::Conglomerate => &self.conglomerate,
            RockKind::Quartz => &self.quartz,
            RockKind::Scoria => &self.scoria,
        }
    }
}

impl Default for KindTable {
    /// Close to, but not the same as, the network's P(F | R) (`mars.bif`: 0.6 on the typical
    /// level, 0.2 elsewhere).
    fn default() -> Self {
        let model = |circularity, size, colour, tint, grain| KindModel {
            circularity,
            size,
            colour,
            tint,
            grain,
        };
        Self {
            sandstone: model(
                [0.25, 0.55, 0.20],
                [0.55, 0.28, 0.17],
                [0.15, 0.27, 0.58],
                [1.15, 1.0, 0.78],
                0.10,
            ),
            basalt: model(
                [0.55, 0.27, 0.18],
                [0.22, 0.55, 0.23],
                [0.57, 0.25, 0.18],
                [1.02, 1.0, 0.95],
                0.06,
            ),
            conglomerate: model(
                [0.17, 0.25, 0.58],
                [0.18, 0.24, 0.58],
                [0.22, 0.55, 0.23],
                [1.10, 1.0, 0.85],
                0.22,
            ),
            quartz: model(
                [0.60, 0.30, 0.10],
                [0.70, 0.25, 0.05],
                [0.02, 0.13, 0.85],
                [1.02, 1.0, 0.97],
                0.04,
            ),
            scoria: model(
                [0.30, 0.45, 0.25],
                [0.30, 0.50, 0.20],
                [0.50, 0.40, 0.10],
                [1.30, 0.90, 0.75],
                0.18,
            ),
        }
    }
}

/// A weight per rock kind (normalised to a distribution).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct KindWeights {
    /// Weight of sandstone.
    pub sandstone: f64,
    /// Weight of basalt.
    pub basalt: f64,
    /// Weight of conglomerate.
    pub conglomerate: f64,
    /// Weight of quartz.
    pub quartz: f64,
    /// Weight of scoria.
    pub scoria: f64,
}

impl KindWeights {
    /// The weights in [`RockKind::ALL`] order.
    pub fn as_array(&self) -> [f64; 5] {
        [
            self.sandstone,
            self.basalt,
            self.conglomerate,
            self.quartz,
            self.scoria,
        ]
    }
}

/// The generative model of one location type.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LocationModel {
    /// The mix of rock kinds.
    pub rock_kinds: KindWeights,
    /// P(powder = low, medium, high): the network's `B` given `L`.
    #[serde(deserialize_with = "crate::arrays::exact")]
    pub powder: [f64; 3],
    /// Albedo of bare ground, RGB in 0..1.
    #[serde(deserialize_with = "crate::arrays::exact")]
    pub ground_rgb: [f64; 3],
}

/// One [`LocationModel`] per location type.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LocationTable {
    /// Desert (network state 0).
    pub desert: LocationModel,
    /// Volcanic (network state 1).
    pub volcanic: LocationModel,
    /// Riverbed (network state 2).
    pub riverbed: LocationModel,
}

impl LocationTable {
    /// The model of a location type.
    pub fn get(&self, location: LocationType) -> &LocationModel {
        match location {
            LocationType::Desert => &self.desert,
            LocationType::Volcanic => &self.volcanic,
            LocationType::Riverbed => &self.riverbed,
        }
    }
}

impl Default for LocationTable {
    /// Close to, but not the same as, the network's P(R | L) (0.5 on the favoured type, 0.25
    /// elsewhere) and P(B | L) (0.8 on the typical level), with about 12 % of rocks of kinds the
    /// network does not model.
    fn default() -> Self {
        let weights = |sandstone, basalt, conglomerate, quartz, scoria| KindWeights {
            sandstone,
            basalt,
            conglomerate,
            quartz,
            scoria,
        };
        Self {
            desert: LocationModel {
                rock_kinds: weights(0.44, 0.20, 0.24, 0.08, 0.04),
                powder: [0.72, 0.20, 0.08],
                ground_rgb: [0.58, 0.47, 0.36],
            },
            volcanic: LocationModel {
                rock_kinds: weights(0.22, 0.44, 0.20, 0.03, 0.11),
                powder: [0.15, 0.73, 0.12],
                ground_rgb: [0.53, 0.47, 0.41],
            },
            riverbed: LocationModel {
                rock_kinds: weights(0.20, 0.22, 0.45, 0.10, 0.03),
                powder: [0.08, 0.20, 0.72],
                ground_rgb: [0.55, 0.49, 0.39],
            },
        }
    }
}

/// UV-reflective powder, laid out in square patches; each patch's level per location type is
/// drawn from that type's `powder` distribution.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PowderConfig {
    /// Edge of a powder patch, metres.
    pub patch_m: f64,
    /// The range of the quantity (0..1) each level is drawn from.
    #[serde(deserialize_with = "crate::arrays::exact_rows")]
    pub quantity_ranges: [[f64; 2]; 3],
    /// Fraction of the ground covered by powder grains at quantity 1.
    pub max_coverage: f64,
}

impl Default for PowderConfig {
    fn default() -> Self {
        Self {
            patch_m: 0.5,
            quantity_ranges: [[0.0, 0.12], [0.38, 0.52], [0.78, 0.95]],
            max_coverage: 0.6,
        }
    }
}

/// The rover's body and drive limits.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RoverConfig {
    /// Body length along its x axis, metres.
    pub length_m: f64,
    /// Body width along its y axis, metres.
    pub width_m: f64,
    /// Largest planar speed, m/s (faster commands are saturated).
    pub max_speed_mps: f64,
    /// Largest yaw rate, rad/s.
    pub max_yaw_rate_radps: f64,
    /// Largest planar acceleration, m/s^2.
    pub max_accel_mps2: f64,
    /// Largest yaw acceleration, rad/s^2.
    pub max_yaw_accel_radps2: f64,
}

impl Default for RoverConfig {
    fn default() -> Self {
        Self {
            length_m: 0.6,
            width_m: 0.5,
            max_speed_mps: 0.35,
            max_yaw_rate_radps: 1.2,
            max_accel_mps2: 1.0,
            max_yaw_accel_radps2: 4.0,
        }
    }
}

/// Wheel slip: each velocity command is carried out scaled and with a sideways drift.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SlipConfig {
    /// Whether slip is simulated at all.
    pub enabled: bool,
    /// Range of the factor applied to the commanded planar velocity.
    #[serde(deserialize_with = "crate::arrays::exact")]
    pub scale: [f64; 2],
    /// Range of the factor applied to the commanded yaw rate.
    #[serde(deserialize_with = "crate::arrays::exact")]
    pub yaw_scale: [f64; 2],
    /// Standard deviation of the sideways drift, as a fraction of the planar speed.
    pub drift_std: f64,
}

impl Default for SlipConfig {
    fn default() -> Self {
        Self {
            enabled: false,
            scale: [0.8, 1.0],
            yaw_scale: [0.85, 1.0],
            drift_std: 0.08,
        }
    }
}

/// Physics stepping.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PhysicsConfig {
    /// Time step, seconds.
    pub dt_s: f64,
}

impl Default for PhysicsConfig {
    fn default() -> Self {
        Self { dt_s: 0.01 }
    }
}

/// The arm camera: its geometry (image size, ground sampling, mounting: `hal::CameraModel`,
/// whose keys stand in this table beside the noise) and its sensor noise.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CameraConfig {
    /// The geometry the lab renders with and reports through `ArmCamera::model`.
    #[serde(flatten)]
    pub model: CameraModel,
    /// Standard deviation of the additive sensor noise, 8-bit digital numbers.
    pub noise_std: f64,
}

impl Default for CameraConfig {
    fn default() -> Self {
        Self {
            model: CameraModel::default(),
            noise_std: 3.0,
        }
    }
}

// The geometry reads as the camera's own (`config.camera.width`), as it did before the noise was
// set beside a `hal::CameraModel`.
impl std::ops::Deref for CameraConfig {
    type Target = CameraModel;

    fn deref(&self) -> &CameraModel {
        &self.model
    }
}

impl std::ops::DerefMut for CameraConfig {
    fn deref_mut(&mut self) -> &mut CameraModel {
        &mut self.model
    }
}

/// Lab lighting: one directional light for shading and cast shadows, and its variation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LightingConfig {
    /// Direction the light comes from, degrees counter-clockwise from world +x.
    pub azimuth_deg: f64,
    /// Elevation of the light above the ground, degrees.
    pub elevation_deg: f64,
    /// Ambient share of the illumination (0..1), the rest is directional.
    pub ambient: f64,
    /// Brightness of shadowed ground relative to lit ground.
    pub shadow_factor: f64,
    /// Height of a rock as a fraction of its mean radius (sets shadow length).
    pub rock_height_ratio: f64,
    /// Range of the per-frame exposure gain, +-fraction.
    pub gain_variation: f64,
    /// Largest linear brightness gradient across a frame, +-fraction at the edges.
    pub gradient: f64,
    /// Darkening in the frame corners (vignetting), fraction.
    pub vignetting: f64,
}

impl Default for LightingConfig {
    fn default() -> Self {
        Self {
            azimuth_deg: 135.0,
            elevation_deg: 40.0,
            ambient: 0.35,
            shadow_factor: 0.55,
            rock_height_ratio: 0.5,
            gain_variation: 0.1,
            gradient: 0.12,
            vignetting: 0.15,
        }
    }
}

/// The scene with the UV lamp on: the lab lights are dimmed, the lamp casts a bluish light and
/// powder grains glow blue.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct UvConfig {
    /// Share of the normal illumination left with the lamp on.
    pub ambient: f64,
    /// The lamp's own light on the ground, RGB added per unit albedo.
    #[serde(deserialize_with = "crate::arrays::exact")]
    pub lamp_rgb: [f64; 3],
    /// Emission of a glowing powder grain, RGB in 0..1.
    #[serde(deserialize_with = "crate::arrays::exact")]
    pub glow_rgb: [f64; 3],
}

impl Default for UvConfig {
    fn default() -> Self {
        Self {
            ambient: 0.3,
            lamp_rgb: [0.06, 0.08, 0.30],
            glow_rgb: [0.15, 0.35, 1.00],
        }
    }
}

/// Localisation noise: independent Gaussian errors on every reading.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LocalizationConfig {
    /// Standard deviation of each position component, metres.
    pub position_std_m: f64,
    /// Standard deviation of the heading, radians.
    pub heading_std_rad: f64,
}

impl Default for LocalizationConfig {
    fn default() -> Self {
        Self {
            position_std_m: 0.003,
            heading_std_rad: 0.003,
        }
    }
}

/// Injected faults; all probabilities are per call of the device. The default injects none.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FaultConfig {
    /// Probability that a capture returns no frame (`HalError::Timeout` after `frame_timeout_s`).
    pub dropped_frame_probability: f64,
    /// Simulated time a dropped capture waits before giving up, seconds.
    pub frame_timeout_s: f64,
    /// Probability that switching the UV lamp on fails (`HalError::Fault`, lamp stays off).
    pub uv_failure_probability: f64,
    /// Probability that a pose reading starts a localisation jump (degraded data, no error).
    pub localization_jump_probability: f64,
    /// Standard deviation of a jump's position offset, metres.
    pub jump_position_std_m: f64,
    /// Standard deviation of a jump's heading offset, radians.
    pub jump_heading_std_rad: f64,
    /// How long a jump lasts, seconds.
    pub jump_duration_s: f64,
    /// Probability that a velocity command stalls the drive (`HalError::Fault`, rover stops).
    pub drive_stall_probability: f64,
    /// How long a stall lasts, seconds.
    pub stall_duration_s: f64,
}

impl Default for FaultConfig {
    fn default() -> Self {
        Self {
            dropped_frame_probability: 0.0,
            frame_timeout_s: 0.5,
            uv_failure_probability: 0.0,
            localization_jump_probability: 0.0,
            jump_position_std_m: 0.05,
            jump_heading_std_rad: 0.03,
            jump_duration_s: 1.0,
            drive_stall_probability: 0.0,
            stall_duration_s: 1.0,
        }
    }
}

impl FaultConfig {
    /// A plausible mix of every fault, for robustness tests: 5 % dropped frames, 5 % failed
    /// lamp switch-ons, jumps on 0.5 % of pose readings, stalls on 0.2 % of commands.
    pub fn typical() -> Self {
        Self {
            dropped_frame_probability: 0.05,
            uv_failure_probability: 0.05,
            localization_jump_probability: 0.005,
            drive_stall_probability: 0.002,
            ..Self::default()
        }
    }
}

impl SimConfig {
    /// Reads a configuration from TOML text; `origin` names the text in errors (a file name).
    /// Missing keys take their defaults; unknown keys and invalid values are errors.
    pub fn from_toml_str(text: &str, origin: &str) -> Result<Self, SimError> {
        let config: SimConfig = toml::from_str(text).map_err(|e| SimError::Config {
            origin: origin.to_string(),
            detail: e.to_string(),
        })?;
        config.validate().map_err(|detail| SimError::Config {
            origin: origin.to_string(),
            detail,
        })?;
        Ok(config)
    }

    /// Reads a configuration from a TOML file.
    pub fn from_file(path: &Path) -> Result<Self, SimError> {
        let text = std::fs::read_to_string(path).map_err(|e| SimError::Io {
            path: path.display().to_string(),
            detail: e.to_string(),
        })?;
        Self::from_toml_str(&text, &path.display().to_string())
    }

    /// The configuration as TOML text.
    pub fn to_toml_string(&self) -> Result<String, SimError> {
        toml::to_string(self).map_err(|e| SimError::Config {
            origin: "configuration".to_string(),
            detail: e.to_string(),
        })
    }
}
