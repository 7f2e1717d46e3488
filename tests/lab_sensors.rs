//! The simulated lab's UV frames, read through the rover's perception, tell the true powder
//! level: the regression test of the UV thresholds (`docs/decisions/0009-mars-lab-scales.md`).

#![allow(clippy::unwrap_used, clippy::expect_used)]

use perception::{uv_level, PerceptionConfig};
use rand::SeedableRng;
use simrover::{MarsLab, SimConfig};

#[test]
fn uv_frames_read_the_true_powder_level_most_of_the_time_at_every_level() {
    let config = SimConfig::default();
    let centre = config.camera.centre_x_m;
    let lab = MarsLab::new(config, 3).unwrap();
    let thresholds = PerceptionConfig::default().uv_thresholds;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
    let mut counts = [[0usize; 3]; 3];
    for _ in 0..90 {
        let pose = lab.sample_free_pose(&mut rng, 0.3).unwrap();
        let (frame, _) = lab.render_view(pose, true).unwrap();
        let level = uv_level(&frame, &thresholds).unwrap().level.index();
        let (x, y) = (
            pose.x_m + centre * pose.theta_rad.cos(),
            pose.y_m + centre * pose.theta_rad.sin(),
        );
        if let Some(p) = lab.powder_at(x, y) {
            counts[p.level.index()][level] += 1;
        }
    }
    for (b, row) in counts.iter().enumerate() {
        let n: usize = row.iter().sum();
        assert!(n >= 10, "too few frames of powder level {b}: {counts:?}");
        assert!(
            row[b] as f64 >= 0.7 * n as f64,
            "powder level {b} read right in {} of {n} frames: {counts:?}",
            row[b]
        );
    }
}
