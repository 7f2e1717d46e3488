//! The traits the executive uses to talk to a rover. Each is small and synchronous; an
//! implementation receives its handles (a physics world, a ROS 2 node, a log reader) from outside,
//! so the same executive runs on hardware, in simulation and on replayed data.

use crate::error::HalError;
use crate::frame::{CameraModel, Frame};
use crate::geometry::{Pose2, Stamped, Twist2};

/// The arm camera, pointed down at the ground ahead of the rover.
pub trait ArmCamera {
    /// Takes one frame (with the UV lamp in whatever state it is), stamped in seconds on the
    /// rover's [`Clock`]. A frame that does not come is `HalError::Timeout`.
    fn capture(&mut self) -> Result<Frame, HalError>;
    /// The camera's geometry: image size, ground sampling (m/px) and the footprint centre in the
    /// body frame (x forward, y left, metres).
    fn model(&self) -> CameraModel;
}

/// The UV light source on the arm.
pub trait UvLamp {
    /// Switches the lamp on or off; a lamp that does not light is `HalError::Fault` (and off).
    fn set_uv(&mut self, on: bool) -> Result<(), HalError>;
}

/// The omni-directional drive.
pub trait OmniDrive {
    /// Commands a body-frame velocity (m/s forward and left, rad/s counter-clockwise), held until
    /// the next command or `stop`. Commands beyond the drive's limits are saturated; a non-finite
    /// one is `HalError::InvalidCommand`; a stalled drive is `HalError::Fault`.
    fn command(&mut self, twist: Twist2) -> Result<(), HalError>;
    /// Stops the drive (commands zero velocity; the rover decelerates at its limits).
    fn stop(&mut self) -> Result<(), HalError>;
}

/// The rover's localisation: its pose in the world (map) frame.
pub trait Localization {
    /// The latest pose estimate in the world frame (metres, radians counter-clockwise from +x),
    /// stamped with the time it holds for, seconds on the rover's [`Clock`].
    fn pose(&mut self) -> Result<Stamped<Pose2>, HalError>;
}

/// Time as the rover sees it: wall time on hardware, simulated time in simulation.
pub trait Clock {
    /// Now, seconds (wall-clock seconds on hardware, simulated seconds in simulation).
    fn now_s(&self) -> f64;
    /// Lets `dt_s` seconds pass: sleeps on hardware, advances physics in simulation. A negative
    /// or non-finite `dt_s` is `HalError::InvalidCommand`.
    fn wait(&mut self, dt_s: f64) -> Result<(), HalError>;
}

/// A whole rover: every device the executive needs.
pub trait Rover: ArmCamera + UvLamp + OmniDrive + Localization + Clock {}

impl<T: ArmCamera + UvLamp + OmniDrive + Localization + Clock> Rover for T {}
