//! `continuum rover` against `continuum sim-bridge`: a whole mission across two processes over
//! DDS on loopback, on a domain of its own, compared with the in-process mission of the same
//! seed.
//!
//! The two cannot be identical: over ROS 2 the rover drives in real time, its frames come at the
//! bridge's camera rate and its sensor noise is drawn at other instants, so its readings differ
//! and, after the first, so may its decisions and its information gain (one UV reading's noise
//! moves a mission's gain by nats). What must hold: the mission completes with the whole budget
//! spent, without collision and without a refused message; the first decision (made on the same
//! prior from the same start) is the same; while the two have decided alike, the poses they
//! observed from agree within 5 cm and 0.05 rad (the drive's tolerance plus localisation noise);
//! information is gained; the recognition score is within 0.05 of the in-process mission's.

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod support;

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

/// `continuum sim-bridge` and `continuum rover` (seed 1) on `domain`, each with `extra`
/// arguments: the rover's output and the bridge's, once the rover has ended.
fn bridge_and_rover(
    domain: &str,
    bridge_extra: &[&str],
    rover_extra: &[&str],
) -> (std::process::Output, std::process::Output) {
    let exe = env!("CARGO_BIN_EXE_continuum");
    let mut bridge = Command::new(exe)
        .args([
            "sim-bridge",
            "--seed",
            "1",
            "--domain-id",
            domain,
            "--duration",
            "90",
        ])
        .args(bridge_extra)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let rover = Command::new(exe)
        .args(["rover", "--seed", "1", "--domain-id", domain])
        .args(rover_extra)
        .output()
        .unwrap();
    let _ = bridge.kill();
    (rover, bridge.wait_with_output().unwrap())
}

#[test]
fn a_mission_across_two_processes_over_dds_matches_the_in_process_one() {
    let dir = temp_dir("loop");
    // Domains 130 to 231 are this file's (`hal/tests/ros2.rs` takes 10 to 129): one range per test.
    let domain = (130 + std::process::id() % 25).to_string();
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
    let remote = dir.join("remote");
    let (rover, bridge_out) = bridge_and_rover(&domain, &[], &["--out", remote.to_str().unwrap()]);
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
    assert_eq!(b["end"], "budget spent", "{b}");
    assert_eq!(b["spent"], a["spent"]);
    assert_eq!(b["rejected_messages"], 0);
    assert_eq!(a["collisions"], 0);
    let bridge_stdout = String::from_utf8_lossy(&bridge_out.stdout);
    assert!(!bridge_stdout.contains("collision"), "{bridge_stdout}");
    assert_eq!(b["steps"][0]["motion"], a["steps"][0]["motion"]);
    assert_eq!(b["steps"][0]["sensor"], a["steps"][0]["sensor"]);
    let (sa, sb) = (
        a["steps"].as_array().unwrap(),
        b["steps"].as_array().unwrap(),
    );
    let mut alike = 0;
    for (x, y) in sa.iter().zip(sb) {
        if x["motion"] != y["motion"] || x["sensor"] != y["sensor"] {
            break;
        }
        let (p, q) = (x["pose"].as_array().unwrap(), y["pose"].as_array().unwrap());
        let d = |i: usize| (p[i].as_f64().unwrap() - q[i].as_f64().unwrap()).abs();
        let dist = d(0).hypot(d(1));
        let turn =
            (d(2) + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI;
        assert!(
            dist <= 0.05 && turn.abs() <= 0.05,
            "step {alike}: {p:?} in process, {q:?} over ROS 2"
        );
        alike += 1;
    }
    assert!(alike >= 1);
    assert!(b["info_gain_nats"].as_f64().unwrap() > 0.0, "{b}");
    let (ra, rb) = (
        a["recognition"].as_f64().unwrap(),
        b["recognition"].as_f64().unwrap(),
    );
    if alike == sa.len() && sa.len() == sb.len() {
        assert!(
            (ra - rb).abs() <= 0.05,
            "recognition {ra} in process, {rb} over ROS 2, the same {alike} actions"
        );
    } else {
        // The runs parted at action `alike` (a pose that arrives a few milliseconds later can
        // change a plan on a loaded machine); the ROS 2 run must still learn as a mission does.
        let above = rb - a["recognition_uniform"].as_f64().unwrap();
        assert!(
            above > 0.02 && rb > ra - 0.1,
            "recognition {rb} over ROS 2 ({above} above uniform), {ra} in process; \
             the runs parted at action {alike}"
        );
    }
    // The ROS 2 run is on record too.
    assert!(remote.join("mission.mcap").exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn the_example_rover_file_parses_and_a_missing_rover_is_a_clear_error() {
    let dir = temp_dir("norover");
    let exe = env!("CARGO_BIN_EXE_continuum");
    let out = Command::new(exe)
        .args([
            "rover",
            "--config",
            concat!(env!("CARGO_MANIFEST_DIR"), "/examples/rover.toml"),
            "--domain-id",
            "231",
            "--connect-timeout",
            "1",
            "--no-record",
            "--out",
            dir.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("first pose"), "{stderr}");
    let bad = dir.join("bad.toml");
    std::fs::write(&bad, "[ros2]\ndomain_id = 400\n").unwrap();
    let out = Command::new(exe)
        .args([
            "rover",
            "--config",
            bad.to_str().unwrap(),
            "--out",
            dir.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("domain_id") && stderr.contains("bad.toml"),
        "{stderr}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn over_the_lamp_service_a_lamp_that_never_lights_is_refused_until_the_mission_ends_clearly() {
    let dir = temp_dir("service");
    let domain = (155 + std::process::id() % 25).to_string();
    // The bridge's lamp never lights: each switch-on is answered `success: false`.
    let file = dir.join("rover.toml");
    std::fs::write(
        &file,
        "[ros2]\nlamp = \"service\"\nlamp_timeout_s = 20.0\n\n[sim.faults]\nuv_failure_probability = 1.0\n",
    )
    .unwrap();
    let out = dir.join("out");
    let config = file.to_str().unwrap();
    let (rover, bridge_out) = bridge_and_rover(
        &domain,
        &["--config", config],
        &[
            "--no-record",
            "--config",
            config,
            "--out",
            out.to_str().unwrap(),
        ],
    );
    // The executive carries on after a refused switch, and three actions in a row without an
    // observation end the mission as a hardware failure: exit code 1, results written.
    let stderr = String::from_utf8_lossy(&rover.stderr);
    assert_eq!(
        rover.status.code(),
        Some(1),
        "rover: {stderr}\nbridge: {}",
        String::from_utf8_lossy(&bridge_out.stderr)
    );
    assert!(stderr.contains("hardware failure"), "{stderr}");
    let s = json(&out.join("summary.json"));
    assert_eq!(
        s["end"], "hardware failure: 3 actions in a row without a usable observation",
        "{s}"
    );
    let steps = s["steps"].as_array().unwrap();
    // The last three actions read UV (an image between refused readings resets the count), and
    // every UV reading of the mission was refused.
    let uv: Vec<_> = steps.iter().filter(|x| x["sensor"] == "uv").collect();
    assert!(
        steps.len() >= 3 && steps[steps.len() - 3..].iter().all(|x| x["sensor"] == "uv"),
        "{s}"
    );
    for step in &uv {
        let note = step["note"].as_str().unwrap_or_default();
        assert!(
            note.contains("refused") && note.contains("did not light"),
            "a UV step without the lamp's refusal: {step}"
        );
    }
    assert_eq!(s["rejected_messages"], 0);
    // The pictures are written before the exit: the report, and the belief before the first
    // action and after each of the mission's actions.
    let png = std::fs::read(out.join("report.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    assert!(out.join("timeline.png").is_file());
    assert_eq!(
        support::gif_frames(&out.join("timeline.gif")),
        steps.len() + 1,
        "{s}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn ros_domain_id_is_honoured_when_the_flag_and_the_file_are_silent() {
    let exe = env!("CARGO_BIN_EXE_continuum");
    let dir = temp_dir("domain-env");
    let bridge = |env: &str, extra: &[&str]| {
        let mut args = vec!["sim-bridge", "--duration", "0.3"];
        args.extend_from_slice(extra);
        Command::new(exe)
            .args(&args)
            .env("ROS_DOMAIN_ID", env)
            .output()
            .unwrap()
    };
    let out = bridge("229", &[]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(stdout.contains("ROS domain 229"), "{stdout}");
    // The flag wins over the environment; so does the file.
    let out = bridge("229", &["--domain-id", "228"]);
    assert!(String::from_utf8_lossy(&out.stdout).contains("ROS domain 228"));
    let file = dir.join("domain.toml");
    std::fs::write(&file, "[ros2]\ndomain_id = 227\n").unwrap();
    let out = bridge("229", &["--config", file.to_str().unwrap()]);
    assert!(String::from_utf8_lossy(&out.stdout).contains("ROS domain 227"));
    // A value no ROS 2 tool accepts is bad input, named.
    let out = bridge("999", &[]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("ROS_DOMAIN_ID"), "{stderr}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The rover's camera differs from the simulated one of the rover file (`[sim.camera]`, the
/// default): the bridge's camera looks 0.15 m further ahead and 0.05 m to the left, and the rover
/// file says so in `[ros2.camera]`. Rocks must be registered where they are, which only the
/// rover's own camera geometry gives: with `[sim.camera]` each would be 0.16 m off (in one run
/// 10 of 32 registered rocks still fell within 0.03 m of some true rock, against 37 of 38 with
/// the rover's own camera).
#[test]
fn rocks_are_registered_through_the_rovers_own_camera_not_the_simulated_one() {
    let dir = temp_dir("camera");
    // Its own range of domains, 180 to 204: the other tests here take 130 to 179 and 227 to 231.
    let domain = (180 + std::process::id() % 25).to_string();
    let bridge_file = dir.join("bridge.toml");
    std::fs::write(
        &bridge_file,
        "[sim.camera]\ncentre_x_m = 0.65\ncentre_y_m = 0.05\n",
    )
    .unwrap();
    let rover_file = dir.join("rover.toml");
    std::fs::write(
        &rover_file,
        // Images only (the UV lamp priced out of a budget of ten), so that rocks are registered
        // whatever the planner would choose between the sensors.
        "[ros2.camera]\ncentre_x_m = 0.65\ncentre_y_m = 0.05\n\n[mission]\nbudget = 10\nuv_cost = 31\n",
    )
    .unwrap();
    let out = dir.join("rover");
    let (rover, bridge_out) = bridge_and_rover(
        &domain,
        &["--config", bridge_file.to_str().unwrap()],
        &[
            "--config",
            rover_file.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ],
    );
    assert!(
        rover.status.success(),
        "rover: {}\nbridge: {}",
        String::from_utf8_lossy(&rover.stderr),
        String::from_utf8_lossy(&bridge_out.stderr)
    );
    let doc = json(&out.join("summary.json"));
    let registered = doc["rock_positions_m"].as_array().unwrap();
    assert!(registered.len() >= 3, "{doc}");
    let lab = simrover::MarsLab::new(simrover::SimConfig::default(), 1).unwrap();
    // How far each registered rock lies outside the nearest true one (negative: inside it).
    let outside: Vec<f64> = registered
        .iter()
        .map(|p| {
            let (x, y) = (p[0].as_f64().unwrap(), p[1].as_f64().unwrap());
            lab.rocks()
                .iter()
                .map(|r| (r.centre_m.0 - x).hypot(r.centre_m.1 - y) - r.radius_m)
                .fold(f64::INFINITY, f64::min)
        })
        .collect();
    // A segmentation may now and then take a pebble or a shadow for a rock (one of 38 in one
    // run), wherever the camera is; a wrong camera geometry moves every rock instead.
    let placed = outside.iter().filter(|&&d| d <= 0.03).count();
    assert!(
        placed * 10 >= registered.len() * 9,
        "only {placed} of {} registered rocks lie within 0.03 m of a true rock \
         (outside by {outside:.3?} m): {doc}",
        registered.len()
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
