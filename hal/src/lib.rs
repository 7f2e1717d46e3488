//! Hardware abstraction of the Continuum rover: the plain data types (poses, twists, camera
//! frames, the arm camera's ground geometry, the discretised levels its measurements are read
//! in) and the traits the executive uses to talk to the arm camera, the UV lamp, the
//! omni-directional drive, localisation and the clock, with one error type, and the a-priori
//! occupancy map a rover is given. Units and frames follow REP-103: metres, radians, x forward,
//! y left, counter-clockwise positive. [`ros_msg`] holds what the ROS 2 backend (feature `ros2`)
//! and the mission logs agree on about ROS 2 messages. It depends on no other workspace crate.

mod error;
mod frame;
mod geometry;
mod levels;
mod occupancy;
mod traits;

pub use error::HalError;
pub use frame::{
    body_to_world, CameraModel, Frame, PixelEncoding, RowImage, MAX_CAMERA_SIDE, MAX_IMAGE_BYTES,
};
pub use geometry::{wrap_angle_rad, Pose2, Stamped, Twist2};
pub use levels::{
    FeatureLevels, FeatureThresholds, Level, LevelThresholds, RockFeatures, ThresholdsError,
};
pub use occupancy::OccupancyGrid;
pub use traits::{ArmCamera, Clock, Localization, OmniDrive, Rover, UvLamp};

pub mod ros_msg;

#[cfg(feature = "ros2")]
pub mod ros2;
