#![allow(clippy::unwrap_used, clippy::print_stdout, missing_docs)]
use autonomy::knowledge::mars_network;
use autonomy::mars::*;
use autonomy::plan::{InfoDomain, PlanRng};
use rand::{Rng, SeedableRng};
fn main() {
    let net = mars_network().unwrap();
    let model = MarsModel::new(&net).unwrap();
    let setting = MarsSetting::new(MarsConfig::default(), model).unwrap();
    let belief = setting.prior_belief();
    let pose = GridPose { x: 16, y: 16, heading: 0 };
    let budget: u32 = std::env::args().nth(1).map(|s| s.parse().unwrap()).unwrap_or(100);
    let d = MarsDomain { setting: &setting, belief: &belief, pose, remaining: budget };
    let mut sim = d.new_sim();
    let mut rng = PlanRng::seed_from_u64(1);
    let mut acts = vec![];
    d.reset(&mut sim);
    d.feasible(&sim, &mut acts);
    let mut buf = vec![];
    for &a in &acts {
        // one-step gain
        let n = 2000;
        let (mut g1, mut g1s) = (0.0, 0.0);
        for _ in 0..n { d.reset(&mut sim); d.step(&mut sim, a, &mut rng); let g = d.gain(&mut sim); g1 += g; g1s += g*g; }
        // rollout reward
        let (mut r, mut rs) = (0.0, 0.0);
        for _ in 0..n {
            d.reset(&mut sim); d.step(&mut sim, a, &mut rng);
            loop { d.feasible(&sim, &mut buf); if buf.is_empty() { break; } let b = buf[rng.random_range(0..buf.len())]; d.step(&mut sim, b, &mut rng); }
            let g = d.gain(&mut sim); r += g; rs += g*g;
        }
        let m1 = g1 / n as f64; let m = r / n as f64;
        println!("{:>8} {:?}: one-step {m1:.3} (sd {:.3})  rollout {m:.2} (sd {:.2})", a.motion.name(), a.sensor, (g1s/n as f64 - m1*m1).sqrt(), (rs/n as f64 - m*m).sqrt());
    }
    println!("H_init {}", d.entropy());
}
