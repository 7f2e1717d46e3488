//! The ROS 2 backend against its device side in one process, over DDS on an isolated domain:
//! frames and poses arrive checked, malformed messages never reach the caller and are all
//! counted (those between captures too), the watchdog stops a drive whose commands stop.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use hal::ros2::msgs::Image;
use hal::ros2::{LampInterface, Ros2Config, Ros2Device, Ros2Rover};
use hal::Stamped;
use hal::{
    ArmCamera, Clock, Frame, HalError, Localization, OmniDrive, PixelEncoding, Pose2, Twist2,
    UvLamp,
};

/// A domain of its own per test, so that tests running at once do not hear each other: these
/// tests take domains 10 to 129, `tests/ros2_loopback.rs` 130 to 231, and a test runner may run
/// both files side by side.
fn config(offset: u16) -> Ros2Config {
    Ros2Config {
        domain_id: 50 + (std::process::id() % 20) as u16 + offset * 20,
        image_timeout_s: 5.0,
        pose_timeout_s: 0.5,
        watchdog_s: 0.3,
        ..Ros2Config::default()
    }
}

fn frame(value: u8) -> Frame {
    Frame::new(0.0, 64, 48, PixelEncoding::Rgb8, vec![value; 64 * 48 * 3]).unwrap()
}

/// Publishes `f` until the rover has seen it (discovery takes a moment).
fn connect(device: &mut Ros2Device, rover: &mut Ros2Rover) {
    let deadline = Instant::now() + Duration::from_secs(30);
    while Instant::now() < deadline {
        device.publish_pose(Pose2::new(1.0, 2.0, 0.5), 0.0).unwrap();
        device.publish_image(&frame(1), 0.0).unwrap();
        if rover.wait_until_ready(0.1).is_ok() {
            return;
        }
    }
    panic!("the rover and the device did not discover each other in 30 s");
}

#[test]
fn frames_and_poses_arrive_checked_and_malformed_ones_are_refused() {
    let cfg = config(0);
    let mut device = Ros2Device::serve(cfg.clone(), "test_device").unwrap();
    let mut rover = Ros2Rover::connect(cfg).unwrap();
    connect(&mut device, &mut rover);
    let pose = rover.pose().unwrap().value;
    assert!((pose.x_m - 1.0).abs() < 1e-12 && (pose.y_m - 2.0).abs() < 1e-12);
    assert!((pose.theta_rad - 0.5).abs() < 1e-12);

    // While the rover waits for a frame: two malformed images, then a good one.
    let publisher = std::thread::spawn(move || {
        std::thread::sleep(Duration::from_millis(300));
        let good = hal::ros2::msgs::frame_to_image(&frame(7), Default::default(), "arm_camera");
        let short = Image {
            data: vec![0; 100],
            ..good.clone()
        };
        let odd = Image {
            encoding: "yuv422".into(),
            ..good.clone()
        };
        for img in [short, odd, good] {
            device.publish_raw_image(img).unwrap();
            std::thread::sleep(Duration::from_millis(50));
        }
        device
    });
    let got = rover.capture().unwrap();
    assert_eq!(got.data[0], 7, "a malformed frame reached the caller");
    assert_eq!((got.width, got.height), (64, 48));
    assert_eq!(rover.rejected(), 2);

    // A non-finite pose is refused: localisation is then lost, an error.
    let mut device = publisher.join().unwrap();
    std::thread::sleep(Duration::from_millis(600));
    device
        .publish_pose(Pose2::new(f64::NAN, 0.0, 0.0), 1.0)
        .unwrap();
    std::thread::sleep(Duration::from_millis(100));
    match rover.pose() {
        Err(HalError::Timeout { .. }) => {}
        other => panic!("expected lost localisation, got {other:?}"),
    }
    assert_eq!(rover.rejected(), 3);
}

#[test]
fn every_malformed_frame_between_captures_is_counted() {
    let cfg = Ros2Config {
        // A domain no other test here uses.
        domain_id: 10 + (std::process::id() % 20) as u16,
        ..config(0)
    };
    let mut device = Ros2Device::serve(cfg.clone(), "test_device").unwrap();
    let mut rover = Ros2Rover::connect(cfg.clone()).unwrap();
    connect(&mut device, &mut rover);
    assert_eq!(rover.rejected_images(), 0);

    // Twelve malformed frames of four kinds, three times the queue depth: while the executive
    // drives between two captures (it asks for poses and waits), none is used, but each one
    // must be checked before the queue pushes it out.
    let good = hal::ros2::msgs::frame_to_image(&frame(7), Default::default(), "arm_camera");
    let malformed: Vec<Image> = (0..12)
        .map(|i| match i % 4 {
            0 => Image {
                data: vec![0; 100],
                ..good.clone()
            },
            1 => Image {
                encoding: "yuv422".into(),
                ..good.clone()
            },
            2 => Image {
                width: 0,
                height: 0,
                step: 0,
                data: Vec::new(),
                ..good.clone()
            },
            // A header announcing 4 GiB over 100 bytes of data.
            _ => Image {
                step: u32::MAX,
                height: 4,
                data: vec![0; 100],
                ..good.clone()
            },
        })
        .collect();
    assert!(malformed.len() > 2 * cfg.history_depth);
    let publisher = std::thread::spawn(move || {
        for img in malformed {
            device.publish_raw_image(img).unwrap();
            device.publish_pose(Pose2::new(1.0, 2.0, 0.5), 0.0).unwrap();
            std::thread::sleep(Duration::from_millis(25));
        }
        device
    });
    while !publisher.is_finished() {
        rover.pose().unwrap();
        rover.wait(0.1).unwrap();
    }
    let mut device = publisher.join().unwrap();
    rover.wait(0.2).unwrap();
    assert_eq!(rover.rejected_images(), 12);
    assert_eq!(rover.rejected_poses(), 0);

    // The next capture takes the next good frame; nothing more was refused.
    let publisher = std::thread::spawn(move || {
        for _ in 0..20 {
            device.publish_raw_image(good.clone()).unwrap();
            std::thread::sleep(Duration::from_millis(50));
        }
    });
    let got = rover.capture().unwrap();
    assert_eq!(got.data[0], 7);
    assert_eq!(rover.rejected(), 12);
    publisher.join().unwrap();
}

#[test]
fn the_watchdog_stops_a_drive_whose_commands_stop() {
    let cfg = config(1);
    let mut device = Ros2Device::serve(cfg.clone(), "test_device").unwrap();
    let mut rover = Ros2Rover::connect(cfg).unwrap();
    connect(&mut device, &mut rover);
    let go = Twist2 {
        vx_mps: 0.1,
        vy_mps: 0.0,
        wz_radps: 0.2,
    };
    // Commands arrive while they are sent...
    let mut seen = None;
    let deadline = Instant::now() + Duration::from_secs(10);
    while seen.is_none() && Instant::now() < deadline {
        rover.command(go).unwrap();
        std::thread::sleep(Duration::from_millis(20));
        seen = device.poll().twist;
    }
    assert_eq!(seen, Some(go));
    // ... and when they stop (the executive hangs), the watchdog commands zero.
    let stopped_at = Instant::now();
    let mut last = None;
    while stopped_at.elapsed() < Duration::from_secs(3) {
        if let Some(t) = device.poll().twist {
            last = Some((t, stopped_at.elapsed()));
            if t == Twist2::default() {
                break;
            }
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    let (t, after) = last.expect("no command after the executive went quiet");
    assert_eq!(t, Twist2::default());
    assert!(
        after >= Duration::from_millis(250),
        "stopped after {after:?}"
    );
    // A non-finite command is refused and stops the drive.
    assert!(matches!(
        rover.command(Twist2 {
            vx_mps: f64::INFINITY,
            ..go
        }),
        Err(HalError::InvalidCommand { .. })
    ));
}

#[test]
fn the_lamp_service_answers_and_a_refusal_or_no_answer_is_an_error() {
    let cfg = Ros2Config {
        lamp: LampInterface::Service,
        lamp_timeout_s: 20.0,
        ..config(2)
    };
    let device = Ros2Device::serve(cfg.clone(), "test_device").unwrap();
    let mut rover = Ros2Rover::connect(cfg).unwrap();
    let stop = Arc::new(AtomicBool::new(false));
    let server = {
        let stop = stop.clone();
        std::thread::spawn(move || {
            let mut device = device;
            let mut switched = Vec::new();
            while !stop.load(Ordering::Relaxed) {
                device.poll_with(|on| {
                    switched.push(on);
                    if on {
                        Ok(())
                    } else {
                        Err("the lamp's relay is stuck".to_string())
                    }
                });
                std::thread::sleep(Duration::from_millis(5));
            }
            switched
        })
    };
    // The first call also waits out discovery (the request is repeated until answered).
    rover.set_uv(true).unwrap();
    match rover.set_uv(false) {
        Err(HalError::Fault { detail, .. }) => {
            assert!(detail.contains("relay is stuck"), "{detail}")
        }
        other => panic!("a refused switch must be a fault, got {other:?}"),
    }
    stop.store(true, Ordering::Relaxed);
    let switched = server.join().unwrap();
    assert!(switched.contains(&true), "{switched:?}");
    assert_eq!(switched.last(), Some(&false), "{switched:?}");

    // Nobody serves the lamp on this domain: no answer is a timeout, not a hang.
    let mut alone = Ros2Rover::connect(Ros2Config {
        lamp: LampInterface::Service,
        lamp_timeout_s: 0.3,
        ..config(3)
    })
    .unwrap();
    let started = Instant::now();
    assert!(matches!(alone.set_uv(true), Err(HalError::Timeout { .. })));
    assert!(started.elapsed() >= Duration::from_millis(300));
}

fn wall_clock_s() -> f64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap()
        .as_secs_f64()
}

#[test]
fn header_stamps_age_poses_and_poses_in_another_frame_are_refused() {
    let cfg = Ros2Config {
        pose_stamp: hal::ros2::PoseStamp::Header,
        pose_timeout_s: 5.0,
        // A domain no other test here uses.
        domain_id: 30 + (std::process::id() % 20) as u16,
        ..config(0)
    };
    let mut device = Ros2Device::serve(cfg.clone(), "test_device").unwrap();
    let mut rover = Ros2Rover::connect(cfg.clone()).unwrap();
    // Discovery with unstamped poses: trusted from their arrival, with a warning.
    connect(&mut device, &mut rover);
    assert!(rover.stamp_fallbacks() > 0);

    // A pose stamped 0.8 s ago on the wall clock is 0.8 s old, though it has just arrived.
    let deadline = Instant::now() + Duration::from_secs(10);
    let age = loop {
        device
            .publish_pose(Pose2::new(3.0, 0.0, 0.0), wall_clock_s() - 0.8)
            .unwrap();
        std::thread::sleep(Duration::from_millis(50));
        let Stamped {
            value: pose,
            stamp_s: stamp,
        } = rover.pose().unwrap();
        if (pose.x_m - 3.0).abs() < 1e-12 {
            break rover.now_s() - stamp;
        }
        assert!(Instant::now() < deadline, "the stamped pose did not arrive");
    };
    assert!((0.8..1.0).contains(&age), "{age}");

    // A stamp 2 s in the future is beyond pose_stamp_tolerance_s: aged from its arrival.
    let before = rover.stamp_fallbacks();
    device
        .publish_pose(Pose2::new(4.0, 0.0, 0.0), wall_clock_s() + 2.0)
        .unwrap();
    let deadline = Instant::now() + Duration::from_secs(10);
    loop {
        std::thread::sleep(Duration::from_millis(20));
        let Stamped {
            value: pose,
            stamp_s: stamp,
        } = rover.pose().unwrap();
        if (pose.x_m - 4.0).abs() < 1e-12 {
            assert!(rover.now_s() - stamp < 0.5);
            break;
        }
        assert!(
            Instant::now() < deadline,
            "the future-stamped pose did not arrive"
        );
    }
    assert!(rover.stamp_fallbacks() > before);
    drop(rover);

    // Poses must be in `odom`; the device publishes `map`: refused and counted.
    let mut cfg = cfg;
    cfg.topics.pose_frame_id = "odom".into();
    cfg.pose_timeout_s = 0.3;
    let mut rover = Ros2Rover::connect(cfg).unwrap();
    let deadline = Instant::now() + Duration::from_secs(30);
    while rover.frame_mismatches() == 0 && Instant::now() < deadline {
        device
            .publish_pose(Pose2::new(1.0, 0.0, 0.0), wall_clock_s())
            .unwrap();
        let _ = rover.wait_until_ready(0.05);
    }
    assert!(rover.frame_mismatches() > 0);
    assert!(matches!(rover.pose(), Err(HalError::Timeout { .. })));
}
