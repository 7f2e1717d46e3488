//! The camera model from `sensor_msgs/msg/CameraInfo`: our recorder writes one beside every
//! frame, and a replay takes the ground sampling from a third-party bag's calibrated
//! `camera_info` and the camera's height above the ground, given values first, with an error
//! naming what is missing when nothing gives it.

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod support;

use std::collections::BTreeMap;

use datasets::msgs::{
    schema_text, CameraInfoMsg, Header, ImageMsg, PoseStampedMsg, RosMsg, CAMERA_INFO, IMAGE,
    POSE_STAMPED,
};
use datasets::{
    read_log, read_log_bytes, CameraSettings, CameraSource, DatasetError, RecorderOptions, Replay,
    Topics,
};
use support::{no_camera_settings, record_session, temp_file};

#[test]
fn the_recorder_writes_an_uncalibrated_camera_info_beside_every_frame() {
    let path = temp_file("camera-info.mcap");
    let (frames, _) = record_session(&path, RecorderOptions::default(), 3);
    let log = read_log(&path).unwrap();
    let topics = Topics::default();
    assert_eq!(topics.camera_info(), "/arm_camera/camera_info");
    let infos: Vec<_> = log
        .messages
        .iter()
        .filter(|m| m.topic == "/arm_camera/camera_info")
        .collect();
    assert_eq!(infos.len(), frames.len());
    for (m, f) in infos.iter().zip(&frames) {
        assert_eq!(m.schema, CAMERA_INFO);
        let RosMsg::CameraInfo(info) = m.decode().unwrap() else {
            panic!("not a camera_info")
        };
        assert_eq!((info.width, info.height), (f.width, f.height));
        assert!((info.header.stamp_s() - f.stamp_s).abs() < 1e-9);
        assert_eq!(info.header.frame_id, "arm_camera");
        assert_eq!(info.focal_px(), None, "our camera has no focal length");
    }
    // The replay's model: the ground sampling and footprint from the channel metadata.
    let replay = Replay::from_contents(&log, &topics, &no_camera_settings()).unwrap();
    let c = hal::ArmCamera::model(&replay);
    let sim = simrover::SimConfig::default().camera;
    assert_eq!(c.ground_sampling_m, sim.ground_sampling_m);
    assert_eq!(
        (c.centre_x_m, c.centre_y_m),
        (sim.centre_x_m, sim.centre_y_m)
    );
    assert_eq!(
        replay.camera_origin().ground_sampling,
        CameraSource::ChannelMetadata
    );
    // Given values come first.
    let given = CameraSettings {
        ground_sampling_m: Some(0.001),
        centre_m: Some((0.3, -0.1)),
        ..no_camera_settings()
    };
    let replay = Replay::from_contents(&log, &topics, &given).unwrap();
    let c = hal::ArmCamera::model(&replay);
    assert_eq!(
        (c.ground_sampling_m, c.centre_x_m, c.centre_y_m),
        (0.001, 0.3, -0.1)
    );
    assert_eq!(replay.camera_origin().centre, CameraSource::Given);
    std::fs::remove_file(&path).unwrap();
}

/// A calibrated 1280 x 960 camera binned by 2 to 640 x 480: 600 px of focal length become 300.
fn calibrated() -> CameraInfoMsg {
    CameraInfoMsg {
        header: Header::at(0.0, "cam_optical"),
        height: 960,
        width: 1280,
        distortion_model: "plumb_bob".into(),
        d: vec![0.0; 5],
        k: [600.0, 0.0, 640.0, 0.0, 600.0, 480.0, 0.0, 0.0, 1.0],
        r: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
        p: [
            600.0, 0.0, 640.0, 0.0, 0.0, 600.0, 480.0, 0.0, 0.0, 0.0, 1.0, 0.0,
        ],
        binning_x: 2,
        binning_y: 2,
        roi: [0; 4],
        roi_do_rectify: false,
    }
}

/// A rosbag2-like recording of another rover: frames on `/cam/image_rect`, the camera's
/// `camera_info` beside them (if any), poses; no channel metadata.
fn third_party_bag(info: Option<&CameraInfoMsg>) -> Vec<u8> {
    let mut out = std::io::Cursor::new(Vec::new());
    let mut w = mcap::WriteOptions::new()
        .profile("ros2")
        .compression(None)
        .create(&mut out)
        .unwrap();
    let mut channel = |topic: &str, ty: &str| {
        let schema = w
            .add_schema(ty, "ros2msg", schema_text(ty).unwrap().as_bytes())
            .unwrap();
        w.add_channel(schema, topic, "cdr", &BTreeMap::new())
            .unwrap()
    };
    let (image, camera, pose) = (
        channel("/cam/image_rect", IMAGE),
        channel("/cam/camera_info", CAMERA_INFO),
        channel("/pose", POSE_STAMPED),
    );
    for k in 0..3u32 {
        let t = 1.0 + f64::from(k);
        let ns = (t * 1e9) as u64;
        let mut put = |channel_id: u16, msg: RosMsg| {
            let header = mcap::records::MessageHeader {
                channel_id,
                sequence: k,
                log_time: ns,
                publish_time: ns,
            };
            w.write_to_known_channel(&header, &msg.encode()).unwrap();
        };
        put(
            pose,
            RosMsg::PoseStamped(PoseStampedMsg {
                header: Header::at(t, "map"),
                position: [1.0 + 0.1 * f64::from(k), 1.0, 0.0],
                orientation: [0.0, 0.0, 0.0, 1.0],
            }),
        );
        put(
            image,
            RosMsg::Image(ImageMsg {
                header: Header::at(t, "cam_optical"),
                height: 480,
                width: 640,
                encoding: "rgb8".into(),
                is_bigendian: 0,
                step: 640 * 3,
                data: vec![90; 640 * 480 * 3],
            }),
        );
        if let Some(info) = info {
            let mut info = info.clone();
            info.header = Header::at(t, "cam_optical");
            put(camera, RosMsg::CameraInfo(Box::new(info)));
        }
    }
    w.finish().unwrap();
    drop(w);
    out.into_inner()
}

fn topics() -> Topics {
    Topics {
        image: "/cam/image_rect".into(),
        pose: "/pose".into(),
        ..Topics::default()
    }
}

fn replay(bag: &[u8], settings: &CameraSettings) -> Result<Replay, DatasetError> {
    let log = read_log_bytes("bag.mcap", bag).unwrap();
    Replay::from_contents(&log, &topics(), settings)
}

fn camera_error(result: Result<Replay, DatasetError>) -> String {
    match result {
        Err(e @ DatasetError::Camera { .. }) => e.to_string(),
        Err(other) => panic!("not a camera error: {other}"),
        Ok(_) => panic!("a camera model where there is none"),
    }
}

#[test]
fn a_third_party_bag_takes_its_ground_sampling_from_camera_info_and_the_camera_height() {
    let bag = third_party_bag(Some(&calibrated()));
    let height = CameraSettings {
        height_above_ground_m: Some(0.15),
        ..no_camera_settings()
    };
    let r = replay(&bag, &height).unwrap();
    let c = hal::ArmCamera::model(&r);
    // 0.15 m over 300 px.
    assert!((c.ground_sampling_m - 0.0005).abs() < 1e-15, "{c:?}");
    assert_eq!((c.width, c.height), (640, 480));
    assert_eq!(r.camera_origin().ground_sampling, CameraSource::CameraInfo);
    // A mounting is not in CameraInfo: the footprint centre is the default unless given.
    assert_eq!(r.camera_origin().centre, CameraSource::Default);
    assert_eq!(
        (c.centre_x_m, c.centre_y_m),
        no_camera_settings().default_centre_m
    );
    // A given ground sampling takes precedence over camera_info.
    let given = CameraSettings {
        ground_sampling_m: Some(0.002),
        ..height
    };
    let r = replay(&bag, &given).unwrap();
    assert_eq!(hal::ArmCamera::model(&r).ground_sampling_m, 0.002);
    assert_eq!(r.camera_origin().ground_sampling, CameraSource::Given);
    // Without the height the focal length is not enough, and the error says so.
    let text = camera_error(replay(&bag, &no_camera_settings()));
    assert!(
        text.contains("bag.mcap") && text.contains("height above the ground"),
        "{text}"
    );
}

#[test]
fn camera_info_that_cannot_give_the_ground_sampling_is_an_error_naming_why() {
    let height = CameraSettings {
        height_above_ground_m: Some(0.15),
        ..no_camera_settings()
    };
    let uncalibrated = CameraInfoMsg {
        k: [0.0; 9],
        ..calibrated()
    };
    let text = camera_error(replay(&third_party_bag(Some(&uncalibrated)), &height));
    assert!(text.contains("uncalibrated"), "{text}");
    let stretched = CameraInfoMsg {
        k: [600.0, 0.0, 640.0, 0.0, 630.0, 480.0, 0.0, 0.0, 1.0],
        ..calibrated()
    };
    let text = camera_error(replay(&third_party_bag(Some(&stretched)), &height));
    assert!(text.contains("square pixels"), "{text}");
    let unbinned = CameraInfoMsg {
        binning_x: 1,
        binning_y: 1,
        ..calibrated()
    };
    let text = camera_error(replay(&third_party_bag(Some(&unbinned)), &height));
    assert!(
        text.contains("1280x960 images, but the frames are 640x480"),
        "{text}"
    );
    // A region of interest of the frames' size matches them, unbinned.
    let cropped = CameraInfoMsg {
        roi: [320, 240, 480, 640],
        ..unbinned
    };
    let r = replay(&third_party_bag(Some(&cropped)), &height).unwrap();
    assert!((hal::ArmCamera::model(&r).ground_sampling_m - 0.00025).abs() < 1e-15);
    // No camera_info at all, nothing stored, nothing given.
    let text = camera_error(replay(&third_party_bag(None), &no_camera_settings()));
    assert!(
        text.contains("no ground sampling distance") && text.contains("/cam/camera_info"),
        "{text}"
    );
    let text = camera_error(replay(&third_party_bag(None), &height));
    assert!(
        text.contains("no camera_info on /cam/camera_info"),
        "{text}"
    );
}
