//! Pose control of the Continuum rover's omni-directional drive: PID controllers that turn a
//! world-frame pose error into a body-frame velocity command, with angle wrapping, integral
//! anti-windup and output saturation, and [`drive_to`], the loop that brings a rover to a target
//! pose through the `hal` traits (pose, command, wait on the clock) within a tolerance or reports
//! a timeout. It depends only on `hal`.

mod drive;
mod error;
mod pid;

pub use drive::{drive_to, DriveConfig, DriveReport, Tolerance};
pub use error::ControlError;
pub use pid::{Pid, PidGains, PosePid, PosePidConfig};
