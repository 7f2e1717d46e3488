//! `continuum bn`: what a user sees on good and bad input, and the exit codes.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::needless_range_loop)]

mod support;
use support::continuum;

use std::path::PathBuf;

const MARS: &str = "knowledge/networks/mars.bif";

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
    let fixtures = "knowledge/tests/fixtures/bn/loopy37.bif";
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

    // Two different states of one variable contradict each other: refused, not "last wins".
    let (code, _, err) = continuum(&[
        "bn",
        "query",
        MARS,
        "--evidence",
        "L=desert",
        "--evidence",
        "L=volcanic",
    ]);
    assert_eq!(code, 2);
    assert!(
        err.contains("--evidence L=volcanic: `L` is already observed as `desert`"),
        "{err}"
    );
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

#[test]
fn the_same_observation_twice_is_taken_once() {
    let once = continuum(&["bn", "query", MARS, "-e", "U=high", "--json"]);
    let twice = continuum(&[
        "bn", "query", MARS, "-e", "U=high", "-e", "U = high", "--json",
    ]);
    assert_eq!(once.0, 0, "{}", once.2);
    assert_eq!(twice.0, 0, "{}", twice.2);
    let posteriors = |out: &str| {
        let doc: serde_json::Value = serde_json::from_str(out).unwrap();
        doc["posteriors"].clone()
    };
    assert_eq!(posteriors(&once.1), posteriors(&twice.1));
}

#[test]
fn contradictions_in_a_network_file_are_refused_with_file_and_line() {
    let head = "variable A { type discrete [ 2 ] { x, y }; }\n";
    let cases = [
        (
            "two_tables.bif",
            format!("{head}probability ( A ) {{\n  table 0.5, 0.5;\n  table 0.1, 0.9;\n}}\n"),
            "two_tables.bif:4: node `A`: second `table` line (first on line 3)",
        ),
        (
            "two_types.bif",
            "variable A {\n  type discrete [ 2 ] { x, y };\n  type discrete [ 3 ] { x, y, z };\n}\n\
             probability ( A ) { table 0.2, 0.3, 0.5; }\n"
                .to_string(),
            "two_types.bif:3: node `A`: second `type` declaration (first on line 2)",
        ),
    ];
    for (name, text, message) in cases {
        let path = temp_file(name, &text);
        for command in ["check", "query"] {
            let (code, _, err) = continuum(&["bn", command, path.to_str().unwrap()]);
            assert_eq!(code, 2, "{name} {command}: {err}");
            assert!(err.contains(message), "{name} {command}: {err}");
        }
    }
}

#[test]
fn a_byte_order_mark_at_the_start_of_a_network_file_is_skipped() {
    let text = std::fs::read_to_string(MARS).unwrap();
    let path = temp_file("bom.bif", &format!("\u{feff}{text}"));
    let (code, out, err) = continuum(&["bn", "check", path.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    let (_, plain, _) = continuum(&["bn", "check", MARS]);
    // The same summary, but for the file name.
    assert_eq!(
        out.replace(path.to_str().unwrap(), "FILE"),
        plain.replace(MARS, "FILE")
    );
}

/// A child of `parents` binary parents: its table has 2^(parents + 1) entries.
fn wide_cpt(parents: usize) -> String {
    let mut text = String::from("network wide {}\n");
    for i in 0..=parents {
        text.push_str(&format!(
            "variable P{i} {{ type discrete [ 2 ] {{ a, b }}; }}\n"
        ));
    }
    let names: Vec<String> = (1..=parents).map(|i| format!("P{i}")).collect();
    text.push_str(&format!(
        "probability ( P0 | {} ) {{ default 0.5, 0.5; }}\n",
        names.join(", ")
    ));
    for name in &names {
        text.push_str(&format!("probability ( {name} ) {{ table 0.5, 0.5; }}\n"));
    }
    text
}

#[test]
fn regression_tables_of_2_pow_65_and_2_pow_41_entries_exit_with_two() {
    // The first panicked with "capacity overflow" (`bn query`), the second aborted on a 16 TiB
    // allocation (`bn check` and `bn query`).
    for (parents, entries) in [(64, "more than 2^64"), (40, "2199023255552")] {
        let path = temp_file(&format!("wide{parents}.bif"), &wide_cpt(parents));
        for command in ["check", "query"] {
            let (code, _, err) = continuum(&["bn", command, path.to_str().unwrap()]);
            assert_eq!(code, 2, "{parents} parents, {command}: {err}");
            assert!(
                err.contains(&format!("wide{parents}.bif:{}", parents + 3))
                    && err.contains(&format!("table of {entries} entries")),
                "{err}"
            );
        }
    }
}
