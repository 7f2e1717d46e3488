//! `continuum experiment mvp-synth` and `continuum experiment mvp-data`.

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod support;
use support::{continuum, temp_dir};

#[test]
fn the_field_data_experiment_runs_on_the_synthetic_set() {
    let dir = temp_dir("run");
    let set = dir.join("set");
    let (code, stdout, stderr) = continuum(&[
        "experiment",
        "mvp-synth",
        "--out",
        set.to_str().unwrap(),
        "--seed",
        "3",
    ]);
    assert_eq!(code, 0, "{stderr}");
    assert!(stdout.contains("100 synthetic pairs"), "{stdout}");
    let out = dir.join("out");
    let (code, stdout, stderr) = continuum(&[
        "experiment",
        "mvp-data",
        set.to_str().unwrap(),
        "--maps",
        "4",
        "--nss-cost",
        "2",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{stderr}");
    assert!(
        stdout.contains("| mcts |") && stdout.contains("| lawnmower |"),
        "{stdout}"
    );
    let trials = std::fs::read_to_string(out.join("trials.csv")).unwrap();
    assert_eq!(trials.lines().count(), 1 + 4 * 2);
    for line in trials.lines().skip(1) {
        let gain: f64 = line.split(',').nth(3).unwrap().parse().unwrap();
        assert!(gain > 0.0, "{line}");
    }
    for file in ["summary.md", "info_gain.png", "recognition.png"] {
        assert!(out.join(file).exists(), "{file}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bad_field_data_is_refused() {
    let dir = temp_dir("bad");
    let (code, _, stderr) = continuum(&["experiment", "mvp-data", dir.to_str().unwrap()]);
    assert_eq!(code, 2);
    assert!(stderr.contains("manifest.csv"), "{stderr}");
    let set = dir.join("set");
    continuum(&["experiment", "mvp-synth", "--out", set.to_str().unwrap()]);
    let (code, _, stderr) = continuum(&[
        "experiment",
        "mvp-data",
        set.to_str().unwrap(),
        "--budget",
        "5",
        "--out",
        dir.join("o").to_str().unwrap(),
    ]);
    assert_eq!(code, 2, "{stderr}");
    assert!(stderr.contains("budget"), "{stderr}");
    std::fs::remove_dir_all(&dir).unwrap();
}
