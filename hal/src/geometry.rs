//! Planar poses and velocities in REP-103 conventions.

use std::f64::consts::PI;

/// A planar pose in a world frame: position in metres, heading in radians (counter-clockwise from
/// the world x axis).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Pose2 {
    /// Position along the world x axis, metres.
    pub x_m: f64,
    /// Position along the world y axis, metres.
    pub y_m: f64,
    /// Heading, radians, counter-clockwise from the world x axis, in (-pi, pi].
    pub theta_rad: f64,
}

impl Pose2 {
    /// A pose from its components; the heading is wrapped into (-pi, pi].
    pub fn new(x_m: f64, y_m: f64, theta_rad: f64) -> Self {
        Self {
            x_m,
            y_m,
            theta_rad: wrap_angle_rad(theta_rad),
        }
    }

    /// True when every component is a finite number.
    pub fn is_finite(&self) -> bool {
        self.x_m.is_finite() && self.y_m.is_finite() && self.theta_rad.is_finite()
    }
}

/// A planar velocity in the body frame: x forward, y left, yaw rate counter-clockwise.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Twist2 {
    /// Forward velocity, metres per second.
    pub vx_mps: f64,
    /// Leftward velocity, metres per second.
    pub vy_mps: f64,
    /// Yaw rate, radians per second, counter-clockwise positive.
    pub wz_radps: f64,
}

/// Wraps an angle into (-pi, pi].
pub fn wrap_angle_rad(angle_rad: f64) -> f64 {
    let wrapped = (angle_rad + PI).rem_euclid(2.0 * PI) - PI;
    if wrapped <= -PI {
        wrapped + 2.0 * PI
    } else {
        wrapped
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrap_angle_keeps_the_half_open_interval() {
        assert!((wrap_angle_rad(3.0 * PI) - PI).abs() < 1e-12);
        assert!((wrap_angle_rad(-PI) - PI).abs() < 1e-12);
        assert!((wrap_angle_rad(-0.5) + 0.5).abs() < 1e-12);
        assert!((wrap_angle_rad(2.0 * PI + 0.25) - 0.25).abs() < 1e-12);
    }

    #[test]
    fn pose_new_wraps_heading_and_detects_non_finite() {
        let pose = Pose2::new(1.0, 2.0, 1.5 * PI);
        assert!((pose.theta_rad + 0.5 * PI).abs() < 1e-12);
        assert!(pose.is_finite());
        assert!(!Pose2 {
            x_m: f64::NAN,
            ..pose
        }
        .is_finite());
    }
}

/// A value and the time it holds for, seconds on the rover's [`Clock`](crate::Clock): a pose
/// from localisation, a recorded reading.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stamped<T> {
    /// The value.
    pub value: T,
    /// When it was true, seconds on the rover's clock.
    pub stamp_s: f64,
}

impl<T> Stamped<T> {
    /// `value` as of `stamp_s`.
    pub fn new(value: T, stamp_s: f64) -> Self {
        Self { value, stamp_s }
    }

    /// How old the value is at `now_s`, seconds (negative for a stamp in the future).
    pub fn age_s(&self, now_s: f64) -> f64 {
        now_s - self.stamp_s
    }
}
