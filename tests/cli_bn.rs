//! `continuum bn`: what a user sees on good and bad input, and the exit codes.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::needless_range_loop)]

mod support;
use support::continuum;

use std::path::PathBuf;

const MARS: &str = "autonomy/networks/mars.bif";

fn temp_file(name: &str, text: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("continuum-cli-bn-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn query_json_gives_the_posterior_of_the_location_after_a_uv_reading() {
    let (code, out, err) = continuum(&[
        "bn",
        "query",
        MARS,
        "--evidence",
        "U=high",
        "--target",
        "L",
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let doc: serde_json::Value = serde_json::from_str(&out).unwrap();
    let l = &doc["posteriors"]["L"];
    let p: Vec<f64> = ["desert", "volcanic", "riverbed"]
        .iter()
        .map(|s| l[s].as_f64().unwrap())
        .collect();
    assert!((p.iter().sum::<f64>() - 1.0).abs() < 1e-12);
    // By hand: P(U=high | L) = sum_b P(b | L) P(U=high | b), with P(U=high | b) = (0.02, 0.05, 0.9).
    let lik = [
        0.8 * 0.02 + 0.15 * 0.05 + 0.05 * 0.9,
        0.1 * 0.02 + 0.8 * 0.05 + 0.1 * 0.9,
        0.05 * 0.02 + 0.15 * 0.05 + 0.8 * 0.9,
    ];
    let total: f64 = lik.iter().sum();
    for (got, l) in p.iter().zip(lik) {
        assert!((got - l / total).abs() < 1e-12, "{p:?}");
    }
}

#[test]
fn query_table_lists_every_variable_by_default() {
    let (code, out, _) = continuum(&["bn", "query", MARS, "--soft", "B=0.1,0.1,1"]);
    assert_eq!(code, 0);
    for var in ["L", "R", "F1", "Z3", "B", "U"] {
        assert!(
            out.lines().any(|l| l.starts_with(&format!("{var} "))),
            "{var} missing:\n{out}"
        );
    }
}

#[test]
fn check_summarises_the_mars_network() {
    let (code, out, _) = continuum(&["bn", "check", MARS]);
    assert_eq!(code, 0);
    assert!(out.contains("variables    10"), "{out}");
    assert!(out.contains("polytree"), "{out}");
    let fixtures = "autonomy/tests/fixtures/bn/loopy37.bif";
    let (code, out, _) = continuum(&["bn", "check", fixtures]);
    assert_eq!(code, 0);
    assert!(
        out.contains("variables    37") && out.contains("has undirected loops"),
        "{out}"
    );
}

#[test]
fn bad_input_exits_with_two_and_names_the_problem() {
    let (code, _, err) = continuum(&["bn", "query", MARS, "--evidence", "Q=high"]);
    assert_eq!(code, 2);
    assert!(err.contains("unknown variable `Q`"), "{err}");

    let (code, _, err) = continuum(&["bn", "query", MARS, "--evidence", "U=purple"]);
    assert_eq!(code, 2);
    assert!(
        err.contains("no state `purple`") && err.contains("low, medium, high"),
        "{err}"
    );

    let (code, _, err) = continuum(&["bn", "query", MARS, "--soft", "U=0.5,x,1"]);
    assert_eq!(code, 2);
    assert!(err.contains("`x` is not a number"), "{err}");

    let (code, _, err) = continuum(&["bn", "query", MARS, "--soft", "U=0,0,0"]);
    assert_eq!(code, 2);
    assert!(err.contains("not all zero"), "{err}");

    let (code, _, err) = continuum(&["bn", "query", MARS, "--evidence", "U"]);
    assert_eq!(code, 2);
    assert!(err.contains("VARIABLE=VALUE"), "{err}");

    // Two observations of one variable contradict or repeat each other: refused, not "last wins".
    let (code, _, err) = continuum(&[
        "bn",
        "query",
        MARS,
        "--evidence",
        "U=low",
        "--evidence",
        "U=high",
    ]);
    assert_eq!(code, 2);
    assert!(err.contains("`U` is given more than once"), "{err}");
    let (code, _, err) = continuum(&[
        "bn",
        "query",
        MARS,
        "--evidence",
        "U=low",
        "--soft",
        "U=0.2,0.3,0.5",
    ]);
    assert_eq!(code, 2);
    assert!(err.contains("`U` is given more than once"), "{err}");

    let (code, _, err) = continuum(&["bn", "check", "no/such/file.bif"]);
    assert_eq!(code, 2);
    assert!(err.contains("no/such/file.bif"), "{err}");
}

#[test]
fn malformed_network_file_is_reported_with_file_line_and_node() {
    let path = temp_file(
        "broken.bif",
        "variable A {\n  type discrete [ 2 ] { x, y };\n}\nprobability ( A ) {\n  table 0.5, 0.6;\n}\n",
    );
    let (code, _, err) = continuum(&["bn", "check", path.to_str().unwrap()]);
    assert_eq!(code, 2);
    assert!(
        err.contains("broken.bif:5: node `A`: table sums to 1.1"),
        "{err}"
    );
}

#[test]
fn impossible_evidence_is_bad_input() {
    let path = temp_file(
        "det.bif",
        "variable A { type discrete [ 2 ] { x, y }; }\nvariable B { type discrete [ 2 ] { x, y }; }\n\
         probability ( A ) { table 1.0, 0.0; }\nprobability ( B | A ) { (x) 1.0, 0.0; (y) 0.0, 1.0; }\n",
    );
    let (code, _, err) = continuum(&["bn", "query", path.to_str().unwrap(), "-e", "B=y"]);
    assert_eq!(code, 2);
    assert!(err.contains("probability zero"), "{err}");
}

#[test]
fn conflicting_hard_evidence_exits_with_two_and_names_the_evidence() {
    let path = temp_file(
        "conflict.bif",
        "variable A { type discrete [ 2 ] { x, y }; }\nvariable B { type discrete [ 2 ] { x, y }; }\n\
         variable C { type discrete [ 2 ] { x, y }; }\n\
         probability ( A ) { table 0.5, 0.5; }\nprobability ( B | A ) { (x) 1.0, 0.0; (y) 0.0, 1.0; }\n\
         probability ( C | B ) { (x) 0.3, 0.7; (y) 0.6, 0.4; }\n",
    );
    let file = path.to_str().unwrap();
    // All marginals (the junction tree) and one target (variable elimination) alike.
    for extra in [&[][..], &["-t", "C"][..]] {
        let mut args = vec!["bn", "query", file, "-e", "A=x", "-e", "B=y"];
        args.extend_from_slice(extra);
        let (code, out, err) = continuum(&args);
        assert_eq!(code, 2, "{args:?}: {out}");
        assert!(err.contains("A=x, B=y"), "{err}");
        assert!(err.contains("probability zero"), "{err}");
    }
}

#[test]
fn rows_summing_to_one_within_tolerance_are_renormalised_with_one_warning() {
    let path = temp_file(
        "thirds.bif",
        "variable A { type discrete [ 3 ] { a, b, c }; }\nvariable B { type discrete [ 2 ] { x, y }; }\n\
         probability ( A ) { table 0.3333333, 0.3333333, 0.3333333; }\n\
         probability ( B | A ) { (a) 0.5, 0.5; (b) 0.2, 0.8; (c) 0.9, 0.1; }\n",
    );
    let (code, out, err) = continuum(&["bn", "query", path.to_str().unwrap(), "--json"]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(err.matches("renormalised").count(), 1, "{err}");
    assert!(err.contains("`A` (1)"), "{err}");
    let doc: serde_json::Value = serde_json::from_str(&out).unwrap();
    let a = doc["posteriors"]["A"]["a"].as_f64().unwrap();
    assert!((a - 1.0 / 3.0).abs() < 1e-15, "{a}");
}
