//! The traits the executive uses to talk to a rover. Each is small and synchronous; an
//! implementation receives its handles (a physics world, a ROS 2 node, a log reader) from outside,
//! so the same executive runs on hardware, in simulation and on replayed data.

use crate::error::HalError;
use crate::frame::{CameraModel, Frame};
use crate::geometry::{Pose2, Twist2};

/// The arm camera, pointed down at the ground ahead of the rover.
pub trait ArmCamera {
    /// Takes one frame (with the UV lamp in whatever state it is).
    fn capture(&mut self) -> Result<Frame, HalError>;
    /// The camera's geometry.
    fn model(&self) -> CameraModel;
}

/// The UV light source on the arm.
pub trait UvLamp {
    /// Switches the lamp on or off.
    fn set_uv(&mut self, on: bool) -> Result<(), HalError>;
}

/// The omni-directional drive.
pub trait OmniDrive {
    /// Commands a body-frame velocity (held until the next command or `stop`).
    fn command(&mut self, twist: Twist2) -> Result<(), HalError>;
    /// Stops the drive.
    fn stop(&mut self) -> Result<(), HalError>;
}

/// The rover's localisation: its pose in the world (map) frame.
pub trait Localization {
    /// The latest pose estimate and its time stamp, seconds.
    fn pose(&mut self) -> Result<(Pose2, f64), HalError>;
}

/// Time as the rover sees it: wall time on hardware, simulated time in simulation.
pub trait Clock {
    /// Now, seconds.
    fn now_s(&self) -> f64;
    /// Lets `dt_s` seconds pass: sleeps on hardware, advances physics in simulation.
    fn wait(&mut self, dt_s: f64) -> Result<(), HalError>;
}

/// A whole rover: every device the executive needs.
pub trait Rover: ArmCamera + UvLamp + OmniDrive + Localization + Clock {}

impl<T: ArmCamera + UvLamp + OmniDrive + Localization + Clock> Rover for T {}
