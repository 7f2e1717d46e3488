//! Hardware abstraction of the Continuum rover: the plain data types (poses, twists, frames) and,
//! as they are added, the traits the executive uses to talk to the arm camera, the UV lamp, the
//! omni-directional drive and localisation. Units and frames follow REP-103: metres, radians,
//! x forward, y left, counter-clockwise positive. It depends on no other workspace crate.

mod geometry;

pub use geometry::{wrap_angle_rad, Pose2, Twist2};
