//! Recordings for the log tests: a short session of the simulated rover through the recorder,
//! and a walk over the top-level records of an MCAP file to damage it in known places.

#![allow(dead_code, clippy::unwrap_used, clippy::expect_used)]

use datasets::{Recorder, RecorderOptions};
use hal::{ArmCamera, Clock, Localization, OmniDrive, Pose2, Twist2, UvLamp};
use simrover::{MarsLab, SimConfig};

/// A file in this test process's own temporary folder.
pub fn temp_file(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("continuum-datasets-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

/// A short session: a camera frame, a UV frame, some driving. Returns the frames and poses
/// the rover returned, in order.
pub fn record_session(
    path: &std::path::Path,
    options: RecorderOptions,
    drives: usize,
) -> (Vec<hal::Frame>, Vec<Pose2>) {
    record_lab(path, options, drives, SimConfig::default())
}

/// [`record_session`] in a lab of the given configuration.
pub fn record_lab(
    path: &std::path::Path,
    options: RecorderOptions,
    drives: usize,
    config: SimConfig,
) -> (Vec<hal::Frame>, Vec<Pose2>) {
    let lab = MarsLab::new(config, 3).unwrap();
    let mut rover = Recorder::create(path, lab, options).unwrap();
    let mut frames = Vec::new();
    let mut poses = Vec::new();
    poses.push(rover.pose().unwrap().value);
    frames.push(rover.capture().unwrap());
    rover.set_uv(true).unwrap();
    frames.push(rover.capture().unwrap());
    rover.set_uv(false).unwrap();
    for k in 0..drives {
        let wz_radps = if k % 2 == 0 { 0.1 } else { -0.1 };
        rover
            .command(Twist2 {
                vx_mps: 0.05,
                vy_mps: 0.0,
                wz_radps,
            })
            .unwrap();
        rover.wait(0.5).unwrap();
        poses.push(rover.pose().unwrap().value);
        frames.push(rover.capture().unwrap());
    }
    rover.stop().unwrap();
    let now = rover.now_s();
    rover
        .log_belief(now, "location_type_0", 2, 2, 0.4, &[0, 50, 100, -1])
        .unwrap();
    let (_, stats) = rover.finish();
    let stats = stats.unwrap();
    assert!(stats.messages as usize >= frames.len() + poses.len());
    (frames, poses)
}

/// A small whole recording with many chunks (one every half second of rover time), as bytes.
pub fn small_recording(name: &str, drives: usize) -> Vec<u8> {
    let path = temp_file(name);
    let options = RecorderOptions {
        flush_interval_s: 0.5,
        ..RecorderOptions::default()
    };
    record_session(&path, options, drives);
    let bytes = std::fs::read(&path).unwrap();
    std::fs::remove_file(&path).unwrap();
    bytes
}

/// A recording of 64 x 48 frames, a few kilobytes each, with a chunk every half second of
/// rover time: small enough to damage and read hundreds of times in a test.
pub fn tiny_recording(name: &str, drives: usize) -> Vec<u8> {
    let path = temp_file(name);
    let options = RecorderOptions {
        flush_interval_s: 0.5,
        ..RecorderOptions::default()
    };
    let mut config = SimConfig::default();
    config.camera.width = 64;
    config.camera.height = 48;
    record_lab(&path, options, drives, config);
    let bytes = std::fs::read(&path).unwrap();
    std::fs::remove_file(&path).unwrap();
    bytes
}

/// One top-level record of an MCAP file: where it starts, its opcode and its whole length
/// (opcode and length field included).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RecordAt {
    /// Byte offset of the opcode.
    pub offset: usize,
    /// The opcode.
    pub opcode: u8,
    /// 9 + the length field.
    pub len: usize,
}

/// The top-level records of a well-formed MCAP file, from the header to the footer.
pub fn records(bytes: &[u8]) -> Vec<RecordAt> {
    let mut out = Vec::new();
    let mut pos = 8;
    while pos + 9 <= bytes.len() - 8 {
        let opcode = bytes[pos];
        let len = u64::from_le_bytes(bytes[pos + 1..pos + 9].try_into().unwrap()) as usize;
        out.push(RecordAt {
            offset: pos,
            opcode,
            len: 9 + len,
        });
        pos += 9 + len;
    }
    assert_eq!(pos, bytes.len() - 8, "records do not tile the file");
    out
}

/// The chunk records of a well-formed file, in file order.
pub fn chunks(bytes: &[u8]) -> Vec<RecordAt> {
    records(bytes)
        .into_iter()
        .filter(|r| r.opcode == mcap::records::op::CHUNK)
        .collect()
}

/// The bytes with `range` moved to just before `to` (an offset outside `range`).
pub fn move_bytes(bytes: &[u8], range: std::ops::Range<usize>, to: usize) -> Vec<u8> {
    let piece = bytes[range.clone()].to_vec();
    let mut rest: Vec<u8> = bytes[..range.start].to_vec();
    rest.extend_from_slice(&bytes[range.end..]);
    let at = if to > range.start {
        to - piece.len()
    } else {
        to
    };
    rest.splice(at..at, piece);
    rest
}

/// Camera settings that give nothing: the model comes from the log (the default footprint
/// centre is the simulated camera's).
pub fn no_camera_settings() -> datasets::CameraSettings {
    let c = SimConfig::default().camera;
    datasets::CameraSettings {
        ground_sampling_m: None,
        height_above_ground_m: None,
        centre_m: None,
        default_centre_m: (c.centre_x_m, c.centre_y_m),
    }
}
