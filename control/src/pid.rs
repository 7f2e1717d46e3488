//! Single-axis PID with anti-windup and saturation, and the planar pose controller built on it.

use hal::{wrap_angle_rad, Pose2, Twist2};
use serde::{Deserialize, Serialize};

use crate::error::ControlError;

/// The gains and limits of one PID axis. Units follow the axis: for position, `kp` is 1/s and
/// the output is m/s; for heading, `kp` is 1/s and the output is rad/s.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PidGains {
    /// Proportional gain, output per unit of error.
    pub kp: f64,
    /// Integral gain, output per unit of error-second.
    pub ki: f64,
    /// Derivative gain, output per unit of error-per-second.
    pub kd: f64,
    /// Bound on the integral of the error (error units times seconds): anti-windup.
    pub integral_limit: f64,
    /// Bound on the magnitude of the output (saturation).
    pub output_limit: f64,
    /// Time constant of the first-order low-pass on the derivative, seconds (0: unfiltered).
    pub derivative_filter_s: f64,
}

impl Default for PidGains {
    fn default() -> Self {
        Self {
            kp: 1.2,
            ki: 0.15,
            kd: 0.05,
            integral_limit: 0.1,
            output_limit: 0.25,
            derivative_filter_s: 0.1,
        }
    }
}

impl PidGains {
    /// Checks that every gain and limit is finite and non-negative, and the output limit positive.
    pub fn validate(&self, axis: &str) -> Result<(), ControlError> {
        let fields = [
            ("kp", self.kp),
            ("ki", self.ki),
            ("kd", self.kd),
            ("integral_limit", self.integral_limit),
            ("output_limit", self.output_limit),
            ("derivative_filter_s", self.derivative_filter_s),
        ];
        for (name, value) in fields {
            if !(value.is_finite() && value >= 0.0) {
                return Err(ControlError::InvalidConfig(format!(
                    "{axis}.{name} = {value} must be finite and non-negative"
                )));
            }
        }
        if self.output_limit <= 0.0 {
            return Err(ControlError::InvalidConfig(format!(
                "{axis}.output_limit must be positive"
            )));
        }
        Ok(())
    }
}

/// One PID axis: proportional, integral with conditional integration (the integral is clamped
/// and frozen while the output saturates in the error's direction) and a filtered derivative of
/// the error, with the output clamped to `output_limit`.
#[derive(Debug, Clone, PartialEq)]
pub struct Pid {
    gains: PidGains,
    integral: f64,
    previous_error: Option<f64>,
    derivative: f64,
}

impl Pid {
    /// A controller at rest (zero integral, no derivative history).
    pub fn new(gains: PidGains) -> Result<Self, ControlError> {
        gains.validate("pid")?;
        Ok(Self {
            gains,
            integral: 0.0,
            previous_error: None,
            derivative: 0.0,
        })
    }

    /// Forgets the integral and the derivative history.
    pub fn reset(&mut self) {
        self.integral = 0.0;
        self.previous_error = None;
        self.derivative = 0.0;
    }

    /// The current integral of the error (error units times seconds).
    pub fn integral(&self) -> f64 {
        self.integral
    }

    /// The gains.
    pub fn gains(&self) -> PidGains {
        self.gains
    }

    /// One control period: the saturated output for `error` after `dt_s` seconds. A non-finite
    /// error or a non-positive or non-finite `dt_s` gives 0 and leaves the state untouched.
    pub fn update(&mut self, error: f64, dt_s: f64) -> f64 {
        let Some((pd, candidate)) = self.prepare(error, dt_s) else {
            return 0.0;
        };
        let g = self.gains;
        let unsaturated = pd + g.ki * candidate;
        // Conditional integration: integrate only while that does not push the output further
        // into saturation.
        if !(unsaturated.abs() > g.output_limit && unsaturated * error > 0.0) {
            self.integral = candidate;
        }
        (pd + g.ki * self.integral).clamp(-g.output_limit, g.output_limit)
    }

    /// Advances the derivative filter and returns the proportional plus derivative output and
    /// the clamped integral this step would have; `None` (state untouched) on non-finite input.
    fn prepare(&mut self, error: f64, dt_s: f64) -> Option<(f64, f64)> {
        if !(error.is_finite() && dt_s.is_finite() && dt_s > 0.0) {
            return None;
        }
        let g = self.gains;
        if let Some(previous) = self.previous_error {
            let raw = (error - previous) / dt_s;
            let alpha = dt_s / (g.derivative_filter_s + dt_s);
            self.derivative += alpha * (raw - self.derivative);
        }
        self.previous_error = Some(error);
        let candidate = (self.integral + error * dt_s).clamp(-g.integral_limit, g.integral_limit);
        Some((g.kp * error + g.kd * self.derivative, candidate))
    }
}

/// The gains of the pose controller: one set shared by the world x and y axes, one for heading.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PosePidConfig {
    /// Position gains (1/s); `output_limit` bounds the planar speed, m/s.
    pub linear: PidGains,
    /// Heading gains (1/s); `output_limit` bounds the yaw rate, rad/s.
    pub angular: PidGains,
}

impl Default for PosePidConfig {
    fn default() -> Self {
        Self {
            linear: PidGains::default(),
            angular: PidGains {
                kp: 1.5,
                ki: 0.15,
                kd: 0.05,
                integral_limit: 0.2,
                output_limit: 0.8,
                derivative_filter_s: 0.1,
            },
        }
    }
}

impl PosePidConfig {
    /// Checks both sets of gains.
    pub fn validate(&self) -> Result<(), ControlError> {
        self.linear.validate("linear")?;
        self.angular.validate("angular")
    }
}

/// The planar pose controller: PID on the world-frame x and y errors and the wrapped heading
/// error, the world velocity saturated as a vector (so the direction of travel is kept) and
/// rotated into the body frame at the current heading.
#[derive(Debug, Clone, PartialEq)]
pub struct PosePid {
    config: PosePidConfig,
    x: Pid,
    y: Pid,
    theta: Pid,
}

impl PosePid {
    /// A controller at rest.
    pub fn new(config: PosePidConfig) -> Result<Self, ControlError> {
        config.validate()?;
        Ok(Self {
            config,
            x: Pid::new(config.linear)?,
            y: Pid::new(config.linear)?,
            theta: Pid::new(config.angular)?,
        })
    }

    /// The gains.
    pub fn config(&self) -> PosePidConfig {
        self.config
    }

    /// Forgets the integrals and derivative histories (call between targets).
    pub fn reset(&mut self) {
        self.x.reset();
        self.y.reset();
        self.theta.reset();
    }

    /// One control period: the body-frame twist that moves the rover from `current` towards
    /// `target`, `dt_s` seconds after the previous call. Non-finite poses or a non-positive
    /// `dt_s` give a zero twist.
    pub fn step(&mut self, current: Pose2, target: Pose2, dt_s: f64) -> Twist2 {
        if !(current.is_finite() && target.is_finite() && dt_s.is_finite() && dt_s > 0.0) {
            return Twist2::default();
        }
        let ex = target.x_m - current.x_m;
        let ey = target.y_m - current.y_m;
        let etheta = wrap_angle_rad(target.theta_rad - current.theta_rad);
        // The two position axes saturate together, as a vector, so that the direction of travel
        // is kept; their integrals are frozen while that vector saturates along the error.
        let (Some((pdx, cx)), Some((pdy, cy))) =
            (self.x.prepare(ex, dt_s), self.y.prepare(ey, dt_s))
        else {
            return Twist2::default();
        };
        let ki = self.config.linear.ki;
        let limit = self.config.linear.output_limit;
        let (ux, uy) = (pdx + ki * cx, pdy + ki * cy);
        if !(ux.hypot(uy) > limit && ux * ex + uy * ey > 0.0) {
            self.x.integral = cx;
            self.y.integral = cy;
        }
        let mut vx_world = pdx + ki * self.x.integral;
        let mut vy_world = pdy + ki * self.y.integral;
        let speed = vx_world.hypot(vy_world);
        if speed > limit {
            vx_world *= limit / speed;
            vy_world *= limit / speed;
        }
        let wz = self.theta.update(etheta, dt_s);
        let (s, c) = current.theta_rad.sin_cos();
        Twist2 {
            vx_mps: c * vx_world + s * vy_world,
            vy_mps: -s * vx_world + c * vy_world,
            wz_radps: wz,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::{FRAC_PI_2, PI};

    fn gains(kp: f64, ki: f64, kd: f64) -> PidGains {
        PidGains {
            kp,
            ki,
            kd,
            integral_limit: 1.0,
            output_limit: 10.0,
            derivative_filter_s: 0.0,
        }
    }

    #[test]
    fn proportional_integral_and_derivative_terms_add_up() {
        let mut pid = Pid::new(gains(2.0, 0.5, 0.1)).unwrap();
        // First call: no derivative history.
        let u0 = pid.update(1.0, 0.1);
        assert!((u0 - (2.0 + 0.5 * 0.1)).abs() < 1e-12, "{u0}");
        // Second call: integral 0.1 + 0.05 = 0.15; derivative (0.5 - 1.0) / 0.1 = -5.
        let u1 = pid.update(0.5, 0.1);
        assert!((u1 - (1.0 + 0.5 * 0.15 - 0.5)).abs() < 1e-12, "{u1}");
        assert!((pid.integral() - 0.15).abs() < 1e-12);
    }

    #[test]
    fn output_saturates_and_integral_does_not_wind_up() {
        let mut pid = Pid::new(PidGains {
            output_limit: 0.5,
            integral_limit: 10.0,
            ..gains(1.0, 1.0, 0.0)
        })
        .unwrap();
        for _ in 0..100 {
            let u = pid.update(2.0, 0.1);
            assert!((u - 0.5).abs() < 1e-12);
        }
        // Saturated the whole time in the error's direction: nothing was integrated.
        assert_eq!(pid.integral(), 0.0);
        // The error reverses: the output follows at once instead of unwinding a large integral.
        let u = pid.update(-0.2, 0.1);
        assert!((u - (-0.2 - 0.02)).abs() < 1e-12, "{u}");
    }

    #[test]
    fn integral_is_clamped_to_its_limit() {
        let mut pid = Pid::new(PidGains {
            integral_limit: 0.3,
            ..gains(0.0, 1.0, 0.0)
        })
        .unwrap();
        for _ in 0..50 {
            pid.update(1.0, 0.1);
        }
        assert!((pid.integral() - 0.3).abs() < 1e-12);
    }

    #[test]
    fn world_error_becomes_a_body_frame_twist() {
        let mut pid = PosePid::new(PosePidConfig {
            linear: gains(1.0, 0.0, 0.0),
            angular: gains(1.0, 0.0, 0.0),
        })
        .unwrap();
        // Facing +y, a target 0.2 m along world +x is 0.2 m to the rover's right (-y body).
        let current = Pose2::new(1.0, 1.0, FRAC_PI_2);
        let target = Pose2::new(1.2, 1.0, FRAC_PI_2);
        let t = pid.step(current, target, 0.05);
        assert!(
            t.vx_mps.abs() < 1e-12 && (t.vy_mps + 0.2).abs() < 1e-12,
            "{t:?}"
        );
        assert!(t.wz_radps.abs() < 1e-12);
    }

    #[test]
    fn heading_error_is_wrapped_the_short_way_round() {
        let mut pid = PosePid::new(PosePidConfig {
            linear: gains(1.0, 0.0, 0.0),
            angular: gains(1.0, 0.0, 0.0),
        })
        .unwrap();
        // From 170 degrees to -170 degrees is +20 degrees (counter-clockwise), not -340.
        let current = Pose2::new(0.0, 0.0, 170f64.to_radians());
        let target = Pose2::new(0.0, 0.0, -170f64.to_radians());
        let t = pid.step(current, target, 0.05);
        assert!((t.wz_radps - 20f64.to_radians()).abs() < 1e-9, "{t:?}");
        let t = pid.step(
            Pose2::new(0.0, 0.0, PI - 0.01),
            Pose2::new(0.0, 0.0, -PI + 0.01),
            0.05,
        );
        assert!(t.wz_radps > 0.0);
    }

    #[test]
    fn planar_speed_saturates_along_the_direction_of_travel() {
        let mut pid = PosePid::new(PosePidConfig::default()).unwrap();
        let t = pid.step(Pose2::new(0.0, 0.0, 0.0), Pose2::new(3.0, 4.0, 0.0), 0.05);
        let speed = t.vx_mps.hypot(t.vy_mps);
        assert!((speed - 0.25).abs() < 1e-12, "{t:?}");
        assert!((t.vy_mps / t.vx_mps - 4.0 / 3.0).abs() < 1e-9);
    }

    #[test]
    fn non_finite_input_gives_a_zero_twist_and_bad_gains_are_rejected() {
        let mut pid = PosePid::new(PosePidConfig::default()).unwrap();
        let nan = Pose2 {
            x_m: f64::NAN,
            y_m: 0.0,
            theta_rad: 0.0,
        };
        assert_eq!(pid.step(nan, Pose2::default(), 0.05), Twist2::default());
        assert_eq!(
            pid.step(Pose2::default(), Pose2::new(1.0, 0.0, 0.0), 0.0),
            Twist2::default()
        );
        let bad = PosePidConfig {
            linear: PidGains {
                kp: -1.0,
                ..PidGains::default()
            },
            ..PosePidConfig::default()
        };
        let err = PosePid::new(bad).unwrap_err();
        assert!(err.to_string().contains("linear.kp"), "{err}");
    }
}
