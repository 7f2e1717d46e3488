//! The closed-loop mission on a rover (paper Alg. 2 and Sec. VI-D): the executive, generic over
//! the `hal` traits, that plans with the knowledge network and the Mars study's planners, drives
//! through `control`, perceives through `perception` and registers what it sees to its map.

mod config;
mod executive;
mod log;
mod registry;
mod setup;

pub use config::{CameraModelConfig, MissionConfig, MissionConfigError};
pub use executive::{perceive_frame, run_mission, run_mission_observed, Perceived};
pub use log::{
    HardwareFailure, MissionEnd, MissionLog, MissionTimings, StepNote, StepRecord, UnusableFrame,
};
pub use registry::{MapPlacement, RockRegistry};
pub use setup::{MissionError, MissionSetup, MissionSite};
