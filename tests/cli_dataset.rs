//! `continuum mission` records to MCAP; `continuum dataset info|export|eval` read the record.

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod support;
use support::{continuum, temp_dir};

use hal::Stamped;
use std::path::{Path, PathBuf};

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// One recorded random-policy mission (camera and UV actions), shared by the tests below.
fn recorded_mission(dir: &Path) -> PathBuf {
    let (code, stdout, stderr) = continuum(&[
        "mission",
        "--policy",
        "random",
        "--seed",
        "2",
        "--out",
        s(dir),
    ]);
    assert_eq!(code, 0, "{stderr}");
    assert!(stdout.contains("mission.mcap"), "{stdout}");
    dir.join("mission.mcap")
}

#[test]
fn offline_evaluation_of_a_recorded_mission_rebuilds_its_belief() {
    let dir = temp_dir("eval");
    let mcap = recorded_mission(&dir);
    let summary = json(&dir.join("summary.json"));
    let out = dir.join("eval");
    let (code, stdout, stderr) = continuum(&["dataset", "eval", s(&mcap), "--out", s(&out)]);
    assert_eq!(code, 0, "{stderr}");
    assert!(stdout.contains("recognition score"), "{stdout}");
    let eval = json(&out.join("eval.json"));
    assert_eq!(eval["frames"], summary["actions"]);
    assert_eq!(eval["uv_frames"], summary["uv_actions"]);
    assert!(summary["uv_actions"].as_u64().unwrap() > 0);
    // The same frames from the same poses through the same perception and update: the same
    // belief.
    let online = summary["info_gain_nats"].as_f64().unwrap();
    let offline = eval["info_gain_nats"].as_f64().unwrap();
    assert!(
        (online - offline).abs() < 1e-6,
        "online {online}, offline {offline}"
    );
    let r_on = summary["recognition"].as_f64().unwrap();
    let r_off = eval["recognition"].as_f64().unwrap();
    assert!((r_on - r_off).abs() < 1e-9, "recognition {r_on} vs {r_off}");
    assert!(image::open(out.join("report.png")).is_ok());

    // info: every stream with its ROS 2 type.
    let (code, stdout, stderr) = continuum(&["dataset", "info", s(&mcap), "--json"]);
    assert_eq!(code, 0, "{stderr}");
    let info: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    let types: Vec<(String, String, u64)> = info["topics"]
        .as_array()
        .unwrap()
        .iter()
        .map(|t| {
            (
                t["topic"].as_str().unwrap().to_string(),
                t["type"].as_str().unwrap().to_string(),
                t["count"].as_u64().unwrap(),
            )
        })
        .collect();
    let count = |ty: &str| types.iter().filter(|t| t.1 == ty).map(|t| t.2).sum::<u64>();
    assert_eq!(
        count("sensor_msgs/msg/Image"),
        summary["actions"].as_u64().unwrap()
    );
    assert!(count("geometry_msgs/msg/PoseStamped") > 0);
    assert!(count("geometry_msgs/msg/Twist") > 0);
    assert!(count("std_msgs/msg/Bool") > 0);
    assert_eq!(
        count("std_msgs/msg/String"),
        summary["actions"].as_u64().unwrap()
    );
    assert_eq!(
        count("nav_msgs/msg/OccupancyGrid"),
        3 * summary["actions"].as_u64().unwrap() + 1
    );

    // export: one PNG per frame and the poses.
    let exported = dir.join("export");
    let (code, _, stderr) = continuum(&["dataset", "export", s(&mcap), "--out", s(&exported)]);
    assert_eq!(code, 0, "{stderr}");
    let pngs = std::fs::read_dir(&exported)
        .unwrap()
        .filter(|e| {
            e.as_ref()
                .unwrap()
                .path()
                .extension()
                .is_some_and(|x| x == "png")
        })
        .count() as u64;
    assert_eq!(pngs, summary["actions"].as_u64().unwrap());
    let poses = std::fs::read_to_string(exported.join("poses.csv")).unwrap();
    assert_eq!(poses.lines().next().unwrap(), "stamp_s,x_m,y_m,theta_rad");
    assert_eq!(
        poses.lines().count() as u64,
        count("geometry_msgs/msg/PoseStamped") + 1
    );

    // A log cut short (a crash) still reads and evaluates up to the break, and then says that
    // it was only part of the log: exit code 2, naming the file and where it breaks.
    let bytes = std::fs::read(&mcap).unwrap();
    let cut = dir.join("cut.mcap");
    std::fs::write(&cut, &bytes[..bytes.len() * 6 / 10]).unwrap();
    let (code, stdout, stderr) = continuum(&["dataset", "info", s(&cut)]);
    assert_eq!(code, 2, "{stderr}");
    assert!(
        stderr.contains("warning") && stderr.contains("error") && stderr.contains("cut.mcap"),
        "{stderr}"
    );
    assert!(stdout.contains("sensor_msgs/msg/Image"), "{stdout}");
    let (code, _, stderr) = continuum(&["dataset", "eval", s(&cut), "--out", s(&dir.join("cut"))]);
    assert_eq!(code, 2, "{stderr}");
    assert!(
        stderr.contains("not the whole log") && stderr.contains("byte"),
        "{stderr}"
    );
    // A file that lost only what comes after its data section (the summary and footer) lost
    // no message: a warning, exit code 0.
    let tail = dir.join("no-footer.mcap");
    std::fs::write(&tail, &bytes[..bytes.len() - 37]).unwrap();
    let (code, _, stderr) = continuum(&["dataset", "info", s(&tail)]);
    assert_eq!(code, 0, "{stderr}");
    assert!(
        stderr.contains("warning") && stderr.contains("no footer"),
        "{stderr}"
    );
    let part = json(&dir.join("cut").join("eval.json"));
    let frames = part["frames"].as_u64().unwrap();
    assert!(
        frames > 0 && frames < summary["actions"].as_u64().unwrap(),
        "{frames} frames"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bad_logs_are_clear_errors() {
    let dir = temp_dir("bad");
    let junk = dir.join("junk.mcap");
    std::fs::write(&junk, b"not an mcap file").unwrap();
    let out = dir.join("out");
    for args in [
        vec!["dataset", "info", s(&junk)],
        vec!["dataset", "export", s(&junk), "--out", s(&out)],
        vec!["dataset", "eval", s(&junk), "--out", s(&out)],
    ] {
        let (code, _, stderr) = continuum(&args);
        assert_eq!(code, 2, "{args:?}: {stderr}");
        assert!(
            stderr.contains("junk.mcap") && !stderr.contains("panicked"),
            "{stderr}"
        );
    }
    let (code, _, stderr) = continuum(&["dataset", "info", s(&dir.join("absent.mcap"))]);
    assert_eq!(code, 2);
    assert!(stderr.contains("absent.mcap"), "{stderr}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_mission_without_recording_writes_no_log() {
    let dir = temp_dir("norecord");
    let (code, _, stderr) = continuum(&["mission", "--seed", "3", "--no-record", "--out", s(&dir)]);
    assert_eq!(code, 0, "{stderr}");
    assert!(!dir.join("mission.mcap").exists());
    assert!(json(&dir.join("summary.json"))["recording"].is_null());
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A short recording of the simulated rover (frames, poses, drive), a chunk every half second
/// of rover time, made through the recorder directly: quicker than a mission.
fn short_recording(path: &Path) {
    use hal::{ArmCamera, Clock, Localization, OmniDrive, Twist2};
    let lab = simrover::MarsLab::new(simrover::SimConfig::default(), 5).unwrap();
    let options = datasets::RecorderOptions {
        flush_interval_s: 0.5,
        arena_m: Some(lab.arena_m()),
        ..datasets::RecorderOptions::default()
    };
    let mut rover = datasets::Recorder::create(path, lab, options).unwrap();
    for _ in 0..6 {
        rover.pose().unwrap();
        rover.capture().unwrap();
        rover
            .command(Twist2 {
                vx_mps: 0.05,
                vy_mps: 0.0,
                wz_radps: 0.0,
            })
            .unwrap();
        rover.wait(0.5).unwrap();
    }
    rover.finish().1.unwrap();
}

/// The top-level records of a whole MCAP file: (offset, opcode, whole length).
fn records(bytes: &[u8]) -> Vec<(usize, u8, usize)> {
    let mut out = Vec::new();
    let mut pos = 8;
    while pos < bytes.len() - 8 {
        let len = u64::from_le_bytes(bytes[pos + 1..pos + 9].try_into().unwrap()) as usize;
        out.push((pos, bytes[pos], 9 + len));
        pos += 9 + len;
    }
    out
}

#[test]
fn a_killed_recording_is_recovered_into_a_whole_file() {
    let dir = temp_dir("recover");
    let whole = dir.join("run.mcap");
    short_recording(&whole);
    let bytes = std::fs::read(&whole).unwrap();
    let killed = dir.join("killed.mcap");
    std::fs::write(&killed, &bytes[..bytes.len() * 6 / 10]).unwrap();
    let out = dir.join("recovered.mcap");
    let (code, stdout, stderr) = continuum(&["dataset", "recover", s(&killed), s(&out)]);
    assert_eq!(code, 0, "{stderr}");
    assert_eq!(stdout.lines().count(), 1, "{stdout}");
    assert!(stdout.contains("stopped at byte"), "{stdout}");
    let kept: u64 = stdout
        .split("kept ")
        .nth(1)
        .and_then(|t| t.split(' ').next())
        .unwrap()
        .parse()
        .unwrap();
    // The recovered file reads without a warning and holds what recovery said it kept.
    let (code, info, stderr) = continuum(&["dataset", "info", s(&out), "--json"]);
    assert_eq!(code, 0, "{stderr}");
    assert!(!stderr.contains("warning"), "{stderr}");
    let info: serde_json::Value = serde_json::from_str(&info).unwrap();
    assert_eq!(info["messages"].as_u64().unwrap(), kept);
    assert!(info["damaged"].is_null());
    let (_, whole_info, _) = continuum(&["dataset", "info", s(&whole), "--json"]);
    let whole_info: serde_json::Value = serde_json::from_str(&whole_info).unwrap();
    assert!(kept > 0 && kept < whole_info["messages"].as_u64().unwrap());
    // Never over its input.
    let (code, _, stderr) = continuum(&["dataset", "recover", s(&killed), s(&killed)]);
    assert_eq!(code, 2, "{stderr}");
    assert!(stderr.contains("never overwrites"), "{stderr}");
    assert_eq!(
        std::fs::read(&killed).unwrap(),
        &bytes[..bytes.len() * 6 / 10]
    );
    let junk = dir.join("junk.mcap");
    std::fs::write(&junk, b"not a recording").unwrap();
    let (code, _, stderr) = continuum(&["dataset", "recover", s(&junk), s(&dir.join("j.mcap"))]);
    assert_eq!(code, 2, "{stderr}");
    assert!(stderr.contains("junk.mcap"), "{stderr}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn damaged_logs_give_errors_and_never_panic() {
    let dir = temp_dir("damaged");
    let whole = dir.join("run.mcap");
    short_recording(&whole);
    let bytes = std::fs::read(&whole).unwrap();
    let all = records(&bytes);
    // A message index claiming 2^64 - 1 bytes: it used to panic inside the mcap crate.
    let (at, _, _) = *all.iter().find(|r| r.1 == 0x07).unwrap();
    let mut huge = bytes.clone();
    huge[at + 1..at + 9].copy_from_slice(&u64::MAX.to_le_bytes());
    let huge_path = dir.join("huge-index.mcap");
    std::fs::write(&huge_path, &huge).unwrap();
    let out = dir.join("eval");
    let export = dir.join("export");
    for args in [
        vec!["dataset", "info", s(&huge_path)],
        vec!["dataset", "export", s(&huge_path), "--out", s(&export)],
        vec!["dataset", "eval", s(&huge_path), "--out", s(&out)],
    ] {
        let (code, _, stderr) = continuum(&args);
        assert_eq!(code, 2, "{args:?}: {stderr}");
        assert!(
            stderr.contains("warning") && stderr.contains(&format!("byte {at}")),
            "{stderr}"
        );
        assert!(stderr.contains("not the whole log"), "{stderr}");
        assert!(!stderr.contains("panicked"), "{stderr}");
    }
    // A chunk written twice: an error naming the file and the bytes, exit code 2.
    let (c, _, len) = *all.iter().filter(|r| r.1 == 0x06).nth(2).unwrap();
    let mut dup = bytes[..c + len].to_vec();
    dup.extend_from_slice(&bytes[c..]);
    let dup_path = dir.join("dup.mcap");
    std::fs::write(&dup_path, &dup).unwrap();
    for args in [
        vec!["dataset", "info", s(&dup_path)],
        vec!["dataset", "export", s(&dup_path), "--out", s(&out)],
        vec!["dataset", "eval", s(&dup_path), "--out", s(&out)],
    ] {
        let (code, _, stderr) = continuum(&args);
        assert_eq!(code, 2, "{args:?}: {stderr}");
        assert!(stderr.contains("dup.mcap") && stderr.contains(&format!("byte {}", c + len)));
        assert!(stderr.contains("dataset recover"), "{stderr}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A rosbag2-like recording of another rover: three frames of the simulated lab on
/// `/cam/image_rect` with a calibrated `camera_info` beside them (600 px focal length at
/// 800 x 600), and poses on `/pose`; no channel metadata. Returns the arena size.
fn third_party_bag(path: &Path) -> (f64, f64) {
    use datasets::msgs::{
        schema_text, CameraInfoMsg, Header, ImageMsg, PoseStampedMsg, RosMsg, CAMERA_INFO, IMAGE,
        POSE_STAMPED,
    };
    use hal::{ArmCamera, Clock, Localization};
    let mut lab = simrover::MarsLab::new(simrover::SimConfig::default(), 5).unwrap();
    let file = std::io::BufWriter::new(std::fs::File::create(path).unwrap());
    let mut w = mcap::WriteOptions::new()
        .profile("ros2")
        .compression(None)
        .create(file)
        .unwrap();
    let mut channel = |topic: &str, ty: &str| {
        let text = schema_text(ty).unwrap();
        let schema = w.add_schema(ty, "ros2msg", text.as_bytes()).unwrap();
        w.add_channel(schema, topic, "cdr", &Default::default())
            .unwrap()
    };
    let ids = [
        channel("/pose", POSE_STAMPED),
        channel("/cam/image_rect", IMAGE),
        channel("/cam/camera_info", CAMERA_INFO),
    ];
    for k in 0..3u32 {
        let Stamped {
            value: pose,
            stamp_s: t,
        } = lab.pose().unwrap();
        let frame = lab.capture().unwrap();
        let msgs = [
            RosMsg::PoseStamped(PoseStampedMsg {
                header: Header::at(t, "map"),
                position: [pose.x_m, pose.y_m, 0.0],
                orientation: datasets::msgs::yaw_to_quaternion(pose.theta_rad),
            }),
            RosMsg::Image(ImageMsg {
                header: Header::at(frame.stamp_s, "cam_optical"),
                height: frame.height,
                width: frame.width,
                encoding: "rgb8".into(),
                is_bigendian: 0,
                step: frame.width * 3,
                data: frame.data.clone(),
            }),
            RosMsg::CameraInfo(Box::new(CameraInfoMsg {
                header: Header::at(frame.stamp_s, "cam_optical"),
                height: frame.height,
                width: frame.width,
                distortion_model: "plumb_bob".into(),
                d: vec![0.0; 5],
                k: [600.0, 0.0, 400.0, 0.0, 600.0, 300.0, 0.0, 0.0, 1.0],
                r: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
                p: [
                    600.0, 0.0, 400.0, 0.0, 0.0, 600.0, 300.0, 0.0, 0.0, 0.0, 1.0, 0.0,
                ],
                binning_x: 0,
                binning_y: 0,
                roi: [0; 4],
                roi_do_rectify: false,
            })),
        ];
        for (id, msg) in ids.iter().zip(msgs) {
            let ns = (frame.stamp_s * 1e9) as u64;
            let header = mcap::records::MessageHeader {
                channel_id: *id,
                sequence: k,
                log_time: ns,
                publish_time: ns,
            };
            w.write_to_known_channel(&header, &msg.encode()).unwrap();
        }
        lab.wait(0.5).unwrap();
    }
    w.finish().unwrap();
    lab.arena_m()
}

#[test]
fn eval_takes_the_camera_from_flags_then_camera_info_then_the_log() {
    let dir = temp_dir("camera");
    let bag = dir.join("bag.mcap");
    let (ax, ay) = third_party_bag(&bag);
    let arena = format!("{ax},{ay}");
    let out = dir.join("eval");
    let eval = |extra: &[&str]| {
        let mut args = vec![
            "dataset",
            "eval",
            s(&bag),
            "--out",
            s(&out),
            "--arena",
            &arena,
            "--image-topic",
            "/cam/image_rect",
            "--pose-topic",
            "/pose",
        ];
        args.extend_from_slice(extra);
        continuum(&args)
    };
    // The focal length alone does not give the ground sampling: a clear error, exit 2.
    let (code, _, stderr) = eval(&[]);
    assert_eq!(code, 2, "{stderr}");
    assert!(
        stderr.contains("bag.mcap") && stderr.contains("--camera-height-m"),
        "{stderr}"
    );
    // 0.3 m above the ground over 600 px: 0.5 mm per pixel, from camera_info.
    let (code, stdout, stderr) = eval(&["--camera-height-m", "0.3"]);
    assert_eq!(code, 0, "{stderr}");
    assert!(
        stdout.contains("camera: 800x600, 0.500 mm per pixel (camera_info)"),
        "{stdout}"
    );
    let camera = &json(&out.join("eval.json"))["camera"];
    assert!((camera["ground_sampling_m"].as_f64().unwrap() - 0.0005).abs() < 1e-12);
    assert_eq!(camera["centre_from"], "default");
    // Flags take precedence.
    let (code, _, stderr) = eval(&[
        "--camera-height-m",
        "0.3",
        "--gsd-mm",
        "1",
        "--camera-centre",
        "-0.4,0.05",
    ]);
    assert_eq!(code, 0, "{stderr}");
    let camera = &json(&out.join("eval.json"))["camera"];
    assert_eq!(camera["ground_sampling_m"].as_f64().unwrap(), 0.001);
    assert_eq!(camera["ground_sampling_from"], "given");
    assert_eq!(camera["centre_m"], serde_json::json!([-0.4, 0.05]));
    for bad in [
        vec!["--gsd-mm", "-1"],
        vec!["--camera-height-m", "nan"],
        vec!["--camera-centre", "0.4"],
    ] {
        let (code, _, stderr) = eval(&bad);
        assert_eq!(code, 2, "{bad:?}: {stderr}");
        assert!(stderr.contains(bad[0]), "{stderr}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
