//! How much one image of the simulated Mars Lab tells about the location type, through the
//! mission's perception and camera model: images at `FRAMES` random safe lattice poses of each
//! lab of `LABS`; every whole rock's message about its cell's type (the belief's update from a
//! fresh prior) and the sum over the image's rocks, scored against the true type by the mean
//! log score gained over a uniform belief, with the messages scaled by `tau` (1 is the model as
//! it is; a best `tau` below 1 would mean over-confident rock evidence).
//!
//! `cargo run --release -p marslab --example lab_rock_evidence -- [LABS] [FRAMES]`
//! (`LABS` comma-separated, default `1,2,3`; 200 frames). `MISSION=FILE` reads the `[mission]`
//! and `[sim]` tables of a mission file. It also prints the true level shares of every rock of
//! the labs per location type, to set beside what the network expects.

#![allow(clippy::print_stdout, clippy::unwrap_used, missing_docs)]
mod support;
use autonomy::mission::{perceive_frame, RockRegistry};
use marslab::{trial_seed, LabMission};
use planning::PlanRng;
use rand::SeedableRng;
use studies::mars::{MarsObservation, Sensor};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let labs: Vec<u64> = args.get(1).map_or(vec![1, 2, 3], |s| {
        s.split(',').map(|x| x.parse().unwrap()).collect()
    });
    let frames: usize = args.get(2).map_or(200, |s| s.parse().unwrap());
    let (mission, sim) = support::mission_and_lab();
    // (rock message relative to prior, true type)
    let mut samples: Vec<([f64; 3], usize)> = Vec::new();
    let mut frame_msgs: Vec<([f64; 3], usize)> = Vec::new();
    // observed level counts per true type, feature and level
    let mut levels = [[[0usize; 3]; 3]; 3];
    // true level counts of every rock of the labs, per type, feature and level
    let mut true_levels = [[[0usize; 3]; 3]; 3];
    for &lab_seed in &labs {
        let LabMission {
            lab, setup, truth, ..
        } = LabMission::prepare(&mission, &sim, lab_seed, trial_seed(lab_seed, 0)).unwrap();
        for rock in lab.rocks() {
            for (k, level) in rock.levels.as_array().iter().enumerate() {
                true_levels[rock.location.index()][k][level.index()] += 1;
            }
        }
        let mut rng = PlanRng::seed_from_u64(lab_seed);
        let mut n = 0;
        while n < frames {
            let Some(pose) = lab.sample_free_pose(&mut rng, setup.safety.clearance_m) else {
                continue;
            };
            let Some(lattice) = setup.nearest_safe_pose(pose) else {
                continue;
            };
            let world = setup.world_pose(lattice);
            let Ok((frame, _)) = lab.render_view(world, false) else {
                continue;
            };
            let mut registry = RockRegistry::new();
            let Ok(p) = perceive_frame(
                &setup,
                &mut registry,
                Sensor::Camera,
                &frame,
                world,
                lattice,
            ) else {
                continue;
            };
            n += 1;
            let Some(MarsObservation::Camera { pose, rocks }) = p.observation else {
                continue;
            };
            let mut fm = [0.0; 3];
            let mut ft = None;
            for r in &rocks {
                let cell = r.cell.index();
                let Some(t) = truth[cell] else { continue };
                for (k, z) in r.z.iter().take(3).enumerate() {
                    levels[t][k][usize::from(*z)] += 1;
                }
                let mut b = setup.setting.prior_belief();
                let before = *b.probabilities(cell);
                b.update(
                    &MarsObservation::Camera {
                        pose,
                        rocks: vec![*r],
                    },
                    &setup.setting.model,
                    &setup.setting.footprints,
                );
                let after = *b.probabilities(cell);
                let m = [0, 1, 2].map(|l| (after[l] / before[l]).ln());
                samples.push((m, t));
                for l in 0..3 {
                    fm[l] += m[l];
                }
                ft = Some(t);
            }
            if let Some(t) = ft {
                frame_msgs.push((fm, t));
            }
        }
    }
    let score = |data: &[([f64; 3], usize)], tau: f64| -> (f64, f64) {
        let mut ls = 0.0;
        let mut acc = 0.0;
        for (m, t) in data {
            let z: Vec<f64> = m.iter().map(|x| (tau * x).exp()).collect();
            let s: f64 = z.iter().sum();
            ls += (z[*t] / s).ln() - (1.0f64 / 3.0).ln();
            acc += z[*t] / s;
        }
        (ls / data.len() as f64, acc / data.len() as f64)
    };
    println!("rocks {}, frames {}", samples.len(), frame_msgs.len());
    for tau in [0.0, 0.25, 0.5, 0.75, 1.0, 1.5] {
        let (a, b) = score(&samples, tau);
        let (c, d) = score(&frame_msgs, tau);
        println!("tau {tau}: per rock log-score {a:.4} P(true) {b:.4} | per frame log-score {c:.4} P(true) {d:.4}");
    }
    // confusion: argmax of rock message vs truth
    let mut conf = [[0usize; 3]; 3];
    for (m, t) in &samples {
        let k = (0..3).max_by(|&a, &b| m[a].total_cmp(&m[b])).unwrap();
        conf[*t][k] += 1;
    }
    println!("rock argmax by true type: {conf:?}");
    println!(
        "observed levels (circularity, size, colour; low/medium/high) by true type: {levels:?}"
    );
    for (t, counts) in true_levels.iter().enumerate() {
        let n: usize = counts[0].iter().sum();
        let share = |k: usize| counts[k].map(|c| format!("{:.3}", c as f64 / n.max(1) as f64));
        println!(
            "true levels of the labs' {n} rocks of type {t} (circularity, size, colour; low/medium/high): {:?} {:?} {:?}",
            share(0),
            share(1),
            share(2)
        );
    }
    for t in 0..3 {
        let of_type: Vec<_> = frame_msgs
            .iter()
            .filter(|(_, x)| *x == t)
            .copied()
            .collect();
        let (ls, p) = score(&of_type, 1.0);
        println!(
            "true type {t}: {} frames, per frame log-score {ls:.4}, P(true) {p:.4}",
            of_type.len()
        );
    }
}
