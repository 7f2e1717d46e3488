//! The shipped Mars network meets the paper's design requirement: the camera is weakly and the
//! UV sensor strongly informative about the location type L. The figures here are the ones
//! quoted in the comment of `networks/mars.bif`.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::needless_range_loop)]

use knowledge::{mars_network, BayesNet, Evidence, LikelihoodTemplate};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn sample(rng: &mut ChaCha8Rng, p: &[f64]) -> usize {
    let u: f64 = rng.random();
    let mut acc = 0.0;
    for (i, x) in p.iter().enumerate() {
        acc += x;
        if u < acc {
            return i;
        }
    }
    p.len() - 1
}

fn row(net: &BayesNet, var: &str, parent_state: usize) -> Vec<f64> {
    let id = net.var(var).unwrap();
    let card = net.card(id);
    net.cpt(id).table[parent_state * card..(parent_state + 1) * card].to_vec()
}

#[test]
fn one_uv_reading_gives_the_true_class_0_579_on_average() {
    let net = mars_network().unwrap();
    let (l, u) = (net.var("L").unwrap(), net.var("U").unwrap());
    let mut expected_true = 0.0;
    for lt in 0..3 {
        let mut e = Evidence::new();
        e.observe_index(l, lt);
        let p_u = net.posterior(u, &e).unwrap();
        for (us, pu) in p_u.iter().enumerate() {
            let mut eu = Evidence::new();
            eu.observe_index(u, us);
            expected_true += net.cpt(l).table[lt] * pu * net.posterior(l, &eu).unwrap()[lt];
        }
    }
    assert!((expected_true - 0.5789).abs() < 5e-5, "{expected_true}");
}

/// Expected probability of the true class after `rocks` rocks of one cell, by seeded Monte Carlo;
/// with `noisy` the features are seen through the camera model, else exactly.
fn rocks_of_a_cell(rocks: usize, noisy: bool, trials: usize) -> f64 {
    let net = mars_network().unwrap();
    let l = net.var("L").unwrap();
    let template = LikelihoodTemplate::compile(&net, l).unwrap();
    let mut state = template.state();
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut total = 0.0;
    let mut msg = [0.0; 3];
    for _ in 0..trials {
        let lt = sample(&mut rng, &net.cpt(l).table);
        let mut belief = net.cpt(l).table.clone();
        for _ in 0..rocks {
            let r = sample(&mut rng, &row(&net, "R", lt));
            template.clear(&mut state);
            for (f, z) in [("F1", "Z1"), ("F2", "Z2"), ("F3", "Z3")] {
                let fs = sample(&mut rng, &row(&net, f, r));
                if noisy {
                    let zs = sample(&mut rng, &row(&net, z, fs));
                    template.observe(&mut state, template.node(net.var(z).unwrap()).unwrap(), zs);
                } else {
                    template.observe(&mut state, template.node(net.var(f).unwrap()).unwrap(), fs);
                }
            }
            template.root_message(&mut state, &mut msg);
            let mut sum = 0.0;
            for (b, m) in belief.iter_mut().zip(&msg) {
                *b *= m;
                sum += *b;
            }
            belief.iter_mut().for_each(|b| *b /= sum);
        }
        total += belief[lt];
    }
    total / trials as f64
}

#[test]
fn the_rocks_of_a_cell_tell_less_than_one_uv_reading() {
    let seen = rocks_of_a_cell(6, true, 20_000);
    let exact = rocks_of_a_cell(6, false, 20_000);
    assert!((seen - 0.386).abs() < 0.01, "camera: {seen}");
    assert!((exact - 0.422).abs() < 0.01, "noise-free features: {exact}");
    assert!(exact < 0.5789);
}
