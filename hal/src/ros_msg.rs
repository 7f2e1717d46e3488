//! What the ROS 2 backend (feature `ros2`) and the mission logs (which are written and read
//! without a ROS 2 stack) must agree on about ROS 2 messages: the type names, how a time in
//! seconds becomes a `builtin_interfaces/msg/Time`, and how a planar heading becomes an
//! orientation quaternion (REP-103: rotation about z, counter-clockwise).

/// A ROS 2 interface type: its package, its name and the full `pkg/msg/Name` (or `pkg/srv/Name`)
/// that schemas and bags carry.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct RosType {
    /// The package (`sensor_msgs`).
    pub package: &'static str,
    /// The type's name in its package (`Image`).
    pub name: &'static str,
    /// `package/msg/name` or, for a service, `package/srv/name`.
    pub full: &'static str,
}

macro_rules! ros_type {
    ($package:literal, $kind:literal, $name:literal) => {
        RosType {
            package: $package,
            name: $name,
            full: concat!($package, "/", $kind, "/", $name),
        }
    };
}

/// `sensor_msgs/msg/Image`.
pub const IMAGE: RosType = ros_type!("sensor_msgs", "msg", "Image");
/// `sensor_msgs/msg/CameraInfo`.
pub const CAMERA_INFO: RosType = ros_type!("sensor_msgs", "msg", "CameraInfo");
/// `geometry_msgs/msg/PoseStamped`.
pub const POSE_STAMPED: RosType = ros_type!("geometry_msgs", "msg", "PoseStamped");
/// `nav_msgs/msg/Odometry`.
pub const ODOMETRY: RosType = ros_type!("nav_msgs", "msg", "Odometry");
/// `geometry_msgs/msg/Twist`.
pub const TWIST: RosType = ros_type!("geometry_msgs", "msg", "Twist");
/// `std_msgs/msg/Bool`.
pub const BOOL: RosType = ros_type!("std_msgs", "msg", "Bool");
/// `std_msgs/msg/String`.
pub const STRING: RosType = ros_type!("std_msgs", "msg", "String");
/// `nav_msgs/msg/OccupancyGrid`.
pub const OCCUPANCY_GRID: RosType = ros_type!("nav_msgs", "msg", "OccupancyGrid");
/// `std_srvs/srv/SetBool`.
pub const SET_BOOL: RosType = ros_type!("std_srvs", "srv", "SetBool");

/// Seconds to whole nanoseconds, rounded (negative or non-finite become 0, too large the
/// largest).
pub fn seconds_to_ns(seconds: f64) -> u64 {
    if seconds.is_finite() && seconds > 0.0 {
        // `as` saturates at u64::MAX.
        (seconds * 1e9).round() as u64
    } else {
        0
    }
}

/// A time in seconds as the `sec` and `nanosec` of a ROS 2 stamp, to the nearest nanosecond
/// (negative or non-finite become 0; past `i32::MAX` seconds, the last stamp there is).
pub fn stamp_from_seconds(seconds: f64) -> (i32, u32) {
    let ns = seconds_to_ns(seconds);
    match i32::try_from(ns / 1_000_000_000) {
        Ok(sec) => (sec, (ns % 1_000_000_000) as u32),
        Err(_) => (i32::MAX, 999_999_999),
    }
}

/// A ROS 2 stamp in seconds.
pub fn stamp_seconds(sec: i32, nanosec: u32) -> f64 {
    f64::from(sec) + f64::from(nanosec) * 1e-9
}

/// The unit quaternion `[x, y, z, w]` of a rotation by `yaw_rad` about z.
pub fn yaw_to_quaternion(yaw_rad: f64) -> [f64; 4] {
    let (s, c) = (yaw_rad / 2.0).sin_cos();
    [0.0, 0.0, s, c]
}

/// The yaw of a unit quaternion `[x, y, z, w]` (the rotation about z, radians in (-pi, pi]).
pub fn quaternion_to_yaw(q: [f64; 4]) -> f64 {
    let [x, y, z, w] = q;
    (2.0 * (w * z + x * y)).atan2(1.0 - 2.0 * (y * y + z * z))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn type_names_are_package_kind_and_name() {
        assert_eq!(IMAGE.full, "sensor_msgs/msg/Image");
        assert_eq!((IMAGE.package, IMAGE.name), ("sensor_msgs", "Image"));
        assert_eq!(SET_BOOL.full, "std_srvs/srv/SetBool");
    }

    #[test]
    fn stamps_round_to_the_nanosecond_and_saturate() {
        // 12.345 s is 12.344999999... in binary: rounded, not cut, to 345 000 000 ns.
        assert_eq!(stamp_from_seconds(12.345), (12, 345_000_000));
        assert_eq!(stamp_from_seconds(1000.25), (1000, 250_000_000));
        assert_eq!(stamp_from_seconds(0.999_999_999_7), (1, 0));
        assert_eq!(stamp_from_seconds(-1.0), (0, 0));
        assert_eq!(stamp_from_seconds(f64::NAN), (0, 0));
        assert_eq!(stamp_from_seconds(1e12), (i32::MAX, 999_999_999));
        assert!((stamp_seconds(12, 345_000_000) - 12.345).abs() < 1e-12);
    }

    #[test]
    fn headings_round_trip_through_quaternions() {
        for yaw in [0.0, 0.3, -2.0, std::f64::consts::PI - 1e-9] {
            let q = yaw_to_quaternion(yaw);
            assert!((q.iter().map(|v| v * v).sum::<f64>() - 1.0).abs() < 1e-12);
            assert!((quaternion_to_yaw(q) - yaw).abs() < 1e-12, "{yaw}");
        }
        // A quarter turn left: z = sin(pi/4), w = cos(pi/4).
        let q = yaw_to_quaternion(std::f64::consts::FRAC_PI_2);
        assert!((q[2] - q[3]).abs() < 1e-15 && (q[3] - 0.5f64.sqrt()).abs() < 1e-15);
    }
}
