//! Numeric flags that make no sense (NaN, infinities, negative values, requests for unbounded
//! work) are refused before any work: exit 2, the flag named, at once instead of running or
//! hanging.

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod support;
use support::{continuum, temp_dir};

use std::time::{Duration, Instant};

#[test]
fn numeric_flags_out_of_range_exit_with_two_and_name_the_flag() {
    let out = temp_dir("args");
    let o = out.to_str().unwrap();
    // (arguments, the flag the error must name)
    let cases: &[(&[&str], &str)] = &[
        (&["experiment", "mars", "--jobs", "100000"], "--jobs"),
        (&["experiment", "mars", "--jobs", "0"], "--jobs"),
        (&["experiment", "mvp", "--jobs", "-3"], "--jobs"),
        (&["experiment", "marslab", "--jobs", "5000"], "--jobs"),
        (&["experiment", "planners", "--jobs", "100000"], "--jobs"),
        (
            &["experiment", "mars", "--iterations", "1000000000000"],
            "--iterations",
        ),
        (
            &["experiment", "mvp", "--iterations", "1000001"],
            "--iterations",
        ),
        (
            &["experiment", "mars", "--time-limit", "nan"],
            "--time-limit",
        ),
        (
            &["experiment", "mars", "--time-limit", "-1"],
            "--time-limit",
        ),
        (
            &["experiment", "mars", "--time-limit", "1e300"],
            "--time-limit",
        ),
        (&["experiment", "mars", "--maps", "100000000"], "--maps"),
        (&["experiment", "mars", "--budgets", "1000000"], "--budgets"),
        (
            &["experiment", "mvp", "--terrain-prior", "-0.5"],
            "--terrain-prior",
        ),
        (
            &["experiment", "mvp", "--terrain-prior", "1"],
            "--terrain-prior",
        ),
        (
            &["experiment", "mvp", "--terrain-prior", "nan"],
            "--terrain-prior",
        ),
        (
            &["experiment", "mvp", "--dirichlet-prior", "0=1e308,1,1"],
            "--dirichlet-prior",
        ),
        (
            &["experiment", "planners", "--mars-budget", "-1"],
            "--mars-budget",
        ),
        (
            &["experiment", "planners", "--mvp-budget", "4000000000"],
            "--mvp-budget",
        ),
        (&["experiment", "marslab", "--trials", "0"], "--trials"),
        (
            &["experiment", "mvp-data", "x", "--nss-cost", "0"],
            "--nss-cost",
        ),
        (&["experiment", "mvp-data", "x", "--maps", "1"], "--maps"),
        (&["experiment", "mvp-synth", "--pairs", "1e9"], "--pairs"),
        (&["sim", "labelled-set", "--frames", "-1"], "--frames"),
        (&["sim-bridge", "--duration", "nan"], "--duration"),
        (&["sim-bridge", "--duration", "-5"], "--duration"),
        (&["sim-bridge", "--duration", "inf"], "--duration"),
        (&["sim-bridge", "--camera-hz", "0"], "--camera-hz"),
        (&["sim-bridge", "--pose-hz", "-50"], "--pose-hz"),
        (&["sim-bridge", "--domain-id", "233"], "--domain-id"),
        (&["rover", "--connect-timeout", "inf"], "--connect-timeout"),
        (&["rover", "--domain-id", "-1"], "--domain-id"),
        (&["mission", "--seed", "-1"], "--seed"),
        (&["perceive", "x.png", "--gsd-mm", "nan"], "--gsd-mm"),
        (&["perceive", "eval", "x", "--gsd-mm", "-0.5"], "--gsd-mm"),
        (
            &["perceive", "train", "x", "--out", "m.json", "--depth", "60"],
            "--depth",
        ),
        (
            &["perceive", "train", "x", "--out", "m.json", "--jobs", "0"],
            "--jobs",
        ),
        (
            &["dataset", "eval", "x.mcap", "--gsd-mm", "inf"],
            "--gsd-mm",
        ),
    ];
    for (args, flag) in cases {
        let mut full = args.to_vec();
        // Commands that would write something write it into the test's folder.
        if !matches!(args[0], "sim-bridge" | "rover") && !args.contains(&"--out") {
            full.extend_from_slice(&["--out", o]);
        }
        let started = Instant::now();
        let (code, _, stderr) = continuum(&full);
        assert_eq!(code, 2, "{args:?}: {stderr}");
        assert!(stderr.contains(flag), "{args:?} must name {flag}: {stderr}");
        assert!(
            !stderr.contains("unexpected argument"),
            "{args:?}: a negative value read as an option: {stderr}"
        );
        assert!(
            started.elapsed() < Duration::from_secs(10),
            "{args:?} took {:?}",
            started.elapsed()
        );
    }
}

#[test]
fn sensible_values_at_the_limits_are_accepted() {
    // A prior strictly inside (0, 1) and a thread count within the limit run (a small study).
    let out = temp_dir("limits");
    let (code, stdout, stderr) = continuum(&[
        "experiment",
        "mvp",
        "--maps",
        "1",
        "--budgets",
        "60",
        "--policies",
        "greedy",
        "--terrain-prior",
        "0.5",
        "--jobs",
        "16",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{stderr}");
    assert!(stdout.contains("1 trials"), "{stdout}");
}
