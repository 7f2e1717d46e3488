//! Recording a rover to MCAP and reading it back: what goes in comes out, a truncated file reads
//! up to its break, and the replay hands the frames back with their lamp state and pose.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use datasets::msgs::{
    Header, ImageMsg, OccupancyGridMsg, PoseStampedMsg, RosMsg, TwistMsg, IMAGE, OCCUPANCY_GRID,
    POSE_STAMPED,
};
mod support;

use datasets::{read_log, read_log_bytes, LogInfo, Recorder, RecorderOptions, Replay, Topics};
use hal::{ArmCamera, Localization};
use proptest::prelude::*;
use simrover::{MarsLab, SimConfig};
use support::{no_camera_settings, record_session, temp_file};

#[test]
fn what_is_recorded_reads_back_exactly() {
    let path = temp_file("round-trip.mcap");
    let (frames, poses) = record_session(&path, RecorderOptions::default(), 3);
    let log = read_log(&path).unwrap();
    assert!(log.damage.is_none());
    let info = LogInfo::of(&log);
    let topic = |name: &str| info.topics.iter().find(|t| t.topic == name).unwrap();
    let t = Topics::default();
    assert_eq!(topic(&t.image).count, frames.len());
    assert_eq!(topic(&t.image).schema, IMAGE);
    assert_eq!(topic(&t.pose).count, poses.len());
    assert_eq!(topic(&t.pose).schema, POSE_STAMPED);
    assert_eq!(topic("/belief/location_type_0").schema, OCCUPANCY_GRID);
    assert!(log.messages.iter().all(|m| m.encoding == "cdr"));
    let images: Vec<_> = log.messages.iter().filter(|m| m.topic == t.image).collect();
    for (m, f) in images.iter().zip(&frames) {
        let back = m.frame().unwrap();
        assert_eq!(back.data, f.data);
        assert_eq!(
            (back.width, back.height, back.encoding),
            (f.width, f.height, f.encoding)
        );
        assert!((back.stamp_s - f.stamp_s).abs() < 1e-9);
    }
    let recorded: Vec<_> = log.messages.iter().filter(|m| m.topic == t.pose).collect();
    for (m, p) in recorded.iter().zip(&poses) {
        let back = m.pose().unwrap().value;
        assert!((back.x_m - p.x_m).abs() < 1e-12 && (back.y_m - p.y_m).abs() < 1e-12);
        assert!((back.theta_rad - p.theta_rad).abs() < 1e-12);
    }
    let grid = log
        .messages
        .iter()
        .find(|m| m.topic == "/belief/location_type_0")
        .unwrap();
    match grid.decode().unwrap() {
        RosMsg::OccupancyGrid(g) => assert_eq!(g.data, vec![0, 50, 100, -1]),
        other => panic!("{other:?}"),
    }
    // The replay hands the frames back with the lamp state and the pose they were taken with.
    let mut replay = Replay::from_contents(&log, &t, &no_camera_settings()).unwrap();
    assert_eq!(replay.frame_count(), frames.len());
    let lamp: Vec<bool> = std::iter::from_fn(|| replay.next_recorded().map(|r| r.uv_on)).collect();
    assert_eq!(lamp[..2], [false, true]);
    assert!(lamp[2..].iter().all(|on| !on));
    std::fs::remove_file(&path).unwrap();
}

#[test]
fn a_truncated_log_reads_up_to_its_break() {
    let path = temp_file("truncated.mcap");
    let options = RecorderOptions {
        flush_interval_s: 0.5,
        ..RecorderOptions::default()
    };
    record_session(&path, options, 12);
    let bytes = std::fs::read(&path).unwrap();
    let full = read_log_bytes("full", &bytes).unwrap();
    let key = |m: &datasets::LogMessage| (m.topic.clone(), m.sequence);
    let mut last = 0;
    for fraction in [0.35, 0.6, 0.85, 0.99] {
        let cut = (bytes.len() as f64 * fraction) as usize;
        let part = read_log_bytes("part", &bytes[..cut]).unwrap();
        assert!(part.damage.is_some(), "a cut at {fraction} went unnoticed");
        assert!(
            part.messages.len() >= last,
            "fewer messages from a longer prefix"
        );
        assert!(
            !part.messages.is_empty(),
            "nothing read from {fraction} of the file"
        );
        last = part.messages.len();
        // What is read is exactly the beginning of the whole log.
        for (a, b) in part.messages.iter().zip(&full.messages) {
            assert_eq!(key(a), key(b));
            assert_eq!(a.data, b.data);
        }
    }
    assert!(
        last > full.messages.len() / 2,
        "{last} of {}",
        full.messages.len()
    );
    // Not MCAP at all: an error naming the file, not a panic.
    let err = read_log_bytes("junk.mcap", b"this is not an MCAP file at all").unwrap_err();
    assert!(err.to_string().contains("junk.mcap"), "{err}");
    let err = read_log_bytes("head.mcap", &bytes[..6]).unwrap_err();
    assert!(err.to_string().contains("head.mcap"), "{err}");
    std::fs::remove_file(&path).unwrap();
}

#[test]
fn a_corrupt_chunk_is_skipped_and_the_rest_of_the_log_is_read() {
    let path = temp_file("corrupt.mcap");
    let options = RecorderOptions {
        flush_interval_s: 0.5,
        ..RecorderOptions::default()
    };
    record_session(&path, options, 12);
    let mut bytes = std::fs::read(&path).unwrap();
    let full = read_log_bytes("full", &bytes).unwrap();
    assert!(full.damage.is_none());
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    let mut chunks = summary.chunk_indexes.clone();
    chunks.sort_by_key(|c| c.chunk_start_offset);
    assert!(chunks.len() >= 3, "{} chunks", chunks.len());
    // Scramble the middle of a chunk in the middle of the file.
    let victim = &chunks[chunks.len() / 2];
    let at = (victim.chunk_start_offset + victim.chunk_length / 2) as usize;
    for b in &mut bytes[at..at + 64] {
        *b = !*b;
    }
    let part = read_log_bytes("corrupt.mcap", &bytes).unwrap();
    let damage = part.damage.as_ref().expect("the damage went unnoticed");
    assert!(damage.to_string().contains("corrupt.mcap"), "{damage}");
    assert!(part.messages.len() < full.messages.len());
    // The messages after the damaged chunk are read, the same as in the whole log.
    let key = |m: &datasets::LogMessage| (m.topic.clone(), m.sequence, m.data.clone());
    let last = full.messages.last().unwrap();
    assert!(
        part.messages.iter().any(|m| key(m) == key(last)),
        "the log's last message was lost with the damaged chunk"
    );
    for m in &part.messages {
        assert!(full.messages.iter().any(|f| key(f) == key(m)));
    }
    std::fs::remove_file(&path).unwrap();
}

#[test]
fn after_a_flush_everything_recorded_is_on_disk_while_recording_goes_on() {
    let path = temp_file("flushed.mcap");
    let lab = MarsLab::new(SimConfig::default(), 3).unwrap();
    // No periodic flush within this test's span: only the explicit one.
    let options = RecorderOptions {
        flush_interval_s: 1e9,
        ..RecorderOptions::default()
    };
    let mut rover = Recorder::create(&path, lab, options).unwrap();
    rover.pose().unwrap();
    rover.capture().unwrap();
    rover.pose().unwrap();
    let on_disk = |path: &std::path::Path| {
        let bytes = std::fs::read(path).unwrap();
        read_log_bytes("open", &bytes).map_or(0, |c| c.messages.len())
    };
    assert_eq!(on_disk(&path), 0, "written before any flush");
    rover.flush().unwrap();
    // Two poses, the frame and its camera_info.
    assert_eq!(on_disk(&path), 4, "a flush left messages in memory");
    // A flush with nothing new writes nothing and is not an error.
    rover.flush().unwrap();
    let (_, stats) = rover.finish();
    assert_eq!(stats.unwrap().messages, 4);
    std::fs::remove_file(&path).unwrap();
}

#[test]
fn a_missing_log_is_an_error_naming_it() {
    let err = read_log(std::path::Path::new("/nonexistent/run.mcap")).unwrap_err();
    assert!(err.to_string().contains("/nonexistent/run.mcap"), "{err}");
}

#[test]
fn a_malformed_image_message_is_reported_not_replayed() {
    // An image whose data is shorter than step x height.
    let bad = RosMsg::Image(ImageMsg {
        header: Header::at(1.0, "arm_camera"),
        height: 4,
        width: 4,
        encoding: "rgb8".into(),
        is_bigendian: 0,
        step: 12,
        data: vec![0; 20],
    });
    let RosMsg::Image(img) = RosMsg::decode(IMAGE, &bad.encode()).unwrap().unwrap() else {
        panic!("not an image")
    };
    assert!(datasets::image_to_frame(&img).is_err());
    let unknown = RosMsg::Image(ImageMsg {
        encoding: "yuv422_weird".into(),
        data: vec![0; 48],
        ..img
    });
    let RosMsg::Image(img) = RosMsg::decode(IMAGE, &unknown.encode()).unwrap().unwrap() else {
        panic!("not an image")
    };
    assert!(datasets::image_to_frame(&img).is_err());
    // Truncated CDR is an error, not a panic.
    let enc = bad.encode();
    assert!(RosMsg::decode(IMAGE, &enc[..enc.len() / 2])
        .unwrap()
        .is_err());
}

proptest! {
    #[test]
    fn messages_survive_cdr(
        stamp in 0.0f64..1e6,
        frame_id in "[a-z_/]{0,12}",
        xyz in proptest::array::uniform3(-1e3f64..1e3),
        yaw in -3.0f64..3.0,
        twist in proptest::array::uniform6(-10.0f64..10.0),
        text in ".{0,40}",
        cells in proptest::collection::vec(-1i8..=100, 1..50),
    ) {
        let header = Header::at(stamp, &frame_id);
        let msgs = vec![
            RosMsg::PoseStamped(PoseStampedMsg {
                header: header.clone(),
                position: xyz,
                orientation: datasets::msgs::yaw_to_quaternion(yaw),
            }),
            RosMsg::Twist(TwistMsg {
                linear: [twist[0], twist[1], twist[2]],
                angular: [twist[3], twist[4], twist[5]],
            }),
            RosMsg::Bool(stamp > 5e5),
            RosMsg::String(text),
            RosMsg::OccupancyGrid(OccupancyGridMsg {
                header: header.clone(),
                map_load_time: header,
                resolution: 0.4,
                width: cells.len() as u32,
                height: 1,
                origin_position: xyz,
                origin_orientation: [0.0, 0.0, 0.0, 1.0],
                data: cells,
            }),
        ];
        for m in msgs {
            let back = RosMsg::decode(m.type_name(), &m.encode()).unwrap().unwrap();
            let expected = match m {
                // map_load_time is a bare stamp on the wire: no frame id.
                RosMsg::OccupancyGrid(mut g) => {
                    g.map_load_time.frame_id.clear();
                    RosMsg::OccupancyGrid(g)
                }
                other => other,
            };
            prop_assert_eq!(back, expected);
        }
    }
}
