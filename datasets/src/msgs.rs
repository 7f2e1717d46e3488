//! The ROS 2 messages of a Continuum log: plain structs, their CDR encoding and their `ros2msg`
//! schema text (the `.msg` definitions with the dependent definitions appended after
//! `================================================================================` and
//! `MSG: pkg/Type` lines, as `ros2 bag` writes them).
//!
//! The structs are flat records for this hand-written codec (a header is its stamp and frame,
//! a pose its position and quaternion as arrays); `hal::ros2::msgs` mirrors the `.msg`
//! definitions field for field for serde, and the tests decode each codec's bytes with the
//! other. What both must agree on, type names, stamps and headings, is `hal::ros_msg`.

use hal::ros_msg;

use crate::cdr::{CdrReader, CdrWriter};

pub use hal::ros_msg::{quaternion_to_yaw, seconds_to_ns, yaw_to_quaternion};

const SEP: &str =
    "\n================================================================================\nMSG: ";

const TIME: &str = "int32 sec\nuint32 nanosec";
const HEADER: &str = "builtin_interfaces/Time stamp\nstring frame_id";
const POINT: &str = "float64 x\nfloat64 y\nfloat64 z";
const QUATERNION: &str = "float64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1";
const POSE: &str = "Point position\nQuaternion orientation";
const VECTOR3: &str = "float64 x\nfloat64 y\nfloat64 z";

fn schema(main: &str, deps: &[(&str, &str)]) -> String {
    let mut s = main.to_string();
    for (name, text) in deps {
        s.push_str(SEP);
        s.push_str(name);
        s.push('\n');
        s.push_str(text);
    }
    s.push('\n');
    s
}

/// The schema name and `ros2msg` text of each message type we write.
pub fn schema_text(name: &str) -> Option<String> {
    let header = [
        ("std_msgs/Header", HEADER),
        ("builtin_interfaces/Time", TIME),
    ];
    Some(match name {
        IMAGE => schema(
            "std_msgs/Header header\nuint32 height\nuint32 width\nstring encoding\nuint8 is_bigendian\nuint32 step\nuint8[] data",
            &header,
        ),
        POSE_STAMPED => schema(
            "std_msgs/Header header\nPose pose",
            &[
                header[0],
                header[1],
                ("geometry_msgs/Pose", POSE),
                ("geometry_msgs/Point", POINT),
                ("geometry_msgs/Quaternion", QUATERNION),
            ],
        ),
        TWIST => schema(
            "Vector3 linear\nVector3 angular",
            &[("geometry_msgs/Vector3", VECTOR3)],
        ),
        CAMERA_INFO => schema(
            "std_msgs/Header header\nuint32 height\nuint32 width\nstring distortion_model\nfloat64[] d\nfloat64[9] k\nfloat64[9] r\nfloat64[12] p\nuint32 binning_x\nuint32 binning_y\nRegionOfInterest roi",
            &[
                header[0],
                header[1],
                (
                    "sensor_msgs/RegionOfInterest",
                    "uint32 x_offset\nuint32 y_offset\nuint32 height\nuint32 width\nbool do_rectify",
                ),
            ],
        ),
        BOOL => schema("bool data", &[]),
        STRING => schema("string data", &[]),
        OCCUPANCY_GRID => schema(
            "std_msgs/Header header\nMapMetaData info\nint8[] data",
            &[
                header[0],
                header[1],
                (
                    "nav_msgs/MapMetaData",
                    "builtin_interfaces/Time map_load_time\nfloat32 resolution\nuint32 width\nuint32 height\ngeometry_msgs/Pose origin",
                ),
                ("geometry_msgs/Pose", POSE),
                ("geometry_msgs/Point", POINT),
                ("geometry_msgs/Quaternion", QUATERNION),
            ],
        ),
        _ => return None,
    })
}

/// `sensor_msgs/msg/Image`.
pub const IMAGE: &str = ros_msg::IMAGE.full;
/// `sensor_msgs/msg/CameraInfo`.
pub const CAMERA_INFO: &str = ros_msg::CAMERA_INFO.full;
/// `geometry_msgs/msg/PoseStamped`.
pub const POSE_STAMPED: &str = ros_msg::POSE_STAMPED.full;
/// `nav_msgs/msg/Odometry` (read, as rovers publish their localisation so).
pub const ODOMETRY: &str = ros_msg::ODOMETRY.full;
/// `geometry_msgs/msg/Twist`.
pub const TWIST: &str = ros_msg::TWIST.full;
/// `std_msgs/msg/Bool`.
pub const BOOL: &str = ros_msg::BOOL.full;
/// `std_msgs/msg/String`.
pub const STRING: &str = ros_msg::STRING.full;
/// `nav_msgs/msg/OccupancyGrid`.
pub const OCCUPANCY_GRID: &str = ros_msg::OCCUPANCY_GRID.full;

/// `builtin_interfaces/Time` and `std_msgs/Header` together: a stamp and a frame id.
#[derive(Debug, Clone, PartialEq)]
pub struct Header {
    /// Whole seconds.
    pub sec: i32,
    /// Nanoseconds past `sec`.
    pub nanosec: u32,
    /// The coordinate frame.
    pub frame_id: String,
}

impl Header {
    /// A header stamped `stamp_s` seconds, to the nearest nanosecond (negative or non-finite
    /// stamps become 0).
    pub fn at(stamp_s: f64, frame_id: &str) -> Self {
        let (sec, nanosec) = ros_msg::stamp_from_seconds(stamp_s);
        Self {
            sec,
            nanosec,
            frame_id: frame_id.to_string(),
        }
    }

    /// The stamp, seconds.
    pub fn stamp_s(&self) -> f64 {
        ros_msg::stamp_seconds(self.sec, self.nanosec)
    }

    fn write(&self, w: &mut CdrWriter) {
        w.i32(self.sec);
        w.u32(self.nanosec);
        w.string(&self.frame_id);
    }

    fn read(r: &mut CdrReader) -> Result<Self, String> {
        Ok(Self {
            sec: r.i32("header.stamp.sec")?,
            nanosec: r.u32("header.stamp.nanosec")?,
            frame_id: r.string("header.frame_id")?,
        })
    }
}

/// `sensor_msgs/msg/Image`.
#[derive(Debug, Clone, PartialEq)]
pub struct ImageMsg {
    /// Stamp and frame.
    pub header: Header,
    /// Rows.
    pub height: u32,
    /// Columns.
    pub width: u32,
    /// The ROS encoding name (`rgb8`, `bgr8`, `mono8`, ...).
    pub encoding: String,
    /// 1 when multi-byte pixels are big-endian.
    pub is_bigendian: u8,
    /// Bytes per row.
    pub step: u32,
    /// `step * height` bytes.
    pub data: Vec<u8>,
}

/// `sensor_msgs/msg/CameraInfo`: the intrinsics of a pinhole camera and how its images were
/// binned and cropped. `k[0] == 0` means uncalibrated (then `d`, `k`, `r` and `p` are zero).
#[derive(Debug, Clone, PartialEq)]
pub struct CameraInfoMsg {
    /// Stamp and the camera's optical frame.
    pub header: Header,
    /// Rows of the full image the camera was calibrated at.
    pub height: u32,
    /// Columns of the full image the camera was calibrated at.
    pub width: u32,
    /// The distortion model of `d` (`plumb_bob`, `rational_polynomial`, ...).
    pub distortion_model: String,
    /// Distortion coefficients.
    pub d: Vec<f64>,
    /// Row-major 3 x 3 intrinsic matrix: `fx 0 cx; 0 fy cy; 0 0 1`, pixels.
    pub k: [f64; 9],
    /// Row-major 3 x 3 rectification rotation.
    pub r: [f64; 9],
    /// Row-major 3 x 4 projection matrix of the rectified image.
    pub p: [f64; 12],
    /// Pixels binned together horizontally (0 or 1: none).
    pub binning_x: u32,
    /// Pixels binned together vertically (0 or 1: none).
    pub binning_y: u32,
    /// The region of interest: x offset, y offset, height, width (all 0: the full image).
    pub roi: [u32; 4],
    /// Whether the region should be rectified.
    pub roi_do_rectify: bool,
}

impl CameraInfoMsg {
    /// The focal lengths (x, y) in pixels of the images as published (after binning), when
    /// the camera is calibrated.
    pub fn focal_px(&self) -> Option<(f64, f64)> {
        let bin = |b: u32| f64::from(b.max(1));
        let (fx, fy) = (
            self.k[0] / bin(self.binning_x),
            self.k[4] / bin(self.binning_y),
        );
        (fx.is_finite() && fy.is_finite() && fx > 0.0 && fy > 0.0).then_some((fx, fy))
    }

    /// The size (width, height) of the images as published: the region of interest when one
    /// is set, else the full image, after binning.
    pub fn image_size(&self) -> (u32, u32) {
        let [_, _, roi_h, roi_w] = self.roi;
        let (w, h) = if roi_w > 0 && roi_h > 0 {
            (roi_w, roi_h)
        } else {
            (self.width, self.height)
        };
        (w / self.binning_x.max(1), h / self.binning_y.max(1))
    }
}

/// `geometry_msgs/msg/PoseStamped`.
#[derive(Debug, Clone, PartialEq)]
pub struct PoseStampedMsg {
    /// Stamp and frame.
    pub header: Header,
    /// Position x, y, z, metres.
    pub position: [f64; 3],
    /// Orientation quaternion x, y, z, w.
    pub orientation: [f64; 4],
}

/// `nav_msgs/msg/Odometry`.
#[derive(Debug, Clone, PartialEq)]
pub struct OdometryMsg {
    /// Stamp and the pose's frame (`odom` or `map`).
    pub header: Header,
    /// The body frame (`base_link`).
    pub child_frame_id: String,
    /// Position x, y, z, metres.
    pub position: [f64; 3],
    /// Orientation quaternion x, y, z, w.
    pub orientation: [f64; 4],
    /// Row-major 6 x 6 covariance of the pose.
    pub pose_covariance: [f64; 36],
    /// Linear x, y, z and angular x, y, z velocity in the body frame.
    pub twist: [f64; 6],
    /// Row-major 6 x 6 covariance of the twist.
    pub twist_covariance: [f64; 36],
}

/// `geometry_msgs/msg/Twist`.
#[derive(Debug, Clone, PartialEq)]
pub struct TwistMsg {
    /// Linear velocity x, y, z, m/s.
    pub linear: [f64; 3],
    /// Angular velocity x, y, z, rad/s.
    pub angular: [f64; 3],
}

/// `nav_msgs/msg/OccupancyGrid`.
#[derive(Debug, Clone, PartialEq)]
pub struct OccupancyGridMsg {
    /// Stamp and frame.
    pub header: Header,
    /// `info.map_load_time`.
    pub map_load_time: Header,
    /// Cell edge, metres.
    pub resolution: f32,
    /// Columns.
    pub width: u32,
    /// Rows.
    pub height: u32,
    /// Origin position x, y, z, metres.
    pub origin_position: [f64; 3],
    /// Origin orientation x, y, z, w.
    pub origin_orientation: [f64; 4],
    /// `width * height` cells, row-major from the origin, 0..100 or -1 (unknown).
    pub data: Vec<i8>,
}

/// A decoded message of one of the types we know.
#[derive(Debug, Clone, PartialEq)]
pub enum RosMsg {
    /// An image.
    Image(ImageMsg),
    /// A camera's intrinsics.
    CameraInfo(Box<CameraInfoMsg>),
    /// A pose.
    PoseStamped(PoseStampedMsg),
    /// Odometry (a pose with covariance and a twist).
    Odometry(Box<OdometryMsg>),
    /// A velocity command.
    Twist(TwistMsg),
    /// A flag.
    Bool(bool),
    /// Text.
    String(String),
    /// A grid map.
    OccupancyGrid(OccupancyGridMsg),
}

impl RosMsg {
    /// The ROS 2 type name.
    pub fn type_name(&self) -> &'static str {
        match self {
            RosMsg::Image(_) => IMAGE,
            RosMsg::CameraInfo(_) => CAMERA_INFO,
            RosMsg::PoseStamped(_) => POSE_STAMPED,
            RosMsg::Odometry(_) => ODOMETRY,
            RosMsg::Twist(_) => TWIST,
            RosMsg::Bool(_) => BOOL,
            RosMsg::String(_) => STRING,
            RosMsg::OccupancyGrid(_) => OCCUPANCY_GRID,
        }
    }

    /// CDR encoding with the encapsulation header.
    pub fn encode(&self) -> Vec<u8> {
        let mut w = CdrWriter::new();
        match self {
            RosMsg::Image(m) => {
                m.header.write(&mut w);
                w.u32(m.height);
                w.u32(m.width);
                w.string(&m.encoding);
                w.u8(m.is_bigendian);
                w.u32(m.step);
                w.bytes(&m.data);
            }
            RosMsg::CameraInfo(m) => {
                m.header.write(&mut w);
                w.u32(m.height);
                w.u32(m.width);
                w.string(&m.distortion_model);
                w.u32(m.d.len() as u32);
                let matrices = m.k.iter().chain(&m.r).chain(&m.p);
                for v in m.d.iter().chain(matrices) {
                    w.f64(*v);
                }
                w.u32(m.binning_x);
                w.u32(m.binning_y);
                for v in m.roi {
                    w.u32(v);
                }
                w.u8(u8::from(m.roi_do_rectify));
            }
            RosMsg::PoseStamped(m) => {
                m.header.write(&mut w);
                write_pose(&mut w, m.position, m.orientation);
            }
            RosMsg::Odometry(m) => {
                m.header.write(&mut w);
                w.string(&m.child_frame_id);
                write_pose(&mut w, m.position, m.orientation);
                let rest = m.pose_covariance.iter().chain(&m.twist);
                for v in rest.chain(&m.twist_covariance) {
                    w.f64(*v);
                }
            }
            RosMsg::Twist(m) => {
                for v in m.linear.iter().chain(&m.angular) {
                    w.f64(*v);
                }
            }
            RosMsg::Bool(b) => w.u8(u8::from(*b)),
            RosMsg::String(s) => w.string(s),
            RosMsg::OccupancyGrid(m) => {
                m.header.write(&mut w);
                w.i32(m.map_load_time.sec);
                w.u32(m.map_load_time.nanosec);
                w.f32(m.resolution);
                w.u32(m.width);
                w.u32(m.height);
                write_pose(&mut w, m.origin_position, m.origin_orientation);
                let bytes: Vec<u8> = m.data.iter().map(|&v| v as u8).collect();
                w.bytes(&bytes);
            }
        }
        w.finish()
    }

    /// Decodes a message of the named type; `None` for a type we do not know.
    pub fn decode(type_name: &str, data: &[u8]) -> Option<Result<Self, String>> {
        let kind = normalise_type(type_name)?;
        Some(decode_known(kind, data))
    }
}

/// `pkg/msg/Type` for the spellings `pkg/msg/Type` and `pkg/Type`.
fn normalise_type(name: &str) -> Option<&'static str> {
    [
        IMAGE,
        CAMERA_INFO,
        POSE_STAMPED,
        ODOMETRY,
        TWIST,
        BOOL,
        STRING,
        OCCUPANCY_GRID,
    ]
    .into_iter()
    .find(|t| *t == name || t.replacen("/msg/", "/", 1) == name)
}

fn write_pose(w: &mut CdrWriter, p: [f64; 3], q: [f64; 4]) {
    for v in p.iter().chain(&q) {
        w.f64(*v);
    }
}

fn read_pose(r: &mut CdrReader) -> Result<([f64; 3], [f64; 4]), String> {
    let p = [
        r.f64("position.x")?,
        r.f64("position.y")?,
        r.f64("position.z")?,
    ];
    let q = [
        r.f64("orientation.x")?,
        r.f64("orientation.y")?,
        r.f64("orientation.z")?,
        r.f64("orientation.w")?,
    ];
    Ok((p, q))
}

fn decode_known(kind: &str, data: &[u8]) -> Result<RosMsg, String> {
    let mut r = CdrReader::new(data)?;
    Ok(match kind {
        IMAGE => RosMsg::Image(ImageMsg {
            header: Header::read(&mut r)?,
            height: r.u32("height")?,
            width: r.u32("width")?,
            encoding: r.string("encoding")?,
            is_bigendian: r.u8("is_bigendian")?,
            step: r.u32("step")?,
            data: r.bytes("data")?.to_vec(),
        }),
        CAMERA_INFO => RosMsg::CameraInfo(Box::new(read_camera_info(&mut r)?)),
        POSE_STAMPED => {
            let header = Header::read(&mut r)?;
            let (position, orientation) = read_pose(&mut r)?;
            RosMsg::PoseStamped(PoseStampedMsg {
                header,
                position,
                orientation,
            })
        }
        ODOMETRY => {
            let header = Header::read(&mut r)?;
            let child_frame_id = r.string("child_frame_id")?;
            let (position, orientation) = read_pose(&mut r)?;
            let mut f64s = |what: &str, out: &mut [f64]| -> Result<(), String> {
                for v in out.iter_mut() {
                    *v = r.f64(what)?;
                }
                Ok(())
            };
            let mut pose_covariance = [0.0; 36];
            f64s("pose.covariance", &mut pose_covariance)?;
            let mut twist = [0.0; 6];
            f64s("twist.twist", &mut twist)?;
            let mut twist_covariance = [0.0; 36];
            f64s("twist.covariance", &mut twist_covariance)?;
            RosMsg::Odometry(Box::new(OdometryMsg {
                header,
                child_frame_id,
                position,
                orientation,
                pose_covariance,
                twist,
                twist_covariance,
            }))
        }
        TWIST => RosMsg::Twist(TwistMsg {
            linear: [r.f64("linear.x")?, r.f64("linear.y")?, r.f64("linear.z")?],
            angular: [
                r.f64("angular.x")?,
                r.f64("angular.y")?,
                r.f64("angular.z")?,
            ],
        }),
        BOOL => RosMsg::Bool(r.u8("data")? != 0),
        STRING => RosMsg::String(r.string("data")?),
        _ => {
            let header = Header::read(&mut r)?;
            let map_load_time = Header {
                sec: r.i32("info.map_load_time.sec")?,
                nanosec: r.u32("info.map_load_time.nanosec")?,
                frame_id: String::new(),
            };
            let resolution = r.f32("info.resolution")?;
            let width = r.u32("info.width")?;
            let height = r.u32("info.height")?;
            let (origin_position, origin_orientation) = read_pose(&mut r)?;
            let data = r.bytes("data")?.iter().map(|&b| b as i8).collect();
            RosMsg::OccupancyGrid(OccupancyGridMsg {
                header,
                map_load_time,
                resolution,
                width,
                height,
                origin_position,
                origin_orientation,
                data,
            })
        }
    })
}

fn read_camera_info(r: &mut CdrReader) -> Result<CameraInfoMsg, String> {
    let header = Header::read(r)?;
    let height = r.u32("height")?;
    let width = r.u32("width")?;
    let distortion_model = r.string("distortion_model")?;
    // Each coefficient is read from the message: a count larger than the message ends in an
    // error at its end, not in an allocation of that size.
    let n = r.u32("d")?;
    let mut d = Vec::new();
    for _ in 0..n {
        d.push(r.f64("d")?);
    }
    let mut read = |what: &str, out: &mut [f64]| -> Result<(), String> {
        for v in out.iter_mut() {
            *v = r.f64(what)?;
        }
        Ok(())
    };
    let (mut k, mut rot, mut p) = ([0.0; 9], [0.0; 9], [0.0; 12]);
    read("k", &mut k)?;
    read("r", &mut rot)?;
    read("p", &mut p)?;
    Ok(CameraInfoMsg {
        header,
        height,
        width,
        distortion_model,
        d,
        k,
        r: rot,
        p,
        binning_x: r.u32("binning_x")?,
        binning_y: r.u32("binning_y")?,
        roi: [
            r.u32("roi.x_offset")?,
            r.u32("roi.y_offset")?,
            r.u32("roi.height")?,
            r.u32("roi.width")?,
        ],
        roi_do_rectify: r.u8("roi.do_rectify")? != 0,
    })
}
