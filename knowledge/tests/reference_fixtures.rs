//! Agreement with an independent implementation: posteriors of every variable on networks of
//! 30 to 40 nodes with loops, given hard and soft evidence, against pyAgrum's exact junction-tree
//! inference (LazyPropagation). The fixtures and the script that made them are in
//! `tests/fixtures/bn/` (see its README for the exact command); `brute_small` was made by
//! brute-force enumeration in that script, and `loopy37_pgmpy.bif` is the same network as
//! `loopy37.bif` written by pgmpy instead of pyAgrum.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::needless_range_loop)]

use std::path::{Path, PathBuf};

use knowledge::{write_bif, BayesNet, Evidence};
use serde::Deserialize;

#[derive(Deserialize)]
struct Fixture {
    network: String,
    queries: Vec<Query>,
}

#[derive(Deserialize)]
struct Query {
    evidence: std::collections::BTreeMap<String, String>,
    soft: std::collections::BTreeMap<String, Vec<f64>>,
    posteriors: std::collections::BTreeMap<String, Vec<f64>>,
}

fn dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/bn")
}

/// Checks every query of a fixture against `bif` (which defaults to the fixture's own network).
fn check(json: &str, bif: Option<&str>) -> usize {
    let fixture: Fixture =
        serde_json::from_str(&std::fs::read_to_string(dir().join(json)).unwrap()).unwrap();
    let net = BayesNet::from_bif_file(&dir().join(bif.unwrap_or(&fixture.network))).unwrap();
    let mut checked = 0;
    for (qi, q) in fixture.queries.iter().enumerate() {
        let mut e = Evidence::new();
        for (var, state) in &q.evidence {
            e.observe(&net, var, state).unwrap();
        }
        for (var, lik) in &q.soft {
            e.likelihood(&net, var, lik).unwrap();
        }
        // All marginals at once (the junction tree) and one at a time (variable elimination).
        let targets: Vec<_> = q.posteriors.keys().map(|v| net.var(v).unwrap()).collect();
        let all = net.posteriors(&targets, &e).unwrap();
        for ((var, want), from_tree) in q.posteriors.iter().zip(&all) {
            let got = net.posterior(net.var(var).unwrap(), &e).unwrap();
            assert_eq!(got.len(), want.len());
            assert_eq!(from_tree.len(), want.len());
            for ((g, t), w) in got.iter().zip(from_tree).zip(want) {
                assert!(
                    (g - w).abs() < 1e-9,
                    "{json} query {qi} {var}: {got:?} vs pyAgrum {want:?}"
                );
                assert!(
                    (t - w).abs() < 1e-9,
                    "{json} query {qi} {var}: junction tree {from_tree:?} vs pyAgrum {want:?}"
                );
            }
            checked += 1;
        }
    }
    checked
}

#[test]
fn loopy30_matches_pyagrum() {
    assert_eq!(check("loopy30_a.json", None), 30 * 10);
}

#[test]
fn loopy37_matches_pyagrum() {
    assert_eq!(check("loopy37.json", None), 37 * 10);
}

#[test]
fn loopy37_written_by_pgmpy_gives_the_same_answers() {
    assert_eq!(check("loopy37.json", Some("loopy37_pgmpy.bif")), 37 * 10);
}

#[test]
fn loopy40_matches_pyagrum() {
    assert_eq!(check("loopy40_c.json", None), 40 * 10);
}

#[test]
fn small_loop_matches_brute_force_enumeration() {
    assert_eq!(check("brute_small.json", None), 6 * 10);
}

#[test]
fn pyagrum_and_pgmpy_files_read_as_the_same_network_and_round_trip() {
    let a = BayesNet::from_bif_file(&dir().join("loopy37.bif")).unwrap();
    let b = BayesNet::from_bif_file(&dir().join("loopy37_pgmpy.bif")).unwrap();
    assert_eq!(a.len(), 37);
    for id in a.ids() {
        let name = &a.variable(id).name;
        let other = b.var(name).unwrap();
        assert_eq!(a.variable(id).states, b.variable(other).states, "{name}");
        let pa: Vec<&str> = a
            .parents(id)
            .iter()
            .map(|p| a.variable(*p).name.as_str())
            .collect();
        let pb: Vec<&str> = b
            .parents(other)
            .iter()
            .map(|p| b.variable(*p).name.as_str())
            .collect();
        assert_eq!(pa, pb, "{name}");
        assert_eq!(a.cpt(id).table, b.cpt(other).table, "{name}");
    }
    let again = BayesNet::from_bif_str(&write_bif(&a), "written").unwrap();
    assert_eq!(
        a.cpt(a.ids().next().unwrap()),
        again.cpt(again.ids().next().unwrap())
    );
    assert_eq!(write_bif(&again), write_bif(&a));
}
