//! `continuum perceive IMAGE` and `continuum perceive eval DIR`: what a user gets, and bad input.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::needless_range_loop)]

mod support;
use support::{continuum, temp_dir};

#[path = "../perception/tests/support/synth.rs"]
mod synth;

use std::path::Path;

use perception::{mask_frame, write_png, Frame, PixelEncoding};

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

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

#[test]
fn perceive_prints_the_rocks_and_writes_an_overlay() {
    let dir = temp_dir("one");
    let scene = synth::scene(&synth::Spec::vga(), 7);
    let image = dir.join("frame.png");
    write_png(&image, &frame(&scene.image)).unwrap();
    let (code, stdout, stderr) = continuum(&["perceive", s(&image), "--json", "--out", s(&dir)]);
    assert_eq!(code, 0, "{stderr}");
    let doc: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    let rocks = doc["rocks"].as_array().unwrap();
    assert!(
        !rocks.is_empty() && rocks.len() <= scene.rocks.len() + 1,
        "{} rocks",
        rocks.len()
    );
    for rock in rocks {
        for key in ["centroid_px", "ground_m", "levels"] {
            assert!(!rock[key].is_null(), "rock without {key}: {rock}");
        }
    }
    let overlay = image::open(dir.join("frame.overlay.png")).unwrap();
    assert_eq!((overlay.width(), overlay.height()), (640, 480));
    // The table form names every rock's levels.
    let (code, stdout, _) = continuum(&["perceive", s(&image), "--out", s(&dir)]);
    assert_eq!(code, 0);
    assert!(
        stdout.contains("rock(s)") && stdout.contains("overlay"),
        "{stdout}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn perceive_uv_reports_the_level() {
    let dir = temp_dir("uv");
    let (img, _) = synth::uv_frame(320, 240, 0.9, 3);
    let image = dir.join("uv.png");
    write_png(&image, &frame(&img)).unwrap();
    let (code, stdout, stderr) =
        continuum(&["perceive", s(&image), "--uv", "--json", "--out", s(&dir)]);
    assert_eq!(code, 0, "{stderr}");
    let doc: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(doc["uv"]["level"], "high", "{doc}");
    assert!(doc["uv"]["blue_to_red"].as_f64().unwrap() > 1.5, "{doc}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn perceive_eval_scores_a_labelled_set() {
    let dir = temp_dir("eval");
    let spec = synth::Spec::vga();
    for seed in [40, 41, 42] {
        let scene = synth::scene(&spec, seed);
        write_png(&dir.join(format!("f{seed}.png")), &frame(&scene.image)).unwrap();
        let mask = mask_frame(640, 480, &scene.mask).unwrap();
        write_png(&dir.join(format!("f{seed}.mask.png")), &mask).unwrap();
    }
    let out = dir.join("out");
    let (code, stdout, stderr) = continuum(&["perceive", "eval", s(&dir), "--out", s(&out)]);
    assert_eq!(code, 0, "{stderr}");
    assert!(stdout.contains("pixel IoU"), "{stdout}");
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("eval.json")).unwrap()).unwrap();
    assert_eq!(report["images"].as_array().unwrap().len(), 3);
    let iou = report["pixel_iou"].as_f64().unwrap();
    let recall = report["recall"].as_f64().unwrap();
    assert!(iou > 0.6 && recall > 0.5, "IoU {iou}, recall {recall}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bad_input_is_a_clear_error_and_a_non_zero_exit() {
    let dir = temp_dir("bad");
    let corrupt = dir.join("corrupt.png");
    std::fs::write(&corrupt, b"\x89PNG\r\n\x1a\ntruncated").unwrap();
    let (code, _, stderr) = continuum(&["perceive", s(&corrupt), "--out", s(&dir)]);
    assert_eq!(code, 2, "{stderr}");
    assert!(
        stderr.contains("corrupt.png") && !stderr.contains("panicked"),
        "{stderr}"
    );
    let missing = dir.join("missing.png");
    let (code, _, stderr) = continuum(&["perceive", s(&missing), "--out", s(&dir)]);
    assert_eq!(code, 2);
    assert!(stderr.contains("missing.png"), "{stderr}");
    assert_eq!(stderr.matches("No such file").count(), 1, "{stderr}");
    let config = dir.join("bad.toml");
    std::fs::write(&config, "[slic]\nregion_size_px = 1\n").unwrap();
    let scene = synth::scene(&synth::Spec::small(), 1);
    let image = dir.join("f.png");
    write_png(&image, &frame(&scene.image)).unwrap();
    let (code, _, stderr) = continuum(&[
        "perceive",
        s(&image),
        "--config",
        s(&config),
        "--out",
        s(&dir),
    ]);
    assert_eq!(code, 2);
    assert!(stderr.contains("region_size_px"), "{stderr}");
    let (code, _, stderr) = continuum(&["perceive", "eval", s(&dir.join("nowhere"))]);
    assert_eq!(code, 2);
    assert!(stderr.contains("nowhere"), "{stderr}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Writes a labelled set of synthetic frames `f{seed}.png` with their masks.
fn labelled_set(dir: &Path, seeds: &[u64]) {
    let spec = synth::Spec::vga();
    for &seed in seeds {
        let scene = synth::scene(&spec, seed);
        write_png(&dir.join(format!("f{seed}.png")), &frame(&scene.image)).unwrap();
        let mask = mask_frame(640, 480, &scene.mask).unwrap();
        write_png(&dir.join(format!("f{seed}.mask.png")), &mask).unwrap();
    }
}

#[test]
fn perceive_train_learns_the_same_model_on_any_number_of_threads() {
    let dir = temp_dir("train");
    let set = dir.join("set");
    std::fs::create_dir_all(&set).unwrap();
    labelled_set(&set, &[50, 51, 52, 53]);
    let train = |jobs: &str, out: &Path| {
        let (code, stdout, stderr) = continuum(&[
            "perceive",
            "train",
            s(&set),
            "--out",
            s(out),
            "--folds",
            "2",
            "--rounds",
            "12",
            "--depth",
            "3",
            "--jobs",
            jobs,
        ]);
        assert_eq!(code, 0, "{stderr}");
        stdout
    };
    let (one, two) = (dir.join("one.json"), dir.join("two.json"));
    let printed = train("1", &one);
    assert!(
        printed.contains("4 frames from 1 sets") && printed.contains("2-fold held-out"),
        "{printed}"
    );
    // The held-out figures and the model do not depend on the threads.
    assert_eq!(train("2", &two), printed.replace("one.json", "two.json"));
    assert_eq!(std::fs::read(&one).unwrap(), std::fs::read(&two).unwrap());
    // The model is one `perceive eval` can use, and it finds the rocks of a frame it never saw.
    let unseen = dir.join("unseen");
    std::fs::create_dir_all(&unseen).unwrap();
    labelled_set(&unseen, &[60, 61]);
    let out = dir.join("eval");
    let (code, _, stderr) = continuum(&[
        "perceive",
        "eval",
        s(&unseen),
        "--model",
        s(&one),
        "--out",
        s(&out),
    ]);
    assert_eq!(code, 0, "{stderr}");
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("eval.json")).unwrap()).unwrap();
    let iou = report["pixel_iou"].as_f64().unwrap();
    assert!(iou > 0.5, "IoU {iou} with the model trained on four frames");
    // Frames of one scene (their names share their first digits) cannot be held out of each
    // other: the model is trained and the evaluation skipped, with a word.
    let scene = dir.join("scene");
    std::fs::create_dir_all(&scene).unwrap();
    for name in ["s70a", "s70b"] {
        std::fs::copy(set.join("f50.png"), scene.join(format!("{name}.png"))).unwrap();
        std::fs::copy(
            set.join("f50.mask.png"),
            scene.join(format!("{name}.mask.png")),
        )
        .unwrap();
    }
    let (code, stdout, stderr) = continuum(&[
        "perceive",
        "train",
        s(&scene),
        "--out",
        s(&dir.join("scene.json")),
        "--rounds",
        "4",
    ]);
    assert_eq!(code, 0, "{stderr}");
    assert!(
        stdout.contains("no held-out evaluation") && !stdout.contains("fold held-out"),
        "{stdout}"
    );
    assert!(dir.join("scene.json").exists());
    // A corrupt frame in a set is named, with exit code 2, whatever the thread it was read on.
    std::fs::write(set.join("f52.png"), b"\x89PNG\r\n\x1a\ntruncated").unwrap();
    let (code, _, stderr) = continuum(&[
        "perceive",
        "train",
        s(&set),
        "--out",
        s(&dir.join("bad.json")),
        "--jobs",
        "2",
    ]);
    assert_eq!(code, 2, "{stderr}");
    assert!(
        stderr.contains("f52.png") && !stderr.contains("panicked"),
        "{stderr}"
    );
    assert!(
        !dir.join("bad.json").exists(),
        "a model was written from a broken set"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
