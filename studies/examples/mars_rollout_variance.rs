//! Why 100 MCTS iterations hardly separate the first actions of the Mars study: for each action
//! feasible at the start, the mean and standard deviation of (a) its one-step information gain
//! and (b) the gain of a whole random rollout that starts with it, over many samples.
//!
//! `cargo run --release -p studies --example mars_rollout_variance -- [BUDGET] [SAMPLES]`

#![allow(clippy::unwrap_used, clippy::print_stdout, missing_docs)]

use knowledge::mars_network;
use planning::{InfoDomain, PlanRng};
use rand::{Rng, SeedableRng};
use studies::mars::{GridPose, MarsConfig, MarsDomain, MarsModel, MarsSetting};
use studies::stats::summary;

fn mean_sd(xs: &[f64]) -> (f64, f64) {
    let s = summary(xs);
    (s.mean, s.sd)
}

fn main() {
    let mut args = std::env::args().skip(1);
    let budget: u32 = args.next().and_then(|s| s.parse().ok()).unwrap_or(100);
    let samples: usize = args.next().and_then(|s| s.parse().ok()).unwrap_or(2000);
    let model = MarsModel::new(&mars_network().unwrap()).unwrap();
    let setting = MarsSetting::new(MarsConfig::default(), model).unwrap();
    let belief = setting.prior_belief();
    let domain = MarsDomain {
        setting: &setting,
        belief: &belief,
        pose: GridPose {
            x: 16,
            y: 16,
            heading: 0,
        },
        remaining: budget,
    };
    let mut sim = domain.new_sim();
    let mut rng = PlanRng::seed_from_u64(1);
    let (mut first, mut buf) = (Vec::new(), Vec::new());
    domain.reset(&mut sim);
    domain.feasible(&sim, &mut first);
    println!(
        "budget {budget}, {samples} samples per action, H_init {:.1} nats",
        domain.entropy()
    );
    println!(
        "{:<16} {:>18} {:>22}",
        "first action", "one-step gain", "random-rollout gain"
    );
    for &action in &first {
        let mut one = Vec::with_capacity(samples);
        let mut whole = Vec::with_capacity(samples);
        for _ in 0..samples {
            domain.reset(&mut sim);
            domain.step(&mut sim, action, &mut rng);
            one.push(domain.gain(&mut sim));
            loop {
                domain.feasible(&sim, &mut buf);
                if buf.is_empty() {
                    break;
                }
                let next = buf[rng.random_range(0..buf.len())];
                domain.step(&mut sim, next, &mut rng);
            }
            whole.push(domain.gain(&mut sim));
        }
        let (m1, s1) = mean_sd(&one);
        let (m2, s2) = mean_sd(&whole);
        let name = format!("{} {:?}", action.motion.name(), action.sensor);
        println!("{name:<16} {m1:>8.3} (sd {s1:.3}) {m2:>11.2} (sd {s2:.2})");
    }
}
