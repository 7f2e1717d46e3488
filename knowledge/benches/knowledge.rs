//! Benchmarks of the knowledge engine: (a) one likelihood-message update of the Mars template,
//! as the planner does for every simulated rock observation; (b) a full posterior query (all 37
//! marginals) on the 37-node loopy reference network with hard and soft evidence; (c) all
//! marginals (one junction-tree calibration) of chains of 1,000 and 30,000 binary variables with
//! evidence at both ends, and of a wide random network of 2,000 variables.

#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

use std::hint::black_box;
use std::path::Path;

use criterion::{criterion_group, criterion_main, Criterion};
use knowledge::{mars_network, BayesNet, Evidence, LikelihoodTemplate, VarId};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn mars_template_update(c: &mut Criterion) {
    let net = mars_network().unwrap();
    let l = net.var("L").unwrap();
    let template = LikelihoodTemplate::compile(&net, l).unwrap();
    let mut state = template.state();
    let z: Vec<_> = ["Z1", "Z2", "Z3"]
        .iter()
        .map(|n| template.node(net.var(n).unwrap()).unwrap())
        .collect();
    let mut belief = [1.0 / 3.0; 3];
    let mut msg = [0.0; 3];
    let mut k = 0usize;
    c.bench_function("mars_template_rock_update", |b| {
        b.iter(|| {
            k = k.wrapping_add(1);
            template.clear(&mut state);
            for (i, node) in z.iter().enumerate() {
                template.observe(&mut state, *node, (k + i) % 3);
            }
            template.root_message(&mut state, &mut msg);
            let mut sum = 0.0;
            for (bl, m) in belief.iter_mut().zip(&msg) {
                *bl *= m;
                sum += *bl;
            }
            belief.iter_mut().for_each(|bl| *bl /= sum);
            black_box(&belief);
        })
    });
}

fn loopy37_full_query(c: &mut Criterion) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/bn/loopy37.bif");
    let net = BayesNet::from_bif_file(&path).unwrap();
    // The evidence of the fixture's richest query: four hard observations and three likelihoods.
    let mut e = Evidence::new();
    for (v, s) in [("N03", 0), ("N11", 1), ("N20", 0), ("N31", 1)] {
        e.observe_index(net.var(v).unwrap(), s);
    }
    for v in ["N07", "N15", "N26"] {
        let id = net.var(v).unwrap();
        let lik: Vec<f64> = (0..net.card(id)).map(|s| 0.3 + 0.2 * s as f64).collect();
        e.likelihood_index(&net, id, &lik).unwrap();
    }
    let targets: Vec<VarId> = net.ids().collect();
    c.bench_function("loopy37_all_marginals", |b| {
        b.iter(|| black_box(net.posteriors(&targets, &e).unwrap()))
    });
}

/// A chain X0 -> X1 -> ... of `n` binary variables.
fn chain(n: usize) -> BayesNet {
    let names: Vec<String> = (0..n).map(|i| format!("X{i}")).collect();
    let mut b = BayesNet::builder("chain");
    for name in &names {
        b = b.variable(name, &["a", "b"]);
    }
    b = b.cpt(&names[0], &[], vec![0.3, 0.7]);
    for i in 1..n {
        b = b.cpt(
            &names[i],
            &[names[i - 1].as_str()],
            vec![0.9, 0.1, 0.2, 0.8],
        );
    }
    b.build().unwrap()
}

fn chain_all_marginals(c: &mut Criterion) {
    let mut group = c.benchmark_group("chain_all_marginals");
    group.sample_size(10);
    for n in [1_000, 30_000] {
        let net = chain(n);
        let mut e = Evidence::new();
        e.observe(&net, "X0", "a").unwrap();
        e.observe(&net, &format!("X{}", n - 1), "b").unwrap();
        let targets: Vec<VarId> = net.ids().collect();
        group.bench_function(n.to_string(), |b| {
            b.iter(|| black_box(net.posteriors(&targets, &e).unwrap()))
        });
    }
    group.finish();
}

/// 2,000 variables of 2 to 4 states, each with up to three parents among the 8 declared just
/// before it: wide (its naive product of all states overflows any integer) but of small
/// treewidth.
fn wide_random(n: usize) -> BayesNet {
    let mut rng = ChaCha8Rng::seed_from_u64(2026);
    let cards: Vec<usize> = (0..n).map(|_| rng.random_range(2..=4)).collect();
    let names: Vec<String> = (0..n).map(|i| format!("V{i}")).collect();
    let mut b = BayesNet::builder("wide");
    for (name, &card) in names.iter().zip(&cards) {
        let states: Vec<String> = (0..card).map(|s| format!("s{s}")).collect();
        let states: Vec<&str> = states.iter().map(String::as_str).collect();
        b = b.variable(name, &states);
    }
    for v in 0..n {
        let mut parents: Vec<usize> = Vec::new();
        let k = rng.random_range(0..=3.min(v));
        while parents.len() < k {
            let p = v - rng.random_range(1..=v.min(8));
            if !parents.contains(&p) {
                parents.push(p);
            }
        }
        let rows: usize = parents.iter().map(|&p| cards[p]).product();
        let mut table = Vec::with_capacity(rows * cards[v]);
        for _ in 0..rows {
            let row: Vec<f64> = (0..cards[v]).map(|_| rng.random_range(0.05..1.0)).collect();
            let sum: f64 = row.iter().sum();
            table.extend(row.iter().map(|x| x / sum));
        }
        let pnames: Vec<&str> = parents.iter().map(|&p| names[p].as_str()).collect();
        b = b.cpt(&names[v], &pnames, table);
    }
    b.build().unwrap()
}

fn wide_random_all_marginals(c: &mut Criterion) {
    let net = wide_random(2_000);
    let mut e = Evidence::new();
    for (v, s) in [(10, 0), (700, 1), (1_500, 0), (1_999, 1)] {
        e.observe_index(net.ids().nth(v).unwrap(), s);
    }
    let targets: Vec<VarId> = net.ids().collect();
    let mut group = c.benchmark_group("wide_random_all_marginals");
    group.sample_size(10);
    group.bench_function("2000", |b| {
        b.iter(|| black_box(net.posteriors(&targets, &e).unwrap()))
    });
    group.finish();
}

criterion_group!(
    benches,
    mars_template_update,
    loopy37_full_query,
    chain_all_marginals,
    wide_random_all_marginals
);
criterion_main!(benches);
