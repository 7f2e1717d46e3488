//! Where an MVP mission's information gain sits, for Greedy and iMCTS on the same maps: in the
//! cells the spectrometer read, in the cells the camera's kernel reached from the path (two cells
//! by default), and in the cells nothing observed, whose `W` moves only with the average of the
//! learned `P(W | T)` rows. With the rows' sharpness (their diagonal entries, best first) and how
//! the readings fall on the map's true terrain classes, per map if asked.
//!
//! Each map's sensor noise and planner seeds are derived from the seed and the map alone, so the
//! two planners face the same noise stream (not the study's seeds: `experiment mvp` derives its
//! own).
//!
//! `cargo run --release -p studies --example mvp_anatomy -- [MAPS] [BUDGET] [SEED] [--per-map]`

#![allow(clippy::unwrap_used, clippy::print_stdout, missing_docs)]

use knowledge::mvp_network;
use planning::derive_seed;
use rayon::prelude::*;
use studies::mvp::{mvp_map, run_mvp_mission, MvpConfig, MvpPolicy, MvpPolicyKind, MvpSetting};
use studies::stats::summary;

/// One mission, taken apart.
#[derive(Debug, Clone, Default)]
struct Anatomy {
    gain: f64,
    /// Gain in the cells the spectrometer read.
    read: f64,
    /// Gain in the other cells the camera's kernel reaches from the path.
    covered: f64,
    /// Gain in the cells beyond.
    unseen: f64,
    /// Spectrometer readings per true terrain class of the read cell.
    readings: [u32; 3],
    /// Distinct cells stood on, per true terrain class.
    visited: [u32; 3],
    /// The learned rows' diagonal entries `E[theta](w = t | t)`, largest first.
    diagonal: [f64; 3],
}

fn anatomy(
    setting: &MvpSetting,
    kind: MvpPolicyKind,
    seed: u64,
    map: usize,
    budget: u32,
) -> Anatomy {
    let world = mvp_map(setting, seed, map);
    let belief = setting.prior_belief(None, None).unwrap();
    let mut policy = MvpPolicy::new(kind, setting, derive_seed(seed, &[map as u64, 1]));
    let noise = derive_seed(seed, &[map as u64, 2]);
    let out = run_mvp_mission(setting, &world, belief, budget, &mut policy, noise).unwrap();
    let g = setting.config.grid_cells as i32;
    let cells = (g * g) as usize;
    let mut a = Anatomy {
        gain: out.info_gain,
        ..Anatomy::default()
    };
    let (mut read, mut near, mut stood) =
        (vec![false; cells], vec![false; cells], vec![false; cells]);
    // A spectrometer reading leaves the rover where it was: the path repeats the cell.
    for step in out.path.windows(2) {
        if step[0] == step[1] {
            a.readings[usize::from(world.terrain()[step[1]])] += 1;
            read[step[1]] = true;
        }
    }
    for &c in &out.path {
        if !stood[c] {
            stood[c] = true;
            a.visited[usize::from(world.terrain()[c])] += 1;
        }
        let (cx, cy) = (c as i32 % g, c as i32 / g);
        for &(dx, dy, _) in setting.kernel.offsets() {
            let (x, y) = (cx + dx, cy + dy);
            if (0..g).contains(&x) && (0..g).contains(&y) {
                near[(y * g + x) as usize] = true;
            }
        }
    }
    // Every cell starts at ln 3 nats (uniform terrain prior, uniform rows).
    let h0 = 3f64.ln();
    for n in 0..cells {
        let gain = h0 - out.belief.water_entropy(n);
        if read[n] {
            a.read += gain;
        } else if near[n] {
            a.covered += gain;
        } else {
            a.unseen += gain;
        }
    }
    let theta = out.belief.theta();
    a.diagonal = [theta[0], theta[4], theta[8]];
    a.diagonal.sort_by(|x, y| y.total_cmp(x));
    a
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let per_map = args.iter().any(|a| a == "--per-map");
    let numbers: Vec<&String> = args
        .iter()
        .skip(1)
        .filter(|a| !a.starts_with("--"))
        .collect();
    let maps: usize = numbers.first().map_or(100, |s| s.parse().unwrap());
    let budget: u32 = numbers.get(1).map_or(140, |s| s.parse().unwrap());
    let seed: u64 = numbers.get(2).map_or(11, |s| s.parse().unwrap());
    let setting = MvpSetting::new(MvpConfig::default(), mvp_network().unwrap()).unwrap();
    let kinds = [MvpPolicyKind::Greedy, MvpPolicyKind::Imcts];
    let runs: Vec<[Anatomy; 2]> = (0..maps)
        .into_par_iter()
        .map(|m| kinds.map(|k| anatomy(&setting, k, seed, m, budget)))
        .collect();
    let stat = |f: &dyn Fn(&[Anatomy; 2]) -> f64| {
        let s = summary(&runs.iter().map(f).collect::<Vec<_>>());
        format!("{:6.2} ({:5.2})", s.mean, s.sd)
    };
    println!("{maps} maps, budget {budget}, seed {seed}: mean (sd) over maps, nats");
    println!("| | gain | read cells | covered cells | unseen cells | readings | cells stood on | rows' diagonals |");
    println!("|---|---|---|---|---|---|---|---|");
    for (i, k) in kinds.iter().enumerate() {
        let diag =
            |j: usize| summary(&runs.iter().map(|r| r[i].diagonal[j]).collect::<Vec<_>>()).mean;
        println!(
            "| {} | {} | {} | {} | {} | {} | {} | {:.2} / {:.2} / {:.2} |",
            k.name(),
            stat(&|r| r[i].gain),
            stat(&|r| r[i].read),
            stat(&|r| r[i].covered),
            stat(&|r| r[i].unseen),
            stat(&|r| f64::from(r[i].readings.iter().sum::<u32>())),
            stat(&|r| f64::from(r[i].visited.iter().sum::<u32>())),
            diag(0),
            diag(1),
            diag(2),
        );
    }
    println!(
        "| imcts - greedy | {} | {} | {} | {} | | | |",
        stat(&|r| r[1].gain - r[0].gain),
        stat(&|r| r[1].read - r[0].read),
        stat(&|r| r[1].covered - r[0].covered),
        stat(&|r| r[1].unseen - r[0].unseen),
    );
    if per_map {
        println!("\nmap: planner gain = read + covered + unseen, readings and cells stood on per true class, rows' diagonals");
        for (m, r) in runs.iter().enumerate() {
            for (k, a) in kinds.iter().zip(r) {
                println!(
                    "{m:3} {:<6} {:5.1} = {:4.1} + {:4.1} + {:4.1}  readings {:?} stood {:?} rows {:.2?}",
                    k.name(), a.gain, a.read, a.covered, a.unseen, a.readings, a.visited, a.diagonal
                );
            }
        }
    }
}
