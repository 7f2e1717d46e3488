//! The shipped rock classifier on real Mastcam photographs it was not trained on
//! (`tests/data/mastcam/`, held out of the built-in model's training), and the cases that
//! broke the earlier threshold pipeline on real imagery: no bare-ground frame, rocks larger
//! than any physical cap, dark rocks beside cast shadows.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::Path;

use perception::{
    camera_for, evaluate, read_frame, Classifier, Frame, LabelledSet, PerceptionConfig,
    PixelEncoding, RockSegmenter,
};

const GSD_M: f64 = 0.002;

fn mastcam() -> LabelledSet {
    LabelledSet::open(&Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/mastcam")).unwrap()
}

#[test]
fn the_built_in_model_segments_real_frames_it_has_not_seen() {
    let set = mastcam();
    assert!(
        set.ground.is_none(),
        "the real set has no bare-ground frame"
    );
    let report = evaluate(&set, PerceptionConfig::default(), GSD_M).unwrap();
    // Floors a little under the figures measured when the model was shipped (docs/perception.md).
    assert!(
        report.pixel_iou >= 0.70,
        "pixel IoU {:.3}",
        report.pixel_iou
    );
    assert!(report.precision >= 0.5, "precision {:.3}", report.precision);
    assert!(report.recall >= 0.5, "recall {:.3}", report.recall);
    // The threshold classifier, tuned on renderings, does far worse on the same frames: the
    // test would not tell the two apart if the frames were easy.
    let thresholds = PerceptionConfig {
        classifier: Classifier::Thresholds,
        ..PerceptionConfig::default()
    };
    let old = evaluate(&set, thresholds, GSD_M).unwrap();
    assert!(
        old.pixel_iou + 0.2 < report.pixel_iou,
        "thresholds {:.3} against the model {:.3}",
        old.pixel_iou,
        report.pixel_iou
    );
}

#[test]
fn rocks_larger_than_the_old_size_cap_are_reported() {
    // The old pipeline dropped every region over 0.01 m^2 as "terrain"; on these frames at
    // 2 mm per pixel most true rocks are larger than that.
    let segmenter = RockSegmenter::new(PerceptionConfig::default(), None).unwrap();
    let mut large = 0;
    for image in &mastcam().images {
        let frame = read_frame(&image.image).unwrap();
        let seg = segmenter
            .detect(&frame, &camera_for(&frame, GSD_M))
            .unwrap();
        large += seg
            .rocks
            .iter()
            .filter(|r| r.features.area_m2 > 0.01)
            .count();
    }
    assert!(large >= 3, "{large} rocks over 0.01 m^2 in four frames");
}

/// A frame of grainy sand (luma about 150, reddish) with a dark basalt-like rock (luma about
/// 60, grey, its own coarse texture and a sharp outline) and its cast shadow on the side away
/// from the light: the same sand at 45% of its brightness, same grain, same chromaticity.
fn dark_rock_and_shadow() -> (Frame, Vec<bool>, Vec<bool>) {
    let (w, h) = (560usize, 500usize);
    let mut rgb = vec![0u8; w * h * 3];
    let mut rock = vec![false; w * h];
    let mut shadow = vec![false; w * h];
    let mut state = 12345u64;
    let mut noise = || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((state >> 33) as f64 / (1u64 << 31) as f64) - 0.5
    };
    for y in 0..h {
        for x in 0..w {
            let i = y * w + x;
            let (dx, dy) = (x as f64 - 170.0, y as f64 - 250.0);
            let in_rock = (dx / 90.0).powi(2) + (dy / 70.0).powi(2) <= 1.0;
            // The rock's cast shadow: its outline shifted away from the light (to the right
            // and down), outside the rock.
            let (sx, sy) = (x as f64 - 280.0, y as f64 - 290.0);
            let in_shadow = !in_rock && (sx / 110.0).powi(2) + (sy / 60.0).powi(2) <= 1.0;
            let grain = 18.0 * noise();
            let (r, g, b) = if in_rock {
                // Coarse facets: brightness varies in 8-pixel blocks, grey chromaticity.
                let facet = (((x / 8) * 31 + (y / 8) * 17) % 7) as f64 * 6.0;
                let l = 50.0 + facet + 6.0 * noise();
                (l, l, l * 1.02)
            } else {
                let k = if in_shadow { 0.45 } else { 1.0 };
                let l = 150.0 + grain;
                (k * l * 1.25, k * l * 0.95, k * l * 0.7)
            };
            rgb[i * 3] = r.clamp(0.0, 255.0) as u8;
            rgb[i * 3 + 1] = g.clamp(0.0, 255.0) as u8;
            rgb[i * 3 + 2] = b.clamp(0.0, 255.0) as u8;
            rock[i] = in_rock;
            shadow[i] = in_shadow;
        }
    }
    let frame = Frame::new(0.0, w as u32, h as u32, PixelEncoding::Rgb8, rgb).unwrap();
    (frame, rock, shadow)
}

#[test]
fn a_dark_rock_is_a_rock_and_a_cast_shadow_is_not() {
    let (frame, rock, shadow) = dark_rock_and_shadow();
    let segmenter = RockSegmenter::new(PerceptionConfig::default(), None).unwrap();
    let seg = segmenter
        .detect(&frame, &camera_for(&frame, GSD_M))
        .unwrap();
    let detected = seg.rock_mask();
    let share = |region: &[bool]| {
        let n = region.iter().filter(|&&r| r).count();
        let hit = region
            .iter()
            .zip(&detected)
            .filter(|(&r, &d)| r && d != 0)
            .count();
        hit as f64 / n as f64
    };
    let (on_rock, on_shadow) = (share(&rock), share(&shadow));
    assert!(on_rock >= 0.7, "{on_rock:.2} of the dark rock found");
    // The model before its retraining on the 800 x 600 lab frames (decision 0010) called 0.39
    // of the shadow's interior rock; the retrained one calls 0.003 of it rock.
    assert!(on_shadow <= 0.1, "{on_shadow:.2} of the shadow called rock");
}
