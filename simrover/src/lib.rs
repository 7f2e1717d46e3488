//! The simulated Mars Lab: implements the `hal` traits with rigid-body physics, a rendered
//! top-down arm camera, a UV lamp and noisy localisation, so that the whole stack above the HAL
//! runs and is tested without hardware, deterministically from a seed.
//!
//! [`MarsLab::new`] lays out a 20 m x 7 m arena (walls, support structures, large rocks as
//! rapier2d colliders; desert, volcanic and riverbed regions; UV powder patches; about 5,600
//! rocks a few centimetres across on a 2 cm grid) from a [`SimConfig`] and a seed, and is a
//! `hal::Rover`. The arm camera sees 800 x 600 pixels at 0.5 mm per pixel, a 0.40 m (left-right) x
//! 0.30 m (forward) patch centred 0.5 m ahead of the rover centre. Ground truth for evaluation:
//! [`MarsLab::true_pose`], [`MarsLab::collisions`], [`MarsLab::rocks`],
//! [`MarsLab::location_grid`], [`MarsLab::powder_at`], [`MarsLab::occupancy`] (the a-priori map
//! the robot is given) and [`MarsLab::last_frame_truth`] per frame. `continuum sim snapshot`
//! draws it all.

mod arrays;
mod config;
mod error;
mod geom;
mod kinds;
mod lab;
mod map;
mod physics;
mod random;
mod render;
mod rocks;
mod texture;
mod world;

pub use config::{
    ArenaConfig, CameraConfig, FaultConfig, KindModel, KindTable, KindWeights, LightingConfig,
    LocalizationConfig, LocationModel, LocationTable, ObstacleConfig, PhysicsConfig, PowderConfig,
    RegionConfig, RockConfig, RoverConfig, SimConfig, SlipConfig, SupportConfig, UvConfig,
};
pub use error::SimError;
pub use kinds::{LocationType, RockKind};
pub use lab::{MarsLab, PendingFrame, SimStats};
pub use map::{
    footprint_colour, location_colour, obstacle_colour, rock_colour, world_to_map_px, POWDER_COLOUR,
};
pub use render::{FrameTruth, VisibleRock, OBSTACLE_LABEL};
pub use rocks::{Rock, RockFeatures, RockId};
pub use world::{LocationGrid, Obstacle, ObstacleKind, PowderSample};

// The hal types of the configuration and the ground truth, so that callers need not depend on
// hal for them.
pub use hal::{CameraModel, FeatureLevels, FeatureThresholds, Level, LevelThresholds};
