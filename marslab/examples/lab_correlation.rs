//! How far a location type reaches in the simulated Mars Lab: the spatial correlation of the
//! type between two points `r` apart, over many lab layouts, and the belief's Gaussian kernel
//! that fits it best (decision 0014).
//!
//! For `r` = 0.4 m to 6.4 m, `P(same)` is the chance that a point `r` from a random point (in a
//! random direction, both inside the lab) has the same type; `rho = (P(same) - P0) / (1 - P0)`
//! removes the agreement of two independent points, `P0`. For weak evidence the right weight
//! of a reading's message at distance `r` is `rho(r)`: the message to a cell whose type equals
//! the read one with chance `rho`, and is independent of it otherwise, is `1 + rho e` where
//! the read cell's is `1 + e`, and a tempered message `m^w` is `1 + w e`. The kernel's
//! `exp(-r^2 / (2 sigma^2))` is fitted to `rho` by least squares over `r` <= 6 m.
//!
//! `cargo run --release -p marslab --example lab_correlation -- [FIRST] [LAST] [POINTS]`
//! (lab seeds `FIRST..=LAST`, default 101 to 160, none of them a seed of `docs/studies`;
//! `POINTS` random points per lab, default 4000). `MISSION=FILE` reads the `[sim]` table (the
//! lab) and the `[mission]` table (its `cell_size_m`) of a mission file.

#![allow(clippy::print_stdout, clippy::unwrap_used, missing_docs)]
mod support;
use planning::PlanRng;
use rand::{Rng, SeedableRng};
use simrover::MarsLab;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let arg = |k: usize, default: u64| args.get(k).map_or(default, |s| s.parse().unwrap());
    let (first, last, points) = (arg(1, 101), arg(2, 160), arg(3, 4000));
    let (mission, sim) = support::mission_and_lab();
    let distances: Vec<f64> = (1..=16).map(|k| f64::from(k) * 0.4).collect();
    let mut same = vec![0usize; distances.len()];
    let mut pairs = vec![0usize; distances.len()];
    let mut types = [0usize; 3];
    let mut rng = PlanRng::seed_from_u64(first ^ (last << 32));
    for seed in first..=last {
        let lab = MarsLab::new(sim.clone(), seed).unwrap();
        let (w, h) = lab.arena_m();
        for _ in 0..points {
            let (x, y) = (rng.random_range(0.0..w), rng.random_range(0.0..h));
            let Some(a) = lab.location_at(x, y) else {
                continue;
            };
            types[a.index()] += 1;
            for (k, r) in distances.iter().enumerate() {
                let t: f64 = rng.random_range(0.0..std::f64::consts::TAU);
                let Some(b) = lab.location_at(x + r * t.cos(), y + r * t.sin()) else {
                    continue; // outside the lab
                };
                pairs[k] += 1;
                same[k] += usize::from(a == b);
            }
        }
    }
    let n: usize = types.iter().sum();
    let shares = types.map(|t| t as f64 / n as f64);
    let p0: f64 = shares.iter().map(|s| s * s).sum();
    println!(
        "labs {first} to {last}, {points} points each: type shares desert {:.3}, volcanic {:.3}, \
         riverbed {:.3}; two independent points agree with P0 {p0:.3}",
        shares[0], shares[1], shares[2]
    );
    let rho: Vec<f64> = same
        .iter()
        .zip(&pairs)
        .map(|(&s, &p)| (s as f64 / p as f64 - p0) / (1.0 - p0))
        .collect();
    let cell = mission.cell_size_m;
    let kernel = mission.kernel;
    let weight = |r: f64, sigma_m: f64| (-r * r / (2.0 * sigma_m * sigma_m)).exp();
    println!(
        "r (m)  P(same)  rho    the mission's kernel (sigma {:.2} cells, cut at {:.2})",
        kernel.sigma_cells, kernel.cutoff_cells
    );
    for (k, r) in distances.iter().enumerate() {
        let w = if r / cell <= kernel.cutoff_cells {
            weight(*r, kernel.sigma_cells * cell)
        } else {
            0.0
        };
        println!(
            "{r:5.1}  {:7.3}  {:5.3}  {w:5.3}",
            same[k] as f64 / pairs[k] as f64,
            rho[k]
        );
    }
    let error = |sigma_m: f64| -> f64 {
        distances
            .iter()
            .zip(&rho)
            .filter(|(r, _)| **r <= 6.0)
            .map(|(r, p)| (weight(*r, sigma_m) - p).powi(2))
            .sum()
    };
    let best = (20..=400)
        .map(|k| f64::from(k) * 0.01)
        .min_by(|a, b| error(*a).total_cmp(&error(*b)))
        .unwrap();
    println!(
        "least-squares sigma {best:.2} m = {:.2} cells of {cell} m (squared error {:.4}; the \
         mission's sigma {:.4})",
        best / cell,
        error(best),
        error(kernel.sigma_cells * cell)
    );
}
