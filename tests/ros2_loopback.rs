//! `continuum rover` against `continuum sim-bridge`: a whole mission across two processes over
//! DDS on loopback, on a domain of its own, compared with the in-process mission of the same
//! seed.
//!
//! The two cannot be identical: over ROS 2 the rover drives in real time, its frames come at the
//! bridge's camera rate and its sensor noise is drawn at other instants. What must hold: the
//! mission completes with the whole budget spent, without collision and without a refused
//! message; the first decision (made on the same prior from the same start) is the same; the
//! information gained is within 35% and the recognition score within 0.05 of the in-process
//! mission's.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::PathBuf;
use std::process::{Command, Stdio};

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("continuum-ros2-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn json(path: &std::path::Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

#[test]
fn a_mission_across_two_processes_over_dds_matches_the_in_process_one() {
    let dir = temp_dir("loop");
    let domain = (60 + std::process::id() % 50).to_string();
    let exe = env!("CARGO_BIN_EXE_continuum");
    let local = dir.join("local");
    let status = Command::new(exe)
        .args([
            "mission",
            "--seed",
            "1",
            "--no-record",
            "--out",
            local.to_str().unwrap(),
        ])
        .stdout(Stdio::null())
        .status()
        .unwrap();
    assert!(status.success());
    let bridge = Command::new(exe)
        .args([
            "sim-bridge",
            "--seed",
            "1",
            "--domain-id",
            &domain,
            "--duration",
            "90",
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let remote = dir.join("remote");
    let rover = Command::new(exe)
        .args([
            "rover",
            "--seed",
            "1",
            "--domain-id",
            &domain,
            "--out",
            remote.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    let mut bridge = bridge;
    let _ = bridge.kill();
    let bridge_out = bridge.wait_with_output().unwrap();
    assert!(
        rover.status.success(),
        "rover: {}\nbridge: {}",
        String::from_utf8_lossy(&rover.stderr),
        String::from_utf8_lossy(&bridge_out.stderr)
    );
    let (a, b) = (
        json(&local.join("summary.json")),
        json(&remote.join("summary.json")),
    );
    assert_eq!(b["end"], "BudgetSpent", "{b}");
    assert_eq!(b["spent"], a["spent"]);
    assert_eq!(b["rejected_messages"], 0);
    assert_eq!(a["collisions"], 0);
    let bridge_stdout = String::from_utf8_lossy(&bridge_out.stdout);
    assert!(!bridge_stdout.contains("collision"), "{bridge_stdout}");
    assert_eq!(b["steps"][0]["motion"], a["steps"][0]["motion"]);
    assert_eq!(b["steps"][0]["sensor"], a["steps"][0]["sensor"]);
    let (ga, gb) = (
        a["info_gain_nats"].as_f64().unwrap(),
        b["info_gain_nats"].as_f64().unwrap(),
    );
    assert!(
        (ga - gb).abs() <= 0.35 * ga,
        "information {ga} in process, {gb} over ROS 2"
    );
    let (ra, rb) = (
        a["recognition"].as_f64().unwrap(),
        b["recognition"].as_f64().unwrap(),
    );
    assert!(
        (ra - rb).abs() <= 0.05,
        "recognition {ra} in process, {rb} over ROS 2"
    );
    // The ROS 2 run is on record too.
    assert!(remote.join("mission.mcap").exists());
    std::fs::remove_dir_all(&dir).unwrap();
}
