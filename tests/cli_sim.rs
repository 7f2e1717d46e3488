//! `continuum sim snapshot`: the files it writes and its answers to bad input.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::needless_range_loop)]

mod support;
use support::{continuum, temp_dir};

use std::path::Path;

fn png_size(path: &Path) -> (u32, u32) {
    let bytes = std::fs::read(path).unwrap();
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "{}", path.display());
    let be = |i: usize| u32::from_be_bytes([bytes[i], bytes[i + 1], bytes[i + 2], bytes[i + 3]]);
    (be(16), be(20))
}

#[test]
fn a_snapshot_writes_the_frame_its_mask_the_lab_and_the_truth() {
    let out = temp_dir("snapshot");
    let out_s = out.to_str().unwrap();
    let (code, stdout, stderr) = continuum(&[
        "sim",
        "snapshot",
        "--seed",
        "3",
        "--pose",
        "6.0,3.0,0.4",
        "--uv",
        "--out",
        out_s,
    ]);
    assert_eq!(code, 0, "{stderr}");
    assert!(
        stdout.contains("(6.000 m, 3.000 m, 0.400 rad), UV lamp on"),
        "{stdout}"
    );
    assert_eq!(png_size(&out.join("frame.png")), (800, 600));
    assert_eq!(png_size(&out.join("mask.png")), (800, 600));
    // 20 m x 7 m at 100 px/m, with a 64 px legend under it.
    assert_eq!(png_size(&out.join("lab.png")), (2000, 764));
    let truth: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("truth.json")).unwrap()).unwrap();
    assert_eq!(truth["uv_on"], true);
    assert_eq!(truth["pose"]["x_m"], 6.0);
    let rocks = truth["rocks"].as_array().unwrap();
    assert!(
        stdout.contains(&format!("frame 800x600: {} rocks", rocks.len())),
        "{stdout}"
    );
    for r in rocks {
        assert!(r["pixels"].as_u64().unwrap() > 0);
        // The features in the units perception measures (`hal::RockFeatures`).
        assert!(r["area_m2"].as_f64().unwrap() > 0.0, "{r}");
        assert!(r["circularity"].as_f64().unwrap() <= 1.0, "{r}");
        assert!(["low", "medium", "high"].contains(&r["levels"]["size"].as_str().unwrap()));
    }
    let f = &truth["location_fractions"];
    let sum: f64 = ["desert", "volcanic", "riverbed"]
        .iter()
        .map(|k| f[k].as_f64().unwrap())
        .sum();
    assert!((sum - 1.0).abs() < 1e-9);
    // The same command writes the same frame.
    let again = temp_dir("snapshot-again");
    let (code, _, _) = continuum(&[
        "sim",
        "snapshot",
        "--seed",
        "3",
        "--pose",
        "6.0,3.0,0.4",
        "--uv",
        "--out",
        again.to_str().unwrap(),
    ]);
    assert_eq!(code, 0);
    assert_eq!(
        std::fs::read(out.join("frame.png")).unwrap(),
        std::fs::read(again.join("frame.png")).unwrap()
    );
}

#[test]
fn bad_input_is_exit_code_2_with_a_clear_message() {
    let out = temp_dir("bad");
    let out_s = out.to_str().unwrap();
    let config = out.join("lab.toml");
    std::fs::write(&config, "[camera]\nwidht = 320\n").unwrap();
    let config_s = config.to_str().unwrap();
    for (args, needle) in [
        (vec!["--config", config_s], "widht"),
        (vec!["--pose", "25,3,0"], "arena"),
        (vec!["--pose", "4.0,2.3,0"], "support"),
        (vec!["--pose", "1,2"], "X,Y,THETA"),
        (vec!["--pose", "1,nan,0"], "finite"),
        (
            vec!["--config", "/nonexistent/lab.toml"],
            "/nonexistent/lab.toml",
        ),
    ] {
        let mut all = vec!["sim", "snapshot", "--out", out_s];
        all.extend(args.iter());
        let (code, _, stderr) = continuum(&all);
        assert_eq!(code, 2, "{args:?}: {stderr}");
        assert!(stderr.contains(needle), "{args:?}: {stderr}");
    }
}

#[test]
fn a_labelled_set_of_the_lab_is_in_the_layout_perceive_eval_reads_and_perception_finds_its_rocks() {
    let out = temp_dir("labelled");
    let out_s = out.to_str().unwrap();
    let (code, stdout, stderr) =
        continuum(&["sim", "labelled-set", "--frames", "6", "--out", out_s]);
    assert_eq!(code, 0, "{stderr}");
    assert!(stdout.contains("6 frames"), "{stdout}");
    for k in 0..6 {
        let name = format!("sim{k:03}");
        assert_eq!(png_size(&out.join(format!("{name}.png"))), (800, 600));
        assert_eq!(png_size(&out.join(format!("{name}.mask.png"))), (800, 600));
        let rocks: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(out.join(format!("{name}.rocks.json"))).unwrap(),
        )
        .unwrap();
        for rock in rocks["rocks"].as_array().unwrap() {
            assert!(rock["label"].as_u64().unwrap() >= 1, "{rock}");
            assert!(rock["area_m2"].as_f64().unwrap() > 0.0, "{rock}");
            // Every rock in view is labelled, the ones the border cuts too, with its centre.
            assert!(rock["whole"].is_boolean(), "{rock}");
            assert_eq!(rock["centre_px"].as_array().unwrap().len(), 2, "{rock}");
        }
    }
    // The same seed writes the same set.
    let again = temp_dir("labelled-again");
    let (code, _, stderr) = continuum(&[
        "sim",
        "labelled-set",
        "--frames",
        "6",
        "--out",
        again.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{stderr}");
    for k in 0..6 {
        let name = format!("sim{k:03}.mask.png");
        assert_eq!(
            std::fs::read(out.join(&name)).unwrap(),
            std::fs::read(again.join(&name)).unwrap()
        );
    }
    let report = out.join("eval");
    let (code, stdout, stderr) = continuum(&[
        "perceive",
        "eval",
        out_s,
        "--json",
        "--out",
        report.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{stderr}");
    let doc: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    let (iou, recall) = (
        doc["pixel_iou"].as_f64().unwrap(),
        doc["recall"].as_f64().unwrap(),
    );
    assert!(iou > 0.5 && recall > 0.7, "IoU {iou}, recall {recall}");
    // The rates at which rocks centred in the frame are registered: most at every size, but
    // not all (the border cuts some).
    let size: Vec<f64> = doc["camera"]["detection"][1]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r.as_f64().unwrap())
        .collect();
    assert!(size.iter().all(|r| *r > 0.3 && *r <= 1.0), "{size:?}");
    assert!(size.iter().any(|r| *r < 1.0), "{size:?}");
    let (code, _, stderr) = continuum(&["sim", "labelled-set", "--frames", "0", "--out", out_s]);
    assert_eq!(code, 2);
    assert!(stderr.contains("--frames"), "{stderr}");
}
