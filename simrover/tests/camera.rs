//! The rendered arm camera: geometry against ground truth, shadows, lighting, noise, and the UV
//! lamp's blue glow in proportion to the powder.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::needless_range_loop)]

use hal::{ArmCamera, Clock, Frame, Pose2, UvLamp};
use simrover::{Level, LevelThresholds, MarsLab, SimConfig, OBSTACLE_LABEL};

fn lab(seed: u64) -> MarsLab {
    MarsLab::new(SimConfig::default(), seed).unwrap()
}

/// The rover pose whose footprint centre (0.5 m ahead) is at `(x, y)`, facing +x.
fn pose_over(x: f64, y: f64) -> Pose2 {
    Pose2::new(x - 0.5, y, 0.0)
}

fn blue_to_red(frame: &Frame) -> f64 {
    let (mut r, mut b) = (0.0, 0.0);
    for px in frame.data.chunks_exact(3) {
        r += f64::from(px[0]);
        b += f64::from(px[2]);
    }
    b / r
}

#[test]
fn the_camera_model_is_a_40_by_30_cm_patch_half_a_metre_ahead() {
    let lab = lab(1);
    let cam = lab.model();
    assert_eq!((cam.width, cam.height), (800, 600));
    let (along_x, along_y) = cam.footprint_m();
    assert!((along_x - 0.30).abs() < 1e-12 && (along_y - 0.40).abs() < 1e-12);
    assert_eq!((cam.centre_x_m, cam.centre_y_m), (0.5, 0.0));
}

#[test]
fn rock_masks_match_the_rocks_area_and_position() {
    let lab = lab(2);
    let mut checked = 0;
    for k in 0..40 {
        let pose = pose_over(2.0 + 0.4 * f64::from(k), 1.0 + 0.12 * f64::from(k % 40));
        let (frame, truth) = lab.render_view(pose, false).unwrap();
        assert_eq!(frame.data.len(), 800 * 600 * 3);
        assert_eq!(truth.labels.len(), 800 * 600);
        let cam = lab.model();
        for seen in truth.rocks.iter().filter(|r| r.whole) {
            let rock = lab.rock(seen.id).unwrap();
            let expected_px = rock.features.area_m2 / (0.0005 * 0.0005);
            let ratio = seen.pixels as f64 / expected_px;
            // Pixel-centre sampling of a polygon of 500 to 8000 pixels.
            assert!((ratio - 1.0).abs() < 0.04, "rock {:?}: {ratio}", seen.id);
            let (u, v) = cam.world_to_pixel(pose, rock.centre_m.0, rock.centre_m.1);
            assert_eq!(truth.rock_at(u as u32, v as u32), Some(seen.id));
            checked += 1;
        }
        let mask_pixels = truth.rock_mask().iter().filter(|&&m| m).count();
        assert_eq!(
            mask_pixels,
            truth.rocks.iter().map(|r| r.pixels).sum::<usize>()
        );
    }
    assert!(checked > 40, "{checked}");
}

#[test]
fn rocks_cast_shadows_away_from_the_light_and_look_like_the_ground() {
    let lab = lab(3);
    let config = SimConfig::default();
    let az = config.lighting.azimuth_deg.to_radians();
    let (mut along, mut n, mut rock_vs_ground) = (0.0, 0, Vec::new());
    for k in 0..30 {
        let pose = pose_over(1.5 + 0.55 * f64::from(k), 2.0 + 0.1 * f64::from(k));
        let (frame, truth) = lab.render_view(pose, false).unwrap();
        let cam = lab.model();
        let luma = |i: usize| {
            let p = &frame.data[i * 3..i * 3 + 3];
            0.299 * f64::from(p[0]) + 0.587 * f64::from(p[1]) + 0.114 * f64::from(p[2])
        };
        let (mut ground, mut ng) = (0.0, 0);
        for (i, &l) in truth.labels.iter().enumerate() {
            if l == 0 && !truth.shadow[i] {
                ground += luma(i);
                ng += 1;
            }
        }
        let ground = ground / f64::from(ng.max(1));
        for seen in truth.rocks.iter().filter(|r| r.whole) {
            let rock = lab.rock(seen.id).unwrap();
            // Shadow pixels next to this rock: their mean offset from the rock's centre.
            let (cu, cv) = cam.world_to_pixel(pose, rock.centre_m.0, rock.centre_m.1);
            let r_px = rock.radius_m / 0.0005 * 1.6;
            let (mut sx, mut sy, mut ns) = (0.0, 0.0, 0);
            let (mut rl, mut nr) = (0.0, 0);
            for v in (cv - r_px).max(0.0) as u32..(cv + r_px).min(599.0) as u32 {
                for u in (cu - r_px).max(0.0) as u32..(cu + r_px).min(799.0) as u32 {
                    let i = v as usize * 800 + u as usize;
                    if truth.shadow[i] {
                        let (x, y) =
                            cam.pixel_to_world(pose, f64::from(u) + 0.5, f64::from(v) + 0.5);
                        sx += x - rock.centre_m.0;
                        sy += y - rock.centre_m.1;
                        ns += 1;
                    }
                    if truth.labels[i] == seen.id.0 + 1 {
                        rl += luma(i);
                        nr += 1;
                    }
                }
            }
            if ns > 20 {
                let (sx, sy) = (sx / f64::from(ns), sy / f64::from(ns));
                // Component along the direction the light shines (away from the light).
                along += -(sx * az.cos() + sy * az.sin()) / sx.hypot(sy);
                n += 1;
            }
            rock_vs_ground.push((rl / f64::from(nr.max(1))) / ground);
        }
    }
    assert!(n > 20, "{n}");
    // Mean cosine between the shadow's offset and the light's direction of travel.
    assert!(along / f64::from(n) > 0.9, "{}", along / f64::from(n));
    // Rocks are about as bright as the ground: close colour, hard segmentation.
    let mean: f64 = rock_vs_ground.iter().sum::<f64>() / rock_vs_ground.len() as f64;
    assert!(mean > 0.75 && mean < 1.25, "{mean}");
    assert!(rock_vs_ground.iter().all(|&r| r > 0.35 && r < 1.8));
}

#[test]
fn frames_vary_in_lighting_and_noise_but_not_in_content() {
    let mut lab = lab(4);
    let a = lab.capture().unwrap();
    let b = lab.capture().unwrap();
    assert_ne!(a.data, b.data);
    let truth = lab.last_frame_truth().unwrap().clone();
    let mean = |f: &Frame| f.data.iter().map(|&v| f64::from(v)).sum::<f64>() / f.data.len() as f64;
    // Exposure varies within +-10 % (and the gradient, vignetting and noise add a little).
    let (ma, mb) = (mean(&a), mean(&b));
    assert!((ma / mb - 1.0).abs() < 0.25, "{ma} {mb}");
    // Noise: neighbouring bare-ground pixels of one frame differ by about sqrt(2) * 3 DN plus
    // texture.
    let (mut d2, mut n) = (0.0, 0);
    for i in (0..800 * 600 - 1).step_by(7) {
        if truth.labels[i] == 0 && truth.labels[i + 1] == 0 && (i + 1) % 800 != 0 {
            let d = f64::from(b.data[i * 3 + 1]) - f64::from(b.data[(i + 1) * 3 + 1]);
            d2 += d * d;
            n += 1;
        }
    }
    let rms = (d2 / f64::from(n)).sqrt();
    assert!(rms > 3.0 && rms < 25.0, "{rms}");
    // The same view renders the same way.
    let pose = lab.true_pose();
    assert_eq!(
        lab.render_view(pose, false).unwrap().0.data,
        lab.render_view(pose, false).unwrap().0.data
    );
}

#[test]
fn uv_light_makes_powder_glow_blue_in_proportion_to_its_level() {
    let lab = lab(5);
    let patch = SimConfig::default().powder.patch_m;
    let mut ratios: [Vec<f64>; 3] = [Vec::new(), Vec::new(), Vec::new()];
    let mut visible_ratios = Vec::new();
    for col in 1..39 {
        for row in 1..13 {
            let (x, y) = (
                (f64::from(col) + 0.5) * patch,
                (f64::from(row) + 0.5) * patch,
            );
            if ratios.iter().all(|r| r.len() >= 30) {
                break;
            }
            let (frame, truth) = lab.render_view(pose_over(x, y), true).unwrap();
            if truth.labels.contains(&OBSTACLE_LABEL) {
                continue;
            }
            // Footprints over a single level only, up to 30 of each.
            let levels = truth.powder_pixels.iter().filter(|&&c| c > 0).count();
            let level = truth.dominant_powder_level().unwrap();
            if levels != 1 || ratios[level.index()].len() >= 30 {
                continue;
            }
            ratios[level.index()].push(blue_to_red(&frame));
            if visible_ratios.len() < 10 {
                visible_ratios.push(blue_to_red(
                    &lab.render_view(pose_over(x, y), false).unwrap().0,
                ));
            }
        }
    }
    let stats: Vec<(f64, f64, f64)> = ratios
        .iter()
        .map(|r| {
            let mean = r.iter().sum::<f64>() / r.len() as f64;
            let lo = r.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = r.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            (lo, mean, hi)
        })
        .collect();
    eprintln!("blue-to-red ratio (min, mean, max) by powder level: {stats:?}");
    for level in Level::ALL {
        assert!(
            ratios[level.index()].len() >= 10,
            "{level:?}: {:?}",
            ratios[level.index()].len()
        );
    }
    // The levels separate: thresholds halfway between the means classify nearly every frame.
    let thresholds = LevelThresholds::new(
        (stats[0].1 + stats[1].1) / 2.0,
        (stats[1].1 + stats[2].1) / 2.0,
    );
    let (mut right, mut total) = (0, 0);
    for level in Level::ALL {
        for &r in &ratios[level.index()] {
            right += usize::from(thresholds.level(r) == level);
            total += 1;
        }
    }
    let accuracy = right as f64 / total as f64;
    eprintln!("thresholds {thresholds:?}: {right} of {total} frames classified right");
    assert!(
        stats[0].1 + 0.2 < stats[1].1 && stats[1].1 + 0.2 < stats[2].1,
        "{stats:?}"
    );
    assert!(accuracy > 0.97, "{accuracy}");
    // Without the lamp, the ground is warm: blue well under red.
    assert!(
        visible_ratios.iter().all(|&r| r < 0.85),
        "{visible_ratios:?}"
    );
}

#[test]
fn capture_follows_the_lamp_and_records_its_ground_truth() {
    let mut lab = lab(6);
    lab.set_uv(true).unwrap();
    let lit = lab.capture().unwrap();
    let truth = lab.last_frame_truth().unwrap().clone();
    assert!(truth.uv_on);
    assert_eq!(truth.pose, lab.true_pose());
    assert_eq!(truth.stamp_s, lit.stamp_s);
    lab.set_uv(false).unwrap();
    let dark = lab.capture().unwrap();
    assert!(!lab.last_frame_truth().unwrap().uv_on);
    assert!(blue_to_red(&lit) > blue_to_red(&dark) + 0.3);
    let f = truth.location_fractions();
    assert!((f.iter().sum::<f64>() - 1.0).abs() < 1e-9);
    let mask = truth.mask_image();
    assert_eq!(mask.dimensions(), (800, 600));
}

/// A frame taken on the simulation's thread and rendered on a twin of the lab (as the ROS 2
/// bridge does) shows what `capture` shows, from the same place and time, in other noise.
#[test]
fn a_frame_rendered_on_a_twin_of_the_lab_matches_the_captured_one() {
    let mut sim = lab(3);
    let twin = lab(3);
    sim.wait(0.5).unwrap();
    let pending = sim.begin_capture().unwrap();
    assert_eq!(pending.stamp_s(), sim.now_s());
    let (frame, truth) = twin.render_pending(pending.clone()).unwrap();
    let captured = sim.capture().unwrap();
    assert_eq!(sim.stats().frames, 2);
    assert_eq!(frame.stamp_s, captured.stamp_s);
    assert_eq!(
        (frame.width, frame.height),
        (captured.width, captured.height)
    );
    let captured_truth = sim.last_frame_truth().unwrap();
    assert_eq!(truth.pose, captured_truth.pose);
    assert_eq!(truth.labels, captured_truth.labels);
    // Only the lighting and sensor noise differ: the pixels correlate like those of two captures
    // from the same place (0.93 to 0.98 for seed 3), and far better than with a frame from 5 cm
    // further on (0.74).
    let correlation = |a: &Frame, b: &Frame| {
        let n = a.data.len() as f64;
        let mean = |f: &Frame| f.data.iter().map(|&v| f64::from(v)).sum::<f64>() / n;
        let (ma, mb) = (mean(a), mean(b));
        let (mut ab, mut aa, mut bb) = (0.0, 0.0, 0.0);
        for (&x, &y) in a.data.iter().zip(&b.data) {
            let (x, y) = (f64::from(x) - ma, f64::from(y) - mb);
            ab += x * y;
            aa += x * x;
            bb += y * y;
        }
        ab / (aa * bb).sqrt()
    };
    let again = sim.capture().unwrap();
    let mut moved = lab(3);
    let p = moved.true_pose();
    moved
        .teleport(Pose2::new(
            p.x_m + 0.05 * p.theta_rad.cos(),
            p.y_m + 0.05 * p.theta_rad.sin(),
            p.theta_rad,
        ))
        .unwrap();
    let elsewhere = moved.capture().unwrap();
    let (with_twin, noise, shifted) = (
        correlation(&frame, &captured),
        correlation(&again, &captured),
        correlation(&elsewhere, &captured),
    );
    assert!(
        noise > 0.85 && with_twin > 0.85 && shifted < 0.85,
        "correlation with the capture: twin {with_twin}, a second capture {noise}, 5 cm on {shifted}"
    );
    // Rendering the same pending frame twice gives the same frame.
    assert_eq!(
        twin.render_pending(pending.clone()).unwrap().0.data,
        frame.data
    );
    // A lab of another seed has other rocks: it refuses the frame.
    let err = lab(4).render_pending(pending).unwrap_err();
    assert!(err.to_string().contains("seed 3"), "{err}");
}
