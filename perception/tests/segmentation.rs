//! The perception pipeline on labelled synthetic frames (`support/synth.rs`, written apart from
//! `simrover`'s renderer): shadows, lighting gradients, exposure changes and rocks close to the
//! ground's colour. The seeds here are not the ones the thresholds were tuned on.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::needless_range_loop)]

#[path = "support/synth.rs"]
mod synth;

use perception::{
    camera_for, evaluate, mask_frame, score_frame, summarise, uv_level, write_png, EvalReport,
    Frame, LabelledSet, Level, PerceptionConfig, PerceptionError, PixelEncoding, RockConfig,
    RockSegmenter, SlicConfig,
};

fn frame(img: &synth::Image) -> Frame {
    Frame::new(
        0.0,
        img.width as u32,
        img.height as u32,
        PixelEncoding::Rgb8,
        img.rgb.clone(),
    )
    .unwrap()
}

fn config(slic: SlicConfig) -> PerceptionConfig {
    PerceptionConfig {
        slic,
        rocks: RockConfig {
            ground_albedo: synth::GROUND_LUMA,
            ..RockConfig::default()
        },
        ..PerceptionConfig::default()
    }
}

fn score(segmenter: &RockSegmenter, spec: &synth::Spec, seeds: std::ops::Range<u64>) -> EvalReport {
    let scores = seeds
        .map(|seed| {
            let scene = synth::scene(spec, seed);
            let f = frame(&scene.image);
            let camera = camera_for(&f, spec.ground_sampling_m);
            score_frame(segmenter, &seed.to_string(), &f, &camera, &scene.mask, None).unwrap()
        })
        .collect();
    summarise(scores)
}

fn temp_dir(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!(
        "continuum-perception-{}-{name}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn the_default_pipeline_segments_rocks_on_held_out_scenes() {
    let spec = synth::Spec::vga();
    let segmenter = RockSegmenter::new(config(SlicConfig::default()), None).unwrap();
    let report = score(&segmenter, &spec, 100..108);
    let truth: usize = report.images.iter().map(|s| s.truth_rocks).sum();
    assert!(
        truth >= 24,
        "only {truth} true rocks in the held-out scenes"
    );
    assert!(
        report.pixel_iou >= 0.70,
        "pixel IoU {:.3}",
        report.pixel_iou
    );
    assert!(
        report.precision >= 0.90,
        "precision {:.3}",
        report.precision
    );
    assert!(report.recall >= 0.65, "recall {:.3}", report.recall);
    let size = report.feature_accuracy.size.unwrap();
    assert!(size >= 0.75, "size level accuracy {size:.2}");
}

#[test]
fn the_opencv_reference_backend_segments_as_well() {
    let spec = synth::Spec::vga();
    let segmenter = RockSegmenter::new(config(SlicConfig::reference()), None).unwrap();
    let report = score(&segmenter, &spec, 100..104);
    assert!(
        report.pixel_iou >= 0.70,
        "pixel IoU {:.3}",
        report.pixel_iou
    );
    assert!(
        report.precision >= 0.90,
        "precision {:.3}",
        report.precision
    );
    assert!(report.recall >= 0.65, "recall {:.3}", report.recall);
}

#[test]
fn bare_ground_under_changing_light_holds_almost_no_rock() {
    // Over eight frames of bare sand with shadows-free lighting gradients and exposure changes,
    // at most one false rock in all (one was measured, on seed 201: a dark mottle).
    let spec = synth::Spec::vga();
    let segmenter = RockSegmenter::new(config(SlicConfig::default()), None).unwrap();
    let mut false_rocks = Vec::new();
    for seed in 200..208 {
        let f = frame(&synth::bare_ground(&spec, seed));
        let seg = segmenter
            .detect(&f, &camera_for(&f, spec.ground_sampling_m))
            .unwrap();
        false_rocks.extend(seg.rocks.iter().map(|r| (seed, r.area_px)));
    }
    assert!(
        false_rocks.len() <= 1,
        "false rocks (seed, area): {false_rocks:?}"
    );
}

#[test]
fn a_scene_and_its_mirror_image_give_the_same_rocks() {
    // The pipeline has no preferred direction: mirrored left-right, every rock is found again at
    // the mirrored centroid with the same area (to the superpixel grid's granularity).
    let spec = synth::Spec::vga();
    let segmenter = RockSegmenter::new(config(SlicConfig::default()), None).unwrap();
    let scene = synth::scene(&spec, 101);
    let f = frame(&scene.image);
    let (w, h) = (spec.width, spec.height);
    let mut mirrored = vec![0u8; w * h * 3];
    for y in 0..h {
        for x in 0..w {
            let (s, d) = ((y * w + x) * 3, (y * w + (w - 1 - x)) * 3);
            mirrored[d..d + 3].copy_from_slice(&f.data[s..s + 3]);
        }
    }
    let m = Frame::new(0.0, w as u32, h as u32, PixelEncoding::Rgb8, mirrored).unwrap();
    let camera = camera_for(&f, spec.ground_sampling_m);
    let a = segmenter.detect(&f, &camera).unwrap().rocks;
    let b = segmenter.detect(&m, &camera).unwrap().rocks;
    assert!(!a.is_empty());
    for rock in &a {
        let target = (w as f64 - 1.0 - rock.centroid_px.0, rock.centroid_px.1);
        let twin = b.iter().find(|r| {
            (r.centroid_px.0 - target.0).hypot(r.centroid_px.1 - target.1)
                < 0.25 * (rock.area_px / std::f64::consts::PI).sqrt()
        });
        let twin = twin.unwrap_or_else(|| panic!("no mirrored twin of the rock at {target:?}"));
        let ratio = twin.area_px / rock.area_px;
        assert!((0.8..1.25).contains(&ratio), "area ratio {ratio:.2}");
    }
}

#[test]
fn uv_levels_rise_with_the_powder_in_view() {
    let thresholds = PerceptionConfig::default().uv_thresholds;
    let mut last_ratio = 0.0;
    let mut levels = Vec::new();
    for (i, fraction) in [0.0, 0.05, 0.2, 0.5, 0.9].into_iter().enumerate() {
        let (img, _) = synth::uv_frame(320, 240, fraction, 50 + i as u64);
        let reading = uv_level(&frame(&img), &thresholds).unwrap();
        assert!(
            reading.blue_to_red > last_ratio,
            "powder {fraction}: ratio {} after {last_ratio}",
            reading.blue_to_red
        );
        last_ratio = reading.blue_to_red;
        levels.push(reading.level);
    }
    assert_eq!(levels[0], Level::Low);
    assert_eq!(levels[4], Level::High);
    assert!(levels.windows(2).all(|w| w[0] <= w[1]), "{levels:?}");
}

/// Writes a labelled set in the documented layout: frames, masks, one features file.
fn write_labelled_set(dir: &std::path::Path, spec: &synth::Spec, seeds: &[u64]) {
    for &seed in seeds {
        let scene = synth::scene(spec, seed);
        write_png(&dir.join(format!("f{seed}.png")), &frame(&scene.image)).unwrap();
        let mask = mask_frame(spec.width as u32, spec.height as u32, &scene.mask).unwrap();
        write_png(&dir.join(format!("f{seed}.mask.png")), &mask).unwrap();
        if seed == seeds[0] {
            let rocks: Vec<serde_json::Value> = scene
                .rocks
                .iter()
                .map(|r| {
                    serde_json::json!({"label": r.label, "circularity": r.circularity,
                        "area_m2": r.area_m2, "colour": r.colour})
                })
                .collect();
            let doc = serde_json::json!({ "rocks": rocks });
            std::fs::write(dir.join(format!("f{seed}.rocks.json")), doc.to_string()).unwrap();
        }
    }
}

#[test]
fn a_labelled_set_on_disk_scores_as_the_frames_in_memory() {
    let spec = synth::Spec::small();
    let dir = temp_dir("set");
    let seeds = [300, 301, 302];
    write_labelled_set(&dir, &spec, &seeds);
    let set = LabelledSet::open(&dir).unwrap();
    assert_eq!(set.images.len(), 3);
    assert!(set.images.iter().any(|i| i.rocks.is_some()));
    let cfg = config(SlicConfig::default());
    let on_disk = evaluate(&set, cfg.clone(), spec.ground_sampling_m).unwrap();
    let in_memory = score(&RockSegmenter::new(cfg, None).unwrap(), &spec, 300..303);
    assert!((on_disk.pixel_iou - in_memory.pixel_iou).abs() < 1e-12);
    assert_eq!(on_disk.recall, in_memory.recall);
    assert!(on_disk.pixel_iou > 0.5, "IoU {}", on_disk.pixel_iou);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_broken_labelled_set_is_an_error_naming_the_file() {
    let spec = synth::Spec::small();
    let cfg = config(SlicConfig::default());
    // A frame without its mask.
    let dir = temp_dir("nomask");
    write_labelled_set(&dir, &spec, &[310]);
    std::fs::remove_file(dir.join("f310.mask.png")).unwrap();
    let err = LabelledSet::open(&dir)
        .and_then(|set| evaluate(&set, cfg.clone(), spec.ground_sampling_m))
        .unwrap_err();
    assert!(err.to_string().contains("f310"), "{err}");
    // A corrupt frame.
    let dir = temp_dir("corrupt");
    write_labelled_set(&dir, &spec, &[311]);
    std::fs::write(dir.join("f311.png"), b"\x89PNG\r\n\x1a\nnot really").unwrap();
    let err = LabelledSet::open(&dir)
        .and_then(|set| evaluate(&set, cfg.clone(), spec.ground_sampling_m))
        .unwrap_err();
    assert!(err.to_string().contains("f311.png"), "{err}");
    // A mask of the wrong size.
    let dir = temp_dir("size");
    write_labelled_set(&dir, &spec, &[312]);
    let small = mask_frame(10, 10, &[0u8; 100]).unwrap();
    write_png(&dir.join("f312.mask.png"), &small).unwrap();
    let err = LabelledSet::open(&dir)
        .and_then(|set| evaluate(&set, cfg.clone(), spec.ground_sampling_m))
        .unwrap_err();
    assert!(err.to_string().contains("f312.mask.png"), "{err}");
    // Features that do not parse.
    let dir = temp_dir("json");
    write_labelled_set(&dir, &spec, &[313]);
    std::fs::write(dir.join("f313.rocks.json"), "{\"rocks\": [{\"label\": 1}").unwrap();
    let err = LabelledSet::open(&dir)
        .and_then(|set| evaluate(&set, cfg.clone(), spec.ground_sampling_m))
        .unwrap_err();
    assert!(err.to_string().contains("f313.rocks.json"), "{err}");
    for name in ["nomask", "corrupt", "size", "json"] {
        let _ = std::fs::remove_dir_all(temp_dir(name));
    }
}

#[test]
fn frames_the_pipeline_cannot_use_are_errors_not_panics() {
    let segmenter = RockSegmenter::new(config(SlicConfig::default()), None).unwrap();
    let tiny = Frame::new(0.0, 4, 4, PixelEncoding::Rgb8, vec![90; 48]).unwrap();
    let camera = camera_for(&tiny, 0.0005);
    assert!(matches!(
        segmenter.detect(&tiny, &camera),
        Err(PerceptionError::InvalidFrame { .. })
    ));
    // A monochrome camera's frame is segmented (grey in all channels); flat grey has no rock.
    let grey = Frame::new(0.0, 64, 48, PixelEncoding::Mono8, vec![90; 64 * 48]).unwrap();
    let seg = segmenter.detect(&grey, &camera_for(&grey, 0.0005)).unwrap();
    assert!(
        seg.rocks.is_empty(),
        "{} rocks on flat grey",
        seg.rocks.len()
    );
    // A grey version of a synthetic scene still finds rocks.
    let scene = synth::scene(&synth::Spec::vga(), 101);
    let luma: Vec<u8> = scene
        .image
        .rgb
        .chunks_exact(3)
        .map(|p| {
            (0.299 * f64::from(p[0]) + 0.587 * f64::from(p[1]) + 0.114 * f64::from(p[2])) as u8
        })
        .collect();
    let grey = Frame::new(0.0, 640, 480, PixelEncoding::Mono8, luma).unwrap();
    let seg = segmenter.detect(&grey, &camera_for(&grey, 0.0005)).unwrap();
    assert!(!seg.rocks.is_empty(), "no rock in a grey scene");
}

#[test]
fn configuration_errors_name_the_key() {
    let mut cfg = PerceptionConfig::default();
    cfg.slic.region_size_px = 2;
    let err = cfg.validate().unwrap_err().to_string();
    assert!(err.contains("slic.region_size_px"), "{err}");
    let mut cfg = PerceptionConfig::default();
    cfg.classify.ground_score_max = 9.0;
    let err = RockSegmenter::new(cfg, None).err().unwrap().to_string();
    assert!(err.contains("classify.ground_score_max"), "{err}");
    let bad: Result<PerceptionConfig, _> =
        serde_json::from_str(r#"{"slic": {"regoin_size_px": 12}}"#);
    assert!(bad.unwrap_err().to_string().contains("regoin_size_px"));
}
