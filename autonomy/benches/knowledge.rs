//! Benchmarks of the knowledge engine: (a) one likelihood-message update of the Mars template,
//! as the planner does for every simulated rock observation; (b) a full posterior query (all 37
//! marginals) on the 37-node loopy reference network with hard and soft evidence.

#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

use std::hint::black_box;
use std::path::Path;

use autonomy::knowledge::{mars_network, BayesNet, Evidence, LikelihoodTemplate, VarId};
use criterion::{criterion_group, criterion_main, Criterion};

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

criterion_group!(benches, mars_template_update, loopy37_full_query);
criterion_main!(benches);
