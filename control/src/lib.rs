//! Pose control of the Continuum rover's omni-directional drive: PID controllers that turn a
//! world-frame pose error into a body-frame velocity command, with angle wrapping, integral
//! anti-windup and output saturation. It depends only on `hal` for poses and twists.
