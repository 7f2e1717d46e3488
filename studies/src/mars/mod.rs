//! The Mars exploration simulation study (paper Sec. VI-A to VI-C): an abstract world of
//! location types, rocks and UV material; the robot's belief map; the planners (the paper's four and
//! informed MCTS, over the gain model of `estimate`); and the
//! experiment that compares them on the same maps and start poses.

mod belief;
mod config;
mod domain;
mod estimate;
mod experiment;
mod fixed;
mod geometry;
mod mission;
mod model;
mod rooms;
mod world;

pub use belief::MarsBelief;
pub use config::{
    ConfigError, MarsConfig, MAX_FOOTPRINT_ROCK_CELLS, MAX_LOCATION_CELLS, MAX_ROCK_CELLS,
};
pub use domain::{MarsDomain, MarsSetting, MarsSim};
pub use estimate::{MarsSketch, CAMERA_CLASS, UV_CLASS};
pub use experiment::{
    run_study, study_map, study_map_with_walls, MarsDetail, MarsMap, MarsStudy, MarsTrial,
};
pub use fixed::FixedPlanner;
pub use geometry::{CellIndex, Footprints, GridPose, MarsAction, Motion, Sensor};
pub use mission::{run_mission, MarsPolicy, MissionOutcome, PolicyKind};
pub use model::{MarsModel, MarsModelError, LOCATION_TYPES, MAX_FEATURES};
pub use rooms::{Walls, WorldKind};
pub use world::{MarsObservation, MarsWorld, Rock, RockSighting};

/// The reference of the Mars comparisons (informed MCTS when it ran, else MCTS), as the Mars Lab
/// experiment names it.
pub use crate::experiment::reference_policy;
