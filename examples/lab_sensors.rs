//! What the simulated Mars Lab's sensors tell about its location types, read through the
//! rover's perception: UV level against the true powder level and location type under the
//! footprint centre, over random free poses, and the blue-to-red thresholds that would misread
//! the fewest of them (for `[mission.perception] uv_thresholds`).
//!
//! `cargo run --release --example lab_sensors -- [SEED] [POSES] [SIM.toml]` (the lab's keys of
//! `simrover::SimConfig`; the embedded lab by default)

#![allow(
    clippy::print_stdout,
    clippy::unwrap_used,
    clippy::expect_used,
    missing_docs
)]

use perception::{uv_level, PerceptionConfig};
use rand::SeedableRng;
use simrover::{MarsLab, SimConfig};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let seed: u64 = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(1);
    let poses: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(300);
    let config: SimConfig = args.get(3).map_or_else(SimConfig::default, |path| {
        toml::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
    });
    let centre = config.camera.centre_x_m;
    let lab = MarsLab::new(config, seed).unwrap();
    let thresholds = PerceptionConfig::default().uv_thresholds;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut by_powder = [[0usize; 3]; 3];
    let mut by_location = [[0usize; 3]; 3];
    let mut ratios: [Vec<f64>; 3] = [Vec::new(), Vec::new(), Vec::new()];
    for _ in 0..poses {
        let pose = lab.sample_free_pose(&mut rng, 0.3).unwrap();
        let (frame, _) = lab.render_view(pose, true).unwrap();
        let reading = uv_level(&frame, &thresholds).unwrap();
        let level = reading.level.index();
        let (x, y) = (
            pose.x_m + centre * pose.theta_rad.cos(),
            pose.y_m + centre * pose.theta_rad.sin(),
        );
        let (Some(l), Some(p)) = (lab.location_at(x, y), lab.powder_at(x, y)) else {
            continue;
        };
        by_powder[p.level.index()][level] += 1;
        ratios[p.level.index()].push(reading.blue_to_red);
        by_location[l.index()][level] += 1;
    }
    println!("UV level read (low, medium, high) by true powder level:");
    for (b, row) in by_powder.iter().enumerate() {
        println!("  B={b}: {row:?}");
    }
    println!("blue-to-red ratio by true powder level (min, 10%, median, 90%, max):");
    for (b, r) in ratios.iter_mut().enumerate() {
        r.sort_by(f64::total_cmp);
        if r.is_empty() {
            continue;
        }
        let q = |f: f64| r[((r.len() - 1) as f64 * f).round() as usize];
        println!(
            "  B={b}: {:.3} {:.3} {:.3} {:.3} {:.3}",
            q(0.0),
            q(0.1),
            q(0.5),
            q(0.9),
            q(1.0)
        );
    }
    // The threshold between adjacent levels that misreads the fewest readings of the two.
    for k in 0..2 {
        let candidates: Vec<f64> = ratios[k].iter().chain(&ratios[k + 1]).copied().collect();
        let errors = |t: f64| {
            ratios[k].iter().filter(|r| **r >= t).count()
                + ratios[k + 1].iter().filter(|r| **r < t).count()
        };
        if let Some(best) = candidates
            .iter()
            .copied()
            .min_by_key(|t| (errors(*t), (t * 1e6) as i64))
        {
            println!(
                "  threshold {}/{}: {best:.3} ({} of {} misread)",
                k,
                k + 1,
                errors(best),
                ratios[k].len() + ratios[k + 1].len()
            );
        }
    }
    println!("UV level read by true location type (desert, volcanic, riverbed):");
    for (l, row) in by_location.iter().enumerate() {
        println!("  L={l}: {row:?}");
    }
}
