//! `continuum experiment mvp`: outputs, and requests refused before any work.

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod support;
use support::{continuum, temp_dir};

#[test]
fn a_small_study_with_a_terrain_prior_writes_tables_iv_to_vi() {
    let out = temp_dir("small");
    let (code, stdout, stderr) = continuum(&[
        "experiment",
        "mvp",
        "--maps",
        "3",
        "--budgets",
        "40,60",
        "--iterations",
        "5",
        "--terrain-prior",
        "0.5",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{stderr}");
    let csv = std::fs::read_to_string(out.join("trials.csv")).unwrap();
    let rows: Vec<&str> = csv.lines().collect();
    assert_eq!(rows.len(), 1 + 3 * 2 * 4);
    // Every mission ends at the goal.
    assert!(
        rows[1..]
            .iter()
            .all(|r| r.split(',').nth(8) == Some("true")),
        "{csv}"
    );
    let md = std::fs::read_to_string(out.join("summary.md")).unwrap();
    for label in [
        "tbl:mvpinfo-gain",
        "tbl:mvpacc-score",
        "tbl:prior1",
        "Experiment 1",
        "P(W | T) learned from every observed cell",
        "## Maps to resolve the differences in information gain on W",
    ] {
        assert!(md.contains(label), "{label} missing");
    }
    assert!(stdout.contains("24 trials"));
    assert!(out.join("info_gain.png").exists() && out.join("recognition.png").exists());
    // Map 0 at budget 60, one panel per planner: two rows (of three, then one) of 20 x 20
    // cells of 20 pixels.
    assert!(stdout.contains("paths of map 0 at budget 60"), "{stdout}");
    let paths = image::open(out.join("paths.png")).unwrap();
    assert_eq!((paths.width(), paths.height()), (1320, 977));
}

#[test]
fn the_summary_names_the_learning_rule_it_ran_with() {
    let out = temp_dir("learning");
    let config = out.join("mvp.toml");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(&config, "learning = \"spectrometer_cells\"\n").unwrap();
    let (o, c) = (out.to_str().unwrap(), config.to_str().unwrap());
    let args = ["--maps", "1", "--budgets", "40", "--policies", "greedy"];
    let mut run = vec!["experiment", "mvp", "--config", c, "--out", o];
    run.extend_from_slice(&args);
    let (code, _, stderr) = continuum(&run);
    assert_eq!(code, 0, "{stderr}");
    let md = std::fs::read_to_string(out.join("summary.md")).unwrap();
    assert!(
        md.contains("learned from the cells the spectrometer read only")
            && !md.contains("every observed cell"),
        "{md}"
    );
    let written = std::fs::read_to_string(out.join("config.toml")).unwrap();
    assert!(
        written.contains("learning = \"spectrometer_cells\""),
        "{written}"
    );
}

#[test]
fn infeasible_requests_exit_with_two_before_any_work() {
    let dir = temp_dir("bad");
    let o = dir.to_str().unwrap();
    let cases: &[(&[&str], &str)] = &[
        (&["--budgets", "30"], "cannot reach the goal"),
        (&["--dirichlet-prior", "pavement=1,0,1"], "must be positive"),
        (&["--dirichlet-prior", "pavement=1,2"], "2 values given"),
        (
            &["--dirichlet-prior", "swamp=1,1,1"],
            "unknown terrain `swamp`",
        ),
        (&["--terrain-prior", "1.2"], "strictly between 0 and 1"),
        (
            &["--policies", "lawnmower,spiral"],
            "unknown policy `spiral`",
        ),
    ];
    for (extra, message) in cases {
        let mut args = vec!["experiment", "mvp", "--maps", "2", "--out", o];
        args.extend_from_slice(extra);
        let (code, _, stderr) = continuum(&args);
        assert_eq!(code, 2, "{extra:?}: {stderr}");
        assert!(stderr.contains(message), "{extra:?}: {stderr}");
        assert!(
            !dir.join("trials.csv").exists(),
            "{extra:?} did work before refusing"
        );
    }
    // Settings files: the offending key and what it should be are named.
    let config = dir.join("mvp.toml");
    let files: &[(&str, &[&str])] = &[
        ("goal = [3, 25]\n", &["goal", "outside the map"]),
        (
            "learning = \"sometimes\"\n",
            &["line 1", "`every_observed_cell` or `spectrometer_cells`"],
        ),
    ];
    for (text, messages) in files {
        std::fs::write(&config, text).unwrap();
        let c = config.to_str().unwrap();
        let (code, _, stderr) = continuum(&["experiment", "mvp", "--config", c, "--out", o]);
        assert_eq!(code, 2, "{text}: {stderr}");
        assert!(
            messages.iter().all(|m| stderr.contains(m)),
            "{text}: {stderr}"
        );
    }
}
