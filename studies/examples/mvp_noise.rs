//! How much of an MVP mission's information gain is luck: on the same maps, the same
//! deterministic planner (`imcts`) with two different sensor-noise seeds, and Greedy with two
//! different planner seeds, each pair compared like two planners in the study (paired over
//! maps). The paired standard deviation of a difference sets how large a lead a comparison of
//! `MAPS` maps can resolve (`docs/studies/mvp.md`).
//!
//! `cargo run --release -p studies --example mvp_noise -- [MAPS] [BUDGET] [SEED]`

#![allow(clippy::unwrap_used, clippy::print_stdout, missing_docs)]

use knowledge::mvp_network;
use planning::derive_seed;
use rayon::prelude::*;
use studies::mvp::{mvp_map, run_mvp_mission, MvpConfig, MvpPolicy, MvpPolicyKind, MvpSetting};
use studies::stats::summary;

fn mean_sd(xs: &[f64]) -> (f64, f64) {
    let s = summary(xs);
    (s.mean, s.sd)
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let maps: usize = args.get(1).map_or(60, |s| s.parse().unwrap());
    let budget: u32 = args.get(2).map_or(140, |s| s.parse().unwrap());
    let seed: u64 = args.get(3).map_or(21, |s| s.parse().unwrap());
    let setting = MvpSetting::new(MvpConfig::default(), mvp_network().unwrap()).unwrap();
    let run = |kind: MvpPolicyKind, map: usize, planner: u64, noise: u64| -> f64 {
        let world = mvp_map(&setting, seed, map);
        let belief = setting.prior_belief(None, None).unwrap();
        let mut policy = MvpPolicy::new(kind, &setting, derive_seed(planner, &[map as u64]));
        let noise = derive_seed(noise, &[map as u64]);
        run_mvp_mission(&setting, &world, belief, budget, &mut policy, noise)
            .unwrap()
            .info_gain
    };
    let rows: Vec<[f64; 4]> = (0..maps)
        .into_par_iter()
        .map(|m| {
            [
                run(MvpPolicyKind::Imcts, m, 1, 1),
                run(MvpPolicyKind::Imcts, m, 1, 2),
                run(MvpPolicyKind::Greedy, m, 1, 1),
                run(MvpPolicyKind::Greedy, m, 2, 1),
            ]
        })
        .collect();
    let diff = |i: usize, j: usize| -> (f64, f64) {
        mean_sd(&rows.iter().map(|r| r[i] - r[j]).collect::<Vec<_>>())
    };
    println!("{maps} maps, budget {budget}, seed {seed}: information gain on W, nats");
    for (name, i) in [
        ("imcts, noise seed 1", 0),
        ("imcts, noise seed 2", 1),
        ("greedy, planner seed 1", 2),
        ("greedy, planner seed 2", 3),
    ] {
        let (m, sd) = mean_sd(&rows.iter().map(|r| r[i]).collect::<Vec<_>>());
        println!("  {name:<24} mean {m:6.2}  sd {sd:5.2}");
    }
    for (name, (i, j)) in [
        ("imcts, noise 1 - noise 2", (0, 1)),
        ("greedy, seed 1 - seed 2", (2, 3)),
        ("imcts - greedy", (0, 2)),
    ] {
        let (m, sd) = diff(i, j);
        println!("  {name:<24} paired mean {m:6.2}  sd {sd:5.2}");
    }
}
