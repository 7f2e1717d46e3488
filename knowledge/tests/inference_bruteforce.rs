//! Property tests: on small random networks with random hard and soft evidence, variable
//! elimination agrees with brute-force enumeration of the joint distribution, and every posterior
//! is a distribution.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::needless_range_loop)]

use knowledge::{BayesNet, Evidence, VarId};
use proptest::prelude::*;

/// A random network description: per variable its card, parents (earlier variables) and raw rows.
#[derive(Debug, Clone)]
struct Spec {
    cards: Vec<usize>,
    parents: Vec<Vec<usize>>,
    weights: Vec<Vec<f64>>,
}

fn spec() -> impl Strategy<Value = Spec> {
    (2usize..=6)
        .prop_flat_map(|n| {
            (
                proptest::collection::vec(2usize..=3, n),
                proptest::collection::vec(proptest::collection::vec(any::<bool>(), n), n),
                proptest::collection::vec(proptest::collection::vec(0.05f64..1.0, 27), n),
            )
        })
        .prop_map(|(cards, edge_bits, raw)| {
            let n = cards.len();
            let mut parents = vec![Vec::new(); n];
            for child in 0..n {
                for p in 0..child {
                    if edge_bits[child][p] && parents[child].len() < 2 {
                        parents[child].push(p);
                    }
                }
            }
            let weights = (0..n)
                .map(|v| {
                    let rows: usize = parents[v].iter().map(|&p| cards[p]).product();
                    raw[v][..rows * cards[v]].to_vec()
                })
                .collect();
            Spec {
                cards,
                parents,
                weights,
            }
        })
}

fn build(spec: &Spec) -> BayesNet {
    let names: Vec<String> = (0..spec.cards.len()).map(|i| format!("V{i}")).collect();
    let states: Vec<Vec<String>> = spec
        .cards
        .iter()
        .map(|&c| (0..c).map(|s| format!("s{s}")).collect())
        .collect();
    let mut b = BayesNet::builder("random");
    for (name, st) in names.iter().zip(&states) {
        let st: Vec<&str> = st.iter().map(String::as_str).collect();
        b = b.variable(name, &st);
    }
    for v in 0..spec.cards.len() {
        let card = spec.cards[v];
        let mut table = spec.weights[v].clone();
        for row in table.chunks_mut(card) {
            let sum: f64 = row.iter().sum();
            row.iter_mut().for_each(|x| *x /= sum);
        }
        let parents: Vec<&str> = spec.parents[v].iter().map(|&p| names[p].as_str()).collect();
        b = b.cpt(&names[v], &parents, table);
    }
    b.build().unwrap()
}

/// Enumerates the whole joint; returns unnormalised posterior marginals given the evidence.
fn brute_force(
    net: &BayesNet,
    hard: &[(usize, usize)],
    soft: &[(usize, Vec<f64>)],
) -> Vec<Vec<f64>> {
    let n = net.len();
    let cards: Vec<usize> = (0..n)
        .map(|i| net.card(VarId::from_index(net, i)))
        .collect();
    let mut marginals: Vec<Vec<f64>> = cards.iter().map(|&c| vec![0.0; c]).collect();
    let mut x = vec![0usize; n];
    loop {
        let mut p = 1.0;
        for v in 0..n {
            let id = VarId::from_index(net, v);
            let cpt = net.cpt(id);
            let mut row = 0;
            for par in &cpt.parents {
                row = row * net.card(*par) + x[par.index()];
            }
            p *= cpt.table[row * cards[v] + x[v]];
        }
        for &(v, s) in hard {
            if x[v] != s {
                p = 0.0;
            }
        }
        for (v, lik) in soft {
            p *= lik[x[*v]];
        }
        for v in 0..n {
            marginals[v][x[v]] += p;
        }
        let mut k = n;
        loop {
            if k == 0 {
                return marginals;
            }
            k -= 1;
            x[k] += 1;
            if x[k] < cards[k] {
                break;
            }
            x[k] = 0;
        }
    }
}

/// Test-side helper to get a handle by position without relying on internals.
trait FromIndex {
    fn from_index(net: &BayesNet, i: usize) -> VarId;
}
impl FromIndex for VarId {
    fn from_index(net: &BayesNet, i: usize) -> VarId {
        net.ids().nth(i).unwrap()
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    #[test]
    fn variable_elimination_equals_enumeration(
        spec in spec(),
        hard_pick in proptest::collection::vec((0usize..6, 0usize..3), 0..3),
        soft_pick in proptest::collection::vec((0usize..6, proptest::collection::vec(0.0f64..2.0, 3)), 0..3),
    ) {
        let net = build(&spec);
        let n = net.len();
        let mut evidence = Evidence::new();
        let mut hard = Vec::new();
        for (v, s) in hard_pick {
            let v = v % n;
            let s = s % spec.cards[v];
            if hard.iter().any(|(u, _)| *u == v) { continue; }
            evidence.observe_index(VarId::from_index(&net, v), s);
            hard.push((v, s));
        }
        let mut soft: Vec<(usize, Vec<f64>)> = Vec::new();
        for (v, lik) in soft_pick {
            let v = v % n;
            let mut lik = lik[..spec.cards[v]].to_vec();
            if lik.iter().all(|x| *x == 0.0) { lik[0] = 1.0; }
            evidence.likelihood_index(&net, VarId::from_index(&net, v), &lik).unwrap();
            match soft.iter_mut().find(|(u, _)| *u == v) {
                Some((_, acc)) => acc.iter_mut().zip(&lik).for_each(|(a, b)| *a *= b),
                None => soft.push((v, lik)),
            }
        }
        let expected = brute_force(&net, &hard, &soft);
        let mass: f64 = expected[0].iter().sum();
        let targets: Vec<VarId> = net.ids().collect();
        let result = net.posteriors(&targets, &evidence);
        if mass <= 1e-300 {
            prop_assert!(result.is_err());
            return Ok(());
        }
        let posteriors = result.unwrap();
        for (v, post) in posteriors.iter().enumerate() {
            let sum: f64 = post.iter().sum();
            prop_assert!((sum - 1.0).abs() < 1e-9, "sum {}", sum);
            for (s, p) in post.iter().enumerate() {
                prop_assert!((0.0..=1.0 + 1e-12).contains(p));
                let want = expected[v][s] / mass;
                prop_assert!((p - want).abs() < 1e-9, "V{} s{}: {} vs {}", v, s, p, want);
            }
        }
        let z = net.evidence_probability(&evidence).unwrap();
        prop_assert!((z - mass).abs() < 1e-9 * mass.max(1.0), "P(e) {} vs {}", z, mass);
    }
}

#[test]
fn impossible_evidence_is_an_error_not_a_nan() {
    let net = BayesNet::builder("det")
        .variable("A", &["x", "y"])
        .variable("B", &["x", "y"])
        .cpt("A", &[], vec![1.0, 0.0])
        .cpt("B", &["A"], vec![1.0, 0.0, 0.0, 1.0])
        .build()
        .unwrap();
    let mut e = Evidence::new();
    e.observe(&net, "B", "y").unwrap();
    let a = net.var("A").unwrap();
    assert_eq!(
        net.posterior(a, &e),
        Err(knowledge::QueryError::ImpossibleEvidence {
            evidence: "B=y".to_string()
        })
    );
}

#[test]
fn joint_posterior_of_a_family_matches_the_product_of_parts() {
    let net = knowledge::mars_network().unwrap();
    let (l, b) = (net.var("L").unwrap(), net.var("B").unwrap());
    let mut e = Evidence::new();
    e.observe(&net, "U", "high").unwrap();
    let joint = net.joint_posterior(&[l, b], &e).unwrap();
    let pl = net.posterior(l, &e).unwrap();
    let pb = net.posterior(b, &e).unwrap();
    for li in 0..3 {
        let row: f64 = (0..3).map(|bi| joint.values[li * 3 + bi]).sum();
        assert!((row - pl[li]).abs() < 1e-12);
    }
    for bi in 0..3 {
        let col: f64 = (0..3).map(|li| joint.values[li * 3 + bi]).sum();
        assert!((col - pb[bi]).abs() < 1e-12);
    }
    // Asked in the other order, the layout follows the question.
    let swapped = net.joint_posterior(&[b, l], &e).unwrap();
    assert!((swapped.values[2 * 3] - joint.values[2]).abs() < 1e-15);
}
