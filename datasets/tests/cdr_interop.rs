//! The recorder's hand-written CDR against an independent codec: every message type we write
//! (and `nav_msgs/msg/Odometry`, which we read from rover bags) decodes with `cdr-encoding`
//! (the codec of ros2-client) into the `hal::ros2` message structs, field for field, and what
//! `cdr-encoding` writes decodes with ours.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use byteorder::LittleEndian;
use datasets::msgs::{
    CameraInfoMsg, Header, ImageMsg, OccupancyGridMsg, OdometryMsg, PoseStampedMsg, RosMsg,
    TwistMsg, BOOL, CAMERA_INFO, IMAGE, OCCUPANCY_GRID, ODOMETRY, POSE_STAMPED, TWIST,
};
use hal::ros2::msgs as ros;
use hal::Stamped;

/// Our encoding without its 4-byte encapsulation header (little-endian CDR), decoded by
/// `cdr-encoding`; all the bytes must be consumed.
fn theirs<T: serde::de::DeserializeOwned>(msg: &RosMsg) -> T {
    let bytes = msg.encode();
    assert_eq!(&bytes[..2], &[0, 1], "CDR_LE encapsulation");
    let body = &bytes[4..];
    let (value, used) = cdr_encoding::from_bytes::<T, LittleEndian>(body).unwrap();
    assert!(
        body.len() - used < 4,
        "{} of {} bytes left over",
        body.len() - used,
        body.len()
    );
    value
}

/// `cdr-encoding`'s bytes with an encapsulation header, decoded by ours.
fn ours<T: serde::Serialize>(type_name: &str, value: &T) -> RosMsg {
    let mut bytes = vec![0, 1, 0, 0];
    bytes.extend(cdr_encoding::to_vec::<T, LittleEndian>(value).unwrap());
    RosMsg::decode(type_name, &bytes).unwrap().unwrap()
}

fn header() -> Header {
    Header {
        sec: 12,
        nanosec: 345_000_000,
        frame_id: "map".into(),
    }
}

#[test]
fn images_agree_both_ways() {
    let msg = ImageMsg {
        header: header(),
        height: 2,
        width: 3,
        encoding: "rgb8".into(),
        is_bigendian: 0,
        step: 9,
        data: (0..18).collect(),
    };
    let img: ros::Image = theirs(&RosMsg::Image(msg.clone()));
    assert_eq!(
        (img.header.stamp.sec, img.header.stamp.nanosec),
        (12, 345_000_000)
    );
    assert_eq!(img.header.frame_id, "map");
    assert_eq!((img.height, img.width, img.step), (2, 3, 9));
    assert_eq!(img.encoding, "rgb8");
    assert_eq!(img.data, msg.data);
    assert_eq!(ours(IMAGE, &img), RosMsg::Image(msg));
}

#[test]
fn poses_twists_and_flags_agree_both_ways() {
    let msg = PoseStampedMsg {
        header: header(),
        position: [1.5, -2.25, 0.0],
        orientation: [0.0, 0.0, 0.6, 0.8],
    };
    let p: ros::PoseStamped = theirs(&RosMsg::PoseStamped(msg.clone()));
    assert_eq!(
        (
            p.pose.position.x,
            p.pose.position.y,
            p.pose.orientation.z,
            p.pose.orientation.w
        ),
        (1.5, -2.25, 0.6, 0.8)
    );
    assert_eq!(ours(POSE_STAMPED, &p), RosMsg::PoseStamped(msg));

    let twist = TwistMsg {
        linear: [0.1, -0.2, 0.0],
        angular: [0.0, 0.0, 0.3],
    };
    let t: ros::Twist = theirs(&RosMsg::Twist(twist.clone()));
    assert_eq!((t.linear.x, t.linear.y, t.angular.z), (0.1, -0.2, 0.3));
    assert_eq!(ours(TWIST, &t), RosMsg::Twist(twist));

    let b: ros::Bool = theirs(&RosMsg::Bool(true));
    assert!(b.data);
    assert_eq!(ours(BOOL, &ros::Bool { data: false }), RosMsg::Bool(false));
}

/// `sensor_msgs/msg/RegionOfInterest`, field for field (hal has no CameraInfo).
#[derive(Debug, PartialEq, serde::Serialize, serde::Deserialize)]
struct RegionOfInterest {
    x_offset: u32,
    y_offset: u32,
    height: u32,
    width: u32,
    do_rectify: bool,
}

/// `sensor_msgs/msg/CameraInfo`, field for field.
#[derive(Debug, PartialEq, serde::Serialize, serde::Deserialize)]
struct CameraInfo {
    header: ros::Header,
    height: u32,
    width: u32,
    distortion_model: String,
    d: Vec<f64>,
    k: [f64; 9],
    r: [f64; 9],
    p: [f64; 12],
    binning_x: u32,
    binning_y: u32,
    roi: RegionOfInterest,
}

#[test]
fn camera_info_agrees_both_ways() {
    let mut p = [0.0; 12];
    (p[0], p[2], p[5], p[6], p[10]) = (601.0, 321.5, 602.0, 241.5, 1.0);
    let msg = CameraInfoMsg {
        header: header(),
        height: 960,
        width: 1280,
        distortion_model: "plumb_bob".into(),
        d: vec![-0.25, 0.07, 0.001, -0.0005, 0.0],
        k: [600.0, 0.0, 640.5, 0.0, 600.5, 480.5, 0.0, 0.0, 1.0],
        r: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
        p,
        binning_x: 2,
        binning_y: 2,
        roi: [8, 4, 480, 640],
        roi_do_rectify: true,
    };
    let c: CameraInfo = theirs(&RosMsg::CameraInfo(Box::new(msg.clone())));
    assert_eq!((c.width, c.height, c.binning_x), (1280, 960, 2));
    assert_eq!(c.distortion_model, "plumb_bob");
    assert_eq!(c.d, msg.d);
    assert_eq!((c.k, c.r, c.p), (msg.k, msg.r, msg.p));
    assert_eq!(
        c.roi,
        RegionOfInterest {
            x_offset: 8,
            y_offset: 4,
            height: 480,
            width: 640,
            do_rectify: true
        }
    );
    assert_eq!(ours(CAMERA_INFO, &c), RosMsg::CameraInfo(Box::new(msg)));
    // An empty distortion vector (an uncalibrated camera) keeps the matrices aligned.
    let bare = CameraInfo {
        d: Vec::new(),
        distortion_model: String::new(),
        ..c
    };
    let RosMsg::CameraInfo(back) = ours("sensor_msgs/CameraInfo", &bare) else {
        panic!("not a camera_info")
    };
    assert_eq!((back.k, back.p, back.binning_y), (bare.k, bare.p, 2));
}

#[test]
fn occupancy_grids_agree_both_ways() {
    let msg = OccupancyGridMsg {
        header: header(),
        map_load_time: Header {
            sec: 3,
            nanosec: 4,
            frame_id: String::new(),
        },
        resolution: 0.4,
        width: 3,
        height: 2,
        origin_position: [0.0, 0.0, 0.0],
        origin_orientation: [0.0, 0.0, 0.0, 1.0],
        data: vec![0, 50, 100, -1, 7, 33],
    };
    let g: ros::OccupancyGrid = theirs(&RosMsg::OccupancyGrid(msg.clone()));
    assert_eq!(
        (g.info.width, g.info.height, g.info.resolution),
        (3, 2, 0.4)
    );
    assert_eq!(
        (g.info.map_load_time.sec, g.info.map_load_time.nanosec),
        (3, 4)
    );
    assert_eq!(g.data, msg.data);
    assert_eq!(ours(OCCUPANCY_GRID, &g), RosMsg::OccupancyGrid(msg));
}

#[test]
fn odometry_agrees_both_ways_and_reads_as_a_pose() {
    let mut pose_covariance = [0.0; 36];
    pose_covariance[0] = 0.01;
    pose_covariance[35] = 0.02;
    let msg = OdometryMsg {
        header: header(),
        child_frame_id: "base_link".into(),
        position: [4.0, 3.0, 0.0],
        orientation: [0.0, 0.0, 0.0, 1.0],
        pose_covariance,
        twist: [0.1, 0.0, 0.0, 0.0, 0.0, 0.05],
        twist_covariance: [0.5; 36],
    };
    let o: ros::Odometry = theirs(&RosMsg::Odometry(Box::new(msg.clone())));
    assert_eq!(o.child_frame_id, "base_link");
    assert_eq!((o.pose.pose.position.x, o.pose.pose.position.y), (4.0, 3.0));
    assert_eq!(o.pose.covariance.0, pose_covariance);
    assert_eq!(
        (o.twist.twist.linear.x, o.twist.twist.angular.z),
        (0.1, 0.05)
    );
    assert_eq!(o.twist.covariance.0, [0.5; 36]);
    assert_eq!(ours(ODOMETRY, &o), RosMsg::Odometry(Box::new(msg)));
    // The spelling rosbag2 writes (`nav_msgs/Odometry`) is the same type.
    let mut bytes = vec![0, 1, 0, 0];
    bytes.extend(cdr_encoding::to_vec::<_, LittleEndian>(&o).unwrap());
    assert!(matches!(
        RosMsg::decode("nav_msgs/Odometry", &bytes),
        Some(Ok(RosMsg::Odometry(_)))
    ));
    // A rover's localisation on Odometry replays as its planar pose.
    let logged = datasets::LogMessage {
        topic: "/localization/pose".into(),
        schema: "nav_msgs/msg/Odometry".into(),
        encoding: "cdr".into(),
        sequence: 0,
        log_time_ns: 0,
        data: bytes,
        channel_metadata: Default::default(),
    };
    let Stamped {
        value: pose,
        stamp_s: stamp,
    } = logged.pose().unwrap();
    assert_eq!((pose.x_m, pose.y_m, pose.theta_rad), (4.0, 3.0, 0.0));
    assert!((stamp - 12.345).abs() < 1e-9);
}

#[test]
fn an_unknown_schema_is_an_error_naming_the_message() {
    let m = datasets::LogMessage {
        topic: "/weird".into(),
        schema: "foo_msgs/msg/Bar".into(),
        encoding: "cdr".into(),
        sequence: 7,
        log_time_ns: 2_000_000_000,
        data: vec![0, 1, 0, 0],
        channel_metadata: Default::default(),
    };
    let text = m.decode().unwrap_err().to_string();
    assert!(
        text.contains("/weird") && text.contains("foo_msgs/msg/Bar"),
        "{text}"
    );
    // A known type in an encoding other than CDR is not decoded either.
    let json = datasets::LogMessage {
        schema: "std_msgs/msg/Bool".into(),
        encoding: "json".into(),
        ..m
    };
    assert!(json.decode().unwrap_err().to_string().contains("json"));
}
