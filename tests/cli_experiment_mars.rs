//! `continuum experiment mars`: the files it writes and its answers to bad input.

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod support;
use support::{continuum, temp_dir};

#[test]
fn a_small_study_writes_trials_summary_and_plots() {
    let out = temp_dir("small");
    let (code, stdout, stderr) = continuum(&[
        "experiment",
        "mars",
        "--maps",
        "3",
        "--budgets",
        "10,16",
        "--iterations",
        "10",
        "--seed",
        "5",
        "--jobs",
        "2",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{stderr}");
    let csv = std::fs::read_to_string(out.join("trials.csv")).unwrap();
    let rows: Vec<&str> = csv.lines().collect();
    assert_eq!(rows.len(), 1 + 3 * 2 * 4, "{csv}");
    assert!(rows[0].starts_with("map,budget,policy,"));
    // Every trial spends exactly its budget (camera cost 1 makes that always possible).
    for row in &rows[1..] {
        let f: Vec<&str> = row.split(',').collect();
        assert_eq!(f[1], f[10], "{row}");
    }
    let md = std::fs::read_to_string(out.join("summary.md")).unwrap();
    assert!(md.contains("Table infoPval") && md.contains("Table recogPval"));
    // Three baselines against the reference at each of the two budgets.
    let resolution = md
        .split("## Maps to resolve the differences in information gain")
        .nth(1)
        .expect("the maps-to-resolve table");
    assert_eq!(
        resolution
            .lines()
            .filter(|l| l.starts_with("| 16 |"))
            .count(),
        3,
        "{md}"
    );
    assert!(md.contains("| 16 |"));
    assert!(stdout.contains("24 trials"), "{stdout}");
    for png in ["info_gain.png", "recognition.png"] {
        let bytes = std::fs::read(out.join(png)).unwrap();
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
    }
}

#[test]
fn bad_requests_exit_with_two() {
    let out = temp_dir("bad");
    let o = out.to_str().unwrap();
    let cases: &[(&[&str], &str)] = &[
        (&["--policies", "random,smart"], "unknown policy `smart`"),
        (&["--budgets", ""], "at least one budget"),
        (&["--budgets", "50,0"], "not a positive budget"),
        (&["--budgets", "-5"], "not a positive budget"),
        (&["--budgets", "ten"], "not a whole number"),
        (&["--maps", "0"], "--maps"),
        (&["--world", "maze"], "unknown world `maze`"),
    ];
    for (extra, message) in cases {
        let mut args = vec!["experiment", "mars", "--out", o];
        args.extend_from_slice(extra);
        let (code, _, stderr) = continuum(&args);
        assert_eq!(code, 2, "{extra:?}: {stderr}");
        assert!(stderr.contains(message), "{extra:?}: {stderr}");
    }
}

#[test]
fn a_config_file_with_an_unknown_key_is_rejected_by_name() {
    let dir = temp_dir("config");
    let path = dir.join("mission.toml");
    std::fs::write(&path, "grid_cells = 16\nuv_costt = 4\n").unwrap();
    let (code, _, stderr) = continuum(&[
        "experiment",
        "mars",
        "--config",
        path.to_str().unwrap(),
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert_eq!(code, 2);
    assert!(
        stderr.contains("uv_costt") && stderr.contains("mission.toml"),
        "{stderr}"
    );

    std::fs::write(&path, "[kernel]\nsigma_cells = -1.0\ncutoff_cells = 2.0\n").unwrap();
    let (code, _, stderr) = continuum(&[
        "experiment",
        "mars",
        "--config",
        path.to_str().unwrap(),
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert_eq!(code, 2);
    assert!(stderr.contains("kernel"), "{stderr}");
}

#[test]
fn the_rooms_world_runs_with_imcts_as_the_reference() {
    let out = temp_dir("rooms");
    let (code, stdout, stderr) = continuum(&[
        "experiment",
        "mars",
        "--world",
        "rooms",
        "--maps",
        "2",
        "--budgets",
        "12",
        "--policies",
        "greedy,imcts",
        "--threads",
        "2",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{stderr}");
    let config = std::fs::read_to_string(out.join("config.toml")).unwrap();
    assert!(config.contains("threads = 2"), "{config}");
    let md = std::fs::read_to_string(out.join("summary.md")).unwrap();
    assert!(md.contains("rooms world"), "{md}");
    assert!(md.contains("baseline minus iMCTS"), "{md}");
    assert!(
        md.contains("| Sensing budget | Greedy p | Greedy d |"),
        "{md}"
    );
    // Map 0 replayed per planner: two panels of 32 x 32 cells of 12 pixels, the ridges dark,
    // the ground the camera saw in full colour and the rest faded.
    assert!(stdout.contains("paths of map 0 at budget 12"), "{stdout}");
    let paths = image::open(out.join("paths.png")).unwrap().to_rgb8();
    assert_eq!(paths.width(), 2 * (32 * 12 + 30) + 30);
    let count = |rgb: [u8; 3]| paths.pixels().filter(|p| p.0 == rgb).count();
    assert!(count([60, 60, 60]) > 2 * 100 * 12 * 12, "ridges drawn");
    let full = [[226, 200, 142], [170, 165, 180], [140, 190, 215]]
        .map(count)
        .iter()
        .sum::<usize>();
    assert!(full > 2 * 12 * 12, "the camera saw some ground: {full} px");
}

#[test]
fn the_anytime_experiment_writes_its_table_and_plot() {
    let out = temp_dir("anytime");
    let (code, stdout, stderr) = continuum(&[
        "experiment",
        "planners",
        "--maps",
        "1",
        "--ms",
        "0.5,2",
        "--greedy-samples",
        "2",
        "--mars-budget",
        "6",
        "--mvp-budget",
        "40",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{stderr}");
    let csv = std::fs::read_to_string(out.join("anytime.csv")).unwrap();
    // Two studies x (two limits x imcts and mcts + one Greedy sample count).
    assert_eq!(csv.lines().count(), 1 + 2 * (2 * 2 + 1), "{csv}");
    for study in ["mars", "mvp"] {
        for planner in ["imcts", "mcts", "greedy"] {
            assert!(
                csv.lines()
                    .any(|l| l.starts_with(&format!("{study},{planner},"))),
                "{study} {planner}: {csv}"
            );
        }
    }
    let png = std::fs::read(out.join("anytime.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    assert!(stdout.contains("anytime.png"), "{stdout}");
    let (code, _, stderr) = continuum(&[
        "experiment",
        "planners",
        "--ms",
        "0",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 2, "{stderr}");
    assert!(stderr.contains("--ms"), "{stderr}");
}
