//! `continuum mission` and `continuum experiment marslab`: what a user gets, and bad input.

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod support;
use autonomy::mission::MissionConfig;
use support::{continuum, temp_dir};

#[test]
fn the_default_mission_writes_a_summary_and_a_report() {
    let out = temp_dir("default");
    let (code, stdout, stderr) =
        continuum(&["mission", "--seed", "4", "--out", out.to_str().unwrap()]);
    assert_eq!(code, 0, "{stderr}");
    let doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(doc["policy"], "imcts");
    assert_eq!(doc["collisions"], 0);
    assert!(doc["spent"].as_u64().unwrap() <= 30);
    let steps = doc["steps"].as_array().unwrap();
    assert_eq!(steps.len() as u64, doc["actions"].as_u64().unwrap());
    assert!(doc["info_gain_nats"].as_f64().unwrap() > 0.0);
    // Every action used one sensor, rocks come only from images, and the belief is clearly
    // better than one that knows nothing. (Whether the camera pays is the planner's choice: in
    // this lab an image is worth less than a fifth of a UV reading, decision 0012.)
    let (cameras, uvs) = (
        doc["camera_actions"].as_u64().unwrap(),
        doc["uv_actions"].as_u64().unwrap(),
    );
    assert_eq!(cameras + uvs, doc["actions"].as_u64().unwrap(), "{doc}");
    if cameras == 0 {
        assert_eq!(doc["rocks_registered"], 0, "{doc}");
    }
    assert!(
        doc["recognition_above_uniform"].as_f64().unwrap() >= 0.02,
        "{doc}"
    );
    let reach = doc["reachable_share"].as_f64().unwrap();
    assert!(reach > 0.0 && reach < 1.0, "{doc}");
    let png = std::fs::read(out.join("report.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    // The belief over time: the truth and three moments, twice the report's panels.
    let report = image::open(out.join("report.png")).unwrap();
    let timeline = image::open(out.join("timeline.png")).unwrap();
    assert!(timeline.height() > report.height() * 3 / 2);
    // The animation: the belief before the first action, then after each.
    assert_eq!(
        support::gif_frames(&out.join("timeline.gif")) as u64,
        doc["actions"].as_u64().unwrap() + 1
    );
    assert!(
        stdout.contains("collisions")
            && stdout.contains("report.png")
            && stdout.contains("timeline.png")
            && stdout.contains("timeline.gif"),
        "{stdout}"
    );
}

#[test]
fn a_mission_whose_images_pay_registers_rocks_from_them() {
    // With the UV lamp priced out of the budget every action is an image: the camera, the
    // segmentation and the rock registry work in the closed loop.
    let dir = temp_dir("camera");
    let file = dir.join("mission.toml");
    // A key of the planner's table: the others keep the mission's defaults, not the Mars
    // study's (40 iterations and no time limit).
    std::fs::write(
        &file,
        "[mission]\nuv_cost = 31\n[mission.imcts]\nexploration = 0.07\n",
    )
    .unwrap();
    let out = dir.join("out");
    let (code, _, stderr) = continuum(&[
        "mission",
        "--config",
        file.to_str().unwrap(),
        "--no-record",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{stderr}");
    let doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(doc["uv_actions"], 0, "{doc}");
    assert!(doc["camera_actions"].as_u64().unwrap() >= 10, "{doc}");
    assert!(doc["rocks_registered"].as_u64().unwrap() >= 5, "{doc}");
    assert!(doc["info_gain_nats"].as_f64().unwrap() > 0.0, "{doc}");
    // `config.toml` holds every setting the mission ran with, and reads back as the same.
    let text = std::fs::read_to_string(out.join("config.toml")).unwrap();
    let written: toml::Table = toml::from_str(&text).unwrap();
    let mission: MissionConfig = written["mission"].clone().try_into().unwrap();
    let defaults = MissionConfig::default();
    assert_eq!(mission.uv_cost, 31);
    assert_eq!(mission.imcts.exploration, 0.07);
    assert_eq!(mission.imcts.iterations, defaults.imcts.iterations);
    assert_eq!(mission.imcts.time_limit_s, defaults.imcts.time_limit_s);
    assert_eq!(mission.kernel, defaults.kernel);
    let lab: simrover::SimConfig = written["sim"].clone().try_into().unwrap();
    assert_eq!(lab, simrover::SimConfig::default());
}

#[test]
fn bad_mission_requests_exit_with_two() {
    let dir = temp_dir("bad");
    let o = dir.to_str().unwrap();
    let (code, _, stderr) = continuum(&["mission", "--policy", "smart", "--out", o]);
    assert_eq!(code, 2);
    assert!(stderr.contains("unknown policy `smart`"), "{stderr}");
    let file = dir.join("mission.toml");
    std::fs::write(&file, "[mission]\nbudgett = 30\n").unwrap();
    let (code, _, stderr) = continuum(&["mission", "--config", file.to_str().unwrap(), "--out", o]);
    assert_eq!(code, 2);
    assert!(
        stderr.contains("budgett") && stderr.contains("mission.toml"),
        "{stderr}"
    );
    std::fs::write(&file, "[sim.arena]\nwidth_m = -3.0\n").unwrap();
    let (code, _, stderr) = continuum(&["mission", "--config", file.to_str().unwrap(), "--out", o]);
    assert_eq!(code, 2, "{stderr}");
    // More search trees than the planner allows, and trees with a rollout horizon, are refused
    // before the mission starts.
    let (code, _, stderr) = continuum(&["mission", "--threads", "0", "--out", o]);
    assert_eq!(code, 2);
    assert!(stderr.contains("--threads"), "{stderr}");
    std::fs::write(&file, "[mission.imcts]\nhorizon = 3\n").unwrap();
    let f = file.to_str().unwrap();
    let (code, _, stderr) = continuum(&["mission", "--config", f, "--threads", "2", "--out", o]);
    assert_eq!(code, 2);
    assert!(stderr.contains("mission.imcts.threads"), "{stderr}");
}

#[test]
fn threads_grow_that_many_search_trees_and_the_run_records_it() {
    let dir = temp_dir("threads");
    let o = dir.to_str().unwrap();
    let (code, _, stderr) = continuum(&["mission", "--threads", "2", "--no-record", "--out", o]);
    assert_eq!(code, 0, "{stderr}");
    let text = std::fs::read_to_string(dir.join("config.toml")).unwrap();
    let file: toml::Table = toml::from_str(&text).unwrap();
    assert_eq!(
        file["mission"]["imcts"]["threads"].as_integer(),
        Some(2),
        "{text}"
    );
    let doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert!(doc["info_gain_nats"].as_f64().unwrap() > 0.0, "{doc}");
}

#[test]
fn a_camera_that_never_delivers_ends_the_mission_with_exit_one_and_its_results_written() {
    let dir = temp_dir("lost-camera");
    let file = dir.join("mission.toml");
    std::fs::write(&file, "[sim.faults]\ndropped_frame_probability = 1.0\n").unwrap();
    let out = dir.join("out");
    let (code, stdout, stderr) = continuum(&[
        "mission",
        "--config",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 1, "{stdout}\n{stderr}");
    assert!(
        stderr.contains("hardware failure") && stderr.contains(out.to_str().unwrap()),
        "{stderr}"
    );
    let doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert!(
        doc["end"].as_str().unwrap().starts_with("hardware failure"),
        "{doc}"
    );
    assert_eq!(doc["collisions"], 0);
    assert!(out.join("report.png").exists() && out.join("mission.mcap").exists());
}

#[test]
fn a_marslab_trial_replays_as_a_mission() {
    let study = temp_dir("marslab-trials");
    let (code, stdout, stderr) = continuum(&[
        "experiment",
        "marslab",
        "--trials",
        "2",
        "--policies",
        "greedy",
        "--seed",
        "3",
        "--out",
        study.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{stderr}");
    assert!(
        stdout.contains("summary.md") && stdout.contains("paths.png"),
        "{stdout}"
    );
    let csv = std::fs::read_to_string(study.join("trials.csv")).unwrap();
    let gain_of_trial = |trial: &str| -> f64 {
        csv.lines()
            .skip(1)
            .map(|l| l.split(',').collect::<Vec<_>>())
            .find(|f| f[0] == trial)
            .map(|f| f[2].parse().unwrap())
            .unwrap()
    };
    let (gain0, gain1) = (gain_of_trial("0"), gain_of_trial("1"));
    assert!(
        (gain0 - gain1).abs() > 1e-6,
        "two trials, two starts: {csv}"
    );
    let out = temp_dir("marslab-trial-1");
    let (code, stdout, stderr) = continuum(&[
        "mission",
        "--policy",
        "greedy",
        "--seed",
        "3",
        "--trial",
        "1",
        "--no-record",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{stderr}");
    assert!(stdout.contains("trial 1"), "{stdout}");
    let doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(doc["trial"], 1);
    let gain = doc["info_gain_nats"].as_f64().unwrap();
    assert!(
        (gain - gain1).abs() < 1e-5,
        "mission {gain} against trial 1 {gain1}"
    );
    // The trial's row says what the rover did, as the replayed mission's summary does.
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let row: Vec<&str> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect::<Vec<_>>())
        .find(|f| f[0] == "1")
        .unwrap();
    let column = |name: &str| -> u64 {
        let i = header.iter().position(|h| *h == name).unwrap();
        row[i].parse().unwrap()
    };
    for key in ["camera_actions", "uv_actions", "rocks_registered"] {
        assert_eq!(column(key), doc[key].as_u64().unwrap(), "{key}: {csv}");
    }
    let cells = column("cells_visited");
    assert!(
        cells >= 1 && cells <= doc["actions"].as_u64().unwrap() + 1,
        "{csv}"
    );
    let summary = std::fs::read_to_string(study.join("summary.md")).unwrap();
    assert!(
        summary.contains("| camera | UV | cells | rocks |"),
        "{summary}"
    );
    // Trial 0 as each policy ran it: the truth and one belief panel per policy, the layout of a
    // mission's report for the one policy here.
    let paths = image::open(study.join("paths.png")).unwrap();
    let report = image::open(out.join("report.png")).unwrap();
    assert_eq!(
        (paths.width(), paths.height()),
        (report.width(), report.height())
    );
}

#[test]
fn the_marslab_summary_says_how_many_trials_each_gain_difference_needs() {
    let study = temp_dir("marslab-resolve");
    let (code, _, stderr) = continuum(&[
        "experiment",
        "marslab",
        "--trials",
        "2",
        "--policies",
        "random,imcts",
        "--seed",
        "3",
        "--out",
        study.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{stderr}");
    let summary = std::fs::read_to_string(study.join("summary.md")).unwrap();
    assert!(
        summary.contains("Each baseline against imcts")
            && summary.contains("| gain p | gain d | trials to resolve the gain |"),
        "{summary}"
    );
    // The row of Random: p, d, then "N / M" trials at p < 0.05 and p < 0.01, N < M.
    let row = summary
        .split("trials to resolve the gain |")
        .nth(1)
        .and_then(|table| table.lines().find(|l| l.starts_with("| random |")))
        .expect("a row for random");
    let cells: Vec<&str> = row.split('|').map(str::trim).collect();
    let (n, m) = cells[4].split_once(" / ").expect("N / M");
    let (n, m): (usize, usize) = (n.parse().unwrap(), m.parse().unwrap());
    assert!(2 <= n && n < m, "{row}");
}
