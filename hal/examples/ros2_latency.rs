//! Camera frame latency and rate over ROS 2 on loopback: a device publishes 640 x 480 `rgb8`
//! frames, a `Ros2Rover` in the same process takes them through `capture` (validation
//! included). Prints the median and 95th-percentile latency from publish to `capture` returning,
//! and the rate the rover takes frames at when they are published back to back.
//!
//! ```text
//! cargo run --release -p hal --features ros2 --example ros2_latency [FRAMES]
//! ```

#![allow(clippy::print_stdout, clippy::unwrap_used, clippy::expect_used)]

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use hal::ros2::{Ros2Config, Ros2Device, Ros2Rover};
use hal::{ArmCamera, Frame, PixelEncoding, Pose2};

fn main() {
    let n: usize = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(100);
    let cfg = Ros2Config {
        domain_id: 201,
        ..Ros2Config::default()
    };
    let mut device = Ros2Device::serve(cfg.clone(), "latency_device").unwrap();
    let mut rover = Ros2Rover::connect(cfg).unwrap();
    let frame = Frame::new(0.0, 640, 480, PixelEncoding::Rgb8, vec![90; 640 * 480 * 3]).unwrap();
    let deadline = Instant::now() + Duration::from_secs(30);
    while rover.wait_until_ready(0.1).is_err() {
        assert!(Instant::now() < deadline, "no discovery in 30 s");
        device.publish_pose(Pose2::default(), 0.0).unwrap();
        device.publish_image(&frame, 0.0).unwrap();
    }
    // Latency: one frame at a time, published once the rover waits for it.
    let mut latencies = Vec::with_capacity(n);
    let mut device = Some(device);
    for _ in 0..n {
        let mut d = device.take().unwrap();
        let f = frame.clone();
        let publisher = std::thread::spawn(move || {
            std::thread::sleep(Duration::from_millis(5));
            let t = Instant::now();
            d.publish_image(&f, 0.0).unwrap();
            (d, t)
        });
        let got = rover.capture();
        let received = Instant::now();
        let (d, sent) = publisher.join().unwrap();
        device = Some(d);
        if got.is_ok() {
            latencies.push((received - sent).as_secs_f64() * 1e3);
        }
    }
    latencies.sort_by(f64::total_cmp);
    let q = |f: f64| latencies[((latencies.len() - 1) as f64 * f) as usize];
    println!(
        "latency publish -> capture, 640x480 rgb8 ({} of {n} frames): median {:.2} ms, p95 {:.2} ms, max {:.2} ms",
        latencies.len(),
        q(0.5),
        q(0.95),
        q(1.0)
    );
    // Rate: frames published back to back for 3 s; the rover captures as fast as it can.
    let stop = Arc::new(AtomicBool::new(false));
    let (mut d, s) = (device.take().unwrap(), stop.clone());
    let publisher = std::thread::spawn(move || {
        let mut sent = 0usize;
        while !s.load(Ordering::Relaxed) {
            d.publish_image(&frame, 0.0).unwrap();
            sent += 1;
            std::thread::sleep(Duration::from_millis(1));
        }
        sent
    });
    let start = Instant::now();
    let mut taken = 0usize;
    while start.elapsed() < Duration::from_secs(3) {
        if rover.capture().is_ok() {
            taken += 1;
        }
    }
    let secs = start.elapsed().as_secs_f64();
    stop.store(true, Ordering::Relaxed);
    let sent = publisher.join().unwrap();
    println!(
        "rate: {:.1} frames/s taken by capture ({:.1} frames/s published)",
        taken as f64 / secs,
        sent as f64 / secs
    );
}
