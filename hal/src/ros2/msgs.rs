//! The ROS 2 messages the backend speaks, as serde structs whose fields follow the `.msg`
//! definitions field for field (CDR is positional: order and widths are the wire format). Type
//! names, stamps and headings follow [`crate::ros_msg`], as the mission logs do.

use serde::de::{Error as _, SeqAccess, Visitor};
use serde::ser::SerializeTuple as _;
use serde::{Deserialize, Deserializer, Serialize, Serializer};

use crate::error::HalError;
use crate::frame::{Frame, PixelEncoding, RowImage};
use crate::geometry::{Pose2, Twist2};
use crate::ros_msg::{quaternion_to_yaw, stamp_from_seconds, stamp_seconds, yaw_to_quaternion};

/// `builtin_interfaces/msg/Time`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Time {
    /// Whole seconds.
    pub sec: i32,
    /// Nanoseconds past `sec`.
    pub nanosec: u32,
}

impl Time {
    /// A stamp of `seconds` to the nearest nanosecond (negative or non-finite become 0).
    pub fn from_seconds(seconds: f64) -> Self {
        let (sec, nanosec) = stamp_from_seconds(seconds);
        Self { sec, nanosec }
    }

    /// The stamp in seconds.
    pub fn seconds(&self) -> f64 {
        stamp_seconds(self.sec, self.nanosec)
    }
}

/// `std_msgs/msg/Header`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Header {
    /// Stamp.
    pub stamp: Time,
    /// Coordinate frame.
    pub frame_id: String,
}

/// `sensor_msgs/msg/Image`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Image {
    /// Stamp and camera frame.
    pub header: Header,
    /// Rows.
    pub height: u32,
    /// Columns.
    pub width: u32,
    /// Pixel encoding (`rgb8`, `bgr8`, `mono8` are accepted).
    pub encoding: String,
    /// 1 if multi-byte values are big-endian.
    pub is_bigendian: u8,
    /// Bytes per row.
    pub step: u32,
    /// `step * height` bytes.
    pub data: Vec<u8>,
}

/// `geometry_msgs/msg/Point`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Point {
    /// x, metres.
    pub x: f64,
    /// y, metres.
    pub y: f64,
    /// z, metres.
    pub z: f64,
}

/// `geometry_msgs/msg/Vector3`.
pub type Vector3 = Point;

/// `geometry_msgs/msg/Quaternion`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Quaternion {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
    /// w.
    pub w: f64,
}

impl Default for Quaternion {
    fn default() -> Self {
        Self {
            x: 0.0,
            y: 0.0,
            z: 0.0,
            w: 1.0,
        }
    }
}

/// `geometry_msgs/msg/Pose`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Pose {
    /// Position.
    pub position: Point,
    /// Orientation.
    pub orientation: Quaternion,
}

/// `geometry_msgs/msg/PoseStamped`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct PoseStamped {
    /// Stamp and frame (`map`).
    pub header: Header,
    /// The pose.
    pub pose: Pose,
}

/// A `float64[36]` covariance (a fixed-size array: no length on the wire).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Covariance(pub [f64; 36]);

impl Default for Covariance {
    fn default() -> Self {
        Self([0.0; 36])
    }
}

impl Serialize for Covariance {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut t = s.serialize_tuple(36)?;
        for v in &self.0 {
            t.serialize_element(v)?;
        }
        t.end()
    }
}

impl<'de> Deserialize<'de> for Covariance {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = Covariance;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("36 float64 values")
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Covariance, A::Error> {
                let mut out = [0.0; 36];
                for (i, v) in out.iter_mut().enumerate() {
                    *v = seq
                        .next_element()?
                        .ok_or_else(|| A::Error::invalid_length(i, &self))?;
                }
                Ok(Covariance(out))
            }
        }
        d.deserialize_tuple(36, V)
    }
}

/// `geometry_msgs/msg/PoseWithCovariance`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct PoseWithCovariance {
    /// The pose.
    pub pose: Pose,
    /// Its covariance.
    pub covariance: Covariance,
}

/// `geometry_msgs/msg/Twist`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Twist {
    /// Linear velocity, m/s, body frame.
    pub linear: Vector3,
    /// Angular velocity, rad/s.
    pub angular: Vector3,
}

/// `geometry_msgs/msg/TwistWithCovariance`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct TwistWithCovariance {
    /// The twist.
    pub twist: Twist,
    /// Its covariance.
    pub covariance: Covariance,
}

/// `nav_msgs/msg/Odometry`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Odometry {
    /// Stamp and the pose's frame.
    pub header: Header,
    /// The twist's frame.
    pub child_frame_id: String,
    /// The pose.
    pub pose: PoseWithCovariance,
    /// The twist.
    pub twist: TwistWithCovariance,
}

/// `std_msgs/msg/Bool`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Bool {
    /// The flag.
    pub data: bool,
}

/// `std_srvs/srv/SetBool` request.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct SetBoolRequest {
    /// The state asked for.
    pub data: bool,
}

impl ros2_client::Message for SetBoolRequest {}

/// `std_srvs/srv/SetBool` response.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct SetBoolResponse {
    /// Whether the switch took effect.
    pub success: bool,
    /// What happened, for people.
    pub message: String,
}

impl ros2_client::Message for SetBoolResponse {}

/// `nav_msgs/msg/MapMetaData`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct MapMetaData {
    /// When the map was loaded.
    pub map_load_time: Time,
    /// Cell edge, metres.
    pub resolution: f32,
    /// Columns.
    pub width: u32,
    /// Rows.
    pub height: u32,
    /// The pose of cell (0, 0)'s corner.
    pub origin: Pose,
}

/// `nav_msgs/msg/OccupancyGrid`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct OccupancyGrid {
    /// Stamp and frame.
    pub header: Header,
    /// Geometry.
    pub info: MapMetaData,
    /// Row-major cells from the origin, 0..=100 or -1.
    pub data: Vec<i8>,
}

fn invalid(what: &str, detail: String) -> HalError {
    HalError::InvalidData {
        what: what.to_string(),
        detail,
    }
}

/// The layout of a received image.
fn rows(img: &Image) -> RowImage<'_> {
    RowImage {
        width: img.width,
        height: img.height,
        encoding: &img.encoding,
        step: img.step,
        data: &img.data,
    }
}

/// Checks a received image's header against its data without decoding it
/// ([`RowImage::check`]). On success, the encoding.
pub fn check_image(img: &Image, max_bytes: usize) -> Result<PixelEncoding, HalError> {
    rows(img)
        .check(max_bytes)
        .map_err(|d| invalid("arm camera image", d))
}

/// A received image as a frame stamped `stamp_s`, once [`check_image`] accepts it (row padding
/// is removed).
pub fn image_to_frame(img: &Image, stamp_s: f64, max_bytes: usize) -> Result<Frame, HalError> {
    rows(img)
        .to_frame(stamp_s, max_bytes)
        .map_err(|d| invalid("arm camera image", d))
}

/// A frame as an image message.
pub fn frame_to_image(frame: &Frame, stamp: Time, frame_id: &str) -> Image {
    Image {
        header: Header {
            stamp,
            frame_id: frame_id.to_string(),
        },
        height: frame.height,
        width: frame.width,
        encoding: frame.encoding.ros_name().to_string(),
        is_bigendian: 0,
        step: frame.width * frame.encoding.channels() as u32,
        data: frame.data.clone(),
    }
}

/// A pose as a planar pose: finite position, a quaternion that can be normalised; the yaw is
/// taken about z (REP-103: x forward, y left, z up).
pub fn pose_to_pose2(pose: &Pose) -> Result<Pose2, HalError> {
    let q = pose.orientation;
    let p = pose.position;
    let norm = (q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w).sqrt();
    if ![p.x, p.y, p.z, q.x, q.y, q.z, q.w]
        .iter()
        .all(|v| v.is_finite())
        || norm < 1e-6
    {
        return Err(invalid(
            "localisation",
            format!(
                "a pose that is not finite or whose orientation is not a rotation: position \
                 ({}, {}, {}), quaternion (x {}, y {}, z {}, w {})",
                p.x, p.y, p.z, q.x, q.y, q.z, q.w
            ),
        ));
    }
    let yaw = quaternion_to_yaw([q.x / norm, q.y / norm, q.z / norm, q.w / norm]);
    Ok(Pose2::new(p.x, p.y, yaw))
}

/// A planar pose as a pose (z = 0, rotation about z).
pub fn pose2_to_pose(pose: Pose2) -> Pose {
    let [x, y, z, w] = yaw_to_quaternion(pose.theta_rad);
    Pose {
        position: Point {
            x: pose.x_m,
            y: pose.y_m,
            z: 0.0,
        },
        orientation: Quaternion { x, y, z, w },
    }
}

/// A body-frame twist as a message.
pub fn twist_to_msg(t: Twist2) -> Twist {
    Twist {
        linear: Point {
            x: t.vx_mps,
            y: t.vy_mps,
            z: 0.0,
        },
        angular: Point {
            x: 0.0,
            y: 0.0,
            z: t.wz_radps,
        },
    }
}

/// A received twist as a planar command; non-finite values are refused.
pub fn msg_to_twist(t: &Twist) -> Result<Twist2, HalError> {
    let v = [t.linear.x, t.linear.y, t.angular.z];
    if !v.iter().all(|x| x.is_finite()) {
        return Err(invalid(
            "drive command",
            format!(
                "a twist that is not finite: linear ({}, {}) m/s, angular {} rad/s",
                v[0], v[1], v[2]
            ),
        ));
    }
    Ok(Twist2 {
        vx_mps: v[0],
        vy_mps: v[1],
        wz_radps: v[2],
    })
}
