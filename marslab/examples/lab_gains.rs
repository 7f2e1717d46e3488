//! What each sensor of the simulated Mars Lab gains in a mission, against what the planner
//! expected: per action of `TRIALS` missions on each lab of `LABS` (the trials of `experiment
//! marslab`), the planner's uncalibrated estimate of the chosen action, the gain the mission
//! model expects for it (100 sampled observations), the entropy the belief really lost, and the
//! change of its recognition score. A camera model that matches perception makes the second and
//! third agree (`docs/decisions/0012-the-camera-in-the-lab.md`). `MISSION=FILE` reads the
//! `[mission]` and `[sim]` tables of a mission file.
//!
//! `cargo run --release -p marslab --example lab_gains -- [LABS] [TRIALS] [POLICY]`
//! (`LABS` comma-separated, default `1,2,3,4`; 10 trials; `imcts`)

#![allow(clippy::print_stdout, clippy::unwrap_used, missing_docs)]
mod support;
use autonomy::mission::run_mission_observed;
use marslab::{trial_seed, LabMission};
use planning::{derive_seed, GainModel, InfoDomain, PlanRng};
use rand::SeedableRng;
use studies::mars::{MarsDomain, MarsPolicy, PolicyKind, Sensor};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let labs: Vec<u64> = args.get(1).map_or(vec![1, 2, 3, 4], |s| {
        s.split(',').map(|x| x.parse().unwrap()).collect()
    });
    let trials: usize = args.get(2).map_or(10, |s| s.parse().unwrap());
    let policy = args.get(3).map_or("imcts", |s| s.as_str());
    let kind = PolicyKind::parse(policy).unwrap();
    let (mission, sim) = support::mission_and_lab();
    // per sensor: sum estimate, sum model-expected, sum realised, n
    let mut acc = [[0.0f64; 5]; 2];
    for &lab_seed in &labs {
        for t in 0..trials {
            let ts = trial_seed(lab_seed, t);
            let LabMission {
                mut lab,
                setup,
                truth,
                ..
            } = LabMission::prepare(&mission, &sim, lab_seed, ts).unwrap();
            let mut planner = MarsPolicy::new(kind, &setup.setting, derive_seed(ts, &[22]));
            let mut prev = setup.setting.prior_belief();
            let mut rng = PlanRng::seed_from_u64(7);
            let setting = &setup.setting;
            let _log =
                run_mission_observed(&mut lab, &setup, &mut planner, &mut |_, rec, belief| {
                    let cost = setting.cost(rec.action);
                    let domain = MarsDomain {
                        setting,
                        belief: &prev,
                        pose: rec.from,
                        remaining: rec.remaining + cost,
                    };
                    let mut sketch = domain.new_sketch();
                    domain.reset_sketch(&mut sketch);
                    let est = domain.estimate(&sketch, rec.action).value;
                    let mut sim = domain.new_sim();
                    let n = 100;
                    let mut tot = 0.0;
                    for _ in 0..n {
                        domain.reset(&mut sim);
                        domain.step(&mut sim, rec.action, &mut rng);
                        tot += domain.gain(&mut sim);
                    }
                    let real = prev.total_entropy() - belief.total_entropy();
                    let k = usize::from(rec.action.sensor == Sensor::Uv);
                    acc[k][0] += est;
                    acc[k][1] += tot / n as f64;
                    acc[k][2] += real;
                    acc[k][3] += 1.0;
                    acc[k][4] += belief.recognition_of(truth.iter().copied())
                        - prev.recognition_of(truth.iter().copied());
                    prev = belief.clone();
                });
        }
    }
    for (k, name) in ["camera", "uv"].iter().enumerate() {
        let a = acc[k];
        println!("{name}: {} actions; mean estimate {:.3}, model-expected gain {:.3}, entropy lost {:.3} nats; recognition {:+.5}", a[3], a[0] / a[3], a[1] / a[3], a[2] / a[3], a[4] / a[3]);
    }
}
