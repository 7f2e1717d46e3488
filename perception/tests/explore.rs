#![allow(clippy::unwrap_used, clippy::expect_used, clippy::needless_range_loop, clippy::print_stdout, missing_docs)]
#[path = "support/synth.rs"]
mod synth;
use perception::*;

fn frame(img: &synth::Image) -> Frame {
    Frame::new(0.0, img.width as u32, img.height as u32, PixelEncoding::Rgb8, img.rgb.clone()).unwrap()
}

#[test]
#[ignore]
fn explore() {
    let spec = synth::Spec::vga();
    let verbose = std::env::var("VERBOSE").is_ok();
    let n: u64 = std::env::var("N").ok().and_then(|v| v.parse().ok()).unwrap_or(8);
    let base = PerceptionConfig { rocks: RockConfig { ground_albedo: synth::GROUND_LUMA, ..Default::default() }, ..Default::default() };
    let mut cfgs: Vec<(String, PerceptionConfig)> = vec![
        ("ref".into(), PerceptionConfig { slic: SlicConfig::reference(), ..base }),
        ("fast".into(), base),
    ];
    if let Ok(extra) = std::env::var("CFG") { let mut c: PerceptionConfig = serde_json::from_str(&extra).unwrap(); c.rocks.ground_albedo = synth::GROUND_LUMA; cfgs = vec![("env".into(), c)]; }
    let seed0: u64 = std::env::var("SEED0").ok().and_then(|v| v.parse().ok()).unwrap_or(0);
    let ground = frame(&synth::bare_ground(&spec, 999));
    for (name, cfg) in &cfgs {
        for use_ground in [false, true] {
            let seg = RockSegmenter::new(*cfg, use_ground.then_some(&ground)).unwrap();
            let mut scores = Vec::new();
            let mut circ = Vec::new();
            for seed in seed0..seed0 + n {
                let sc = synth::scene(&spec, seed);
                let f = frame(&sc.image);
                let cam = camera_for(&f, spec.ground_sampling_m);
                let labels = RockLabels { rocks: sc.rocks.iter().map(|r| LabelledRock { label: r.label, circularity: r.circularity, area_m2: r.area_m2, colour: r.colour }).collect() };
                let s = score_frame(&seg, &format!("{seed}"), &f, &cam, &sc.mask, Some(&labels)).unwrap();
                let out = seg.detect(&f, &cam).unwrap();
                let truth = truth_rocks(&out, &f, &sc.mask, Some(&labels), &cfg.feature_thresholds).unwrap();
                for t in &truth {
                    if std::env::var("MISSED").is_ok() && !use_ground && !out.rocks.iter().any(|d| (d.centroid_px.0 - t.centroid_px.0).hypot(d.centroid_px.1 - t.centroid_px.1) <= (0.5 * (t.area_px / std::f64::consts::PI).sqrt()).max(5.0)) {
                        println!("missed seed {seed} ({:.0},{:.0}) area {:.0} circ {:.2} colour {:.2}", t.centroid_px.0, t.centroid_px.1, t.area_px, t.features.circularity, t.features.colour);
                    }
                    if let Some(d) = out.rocks.iter().find(|d| (d.centroid_px.0 - t.centroid_px.0).hypot(d.centroid_px.1 - t.centroid_px.1) < 10.0) {
                        circ.push((t.features.circularity, d.features.circularity, t.features.colour, d.features.colour));
                    }
                }
                if seed == 0 && !use_ground {
                    write_png(std::path::Path::new(&format!("/tmp/ov_{name}.png")), &render_overlay(&f, &out).unwrap()).unwrap();
                    write_png(std::path::Path::new("/tmp/scene0.png"), &f).unwrap();
                }
                if verbose && !use_ground {
                    let measured = truth_rocks(&out, &f, &sc.mask, None, &cfg.feature_thresholds).unwrap();
                    println!("seed {seed} classes {:?} iou {:.3} truth {} det {} matched {}", out.class_counts(), s.iou(), s.truth_rocks, s.detected_rocks, s.matched);
                    for r in &out.rocks { println!("  det ({:.0},{:.0}) {:.0} c {:.3} col {:.3}", r.centroid_px.0, r.centroid_px.1, r.area_px, r.features.circularity, r.features.colour); }
                    for (r, m) in truth.iter().zip(&measured) { println!("  tru ({:.0},{:.0}) {:.0} c {:.3} (mask {:.3}) col {:.3} (mask {:.3})", r.centroid_px.0, r.centroid_px.1, r.area_px, r.features.circularity, m.features.circularity, r.features.colour, m.features.colour); }
                }
                scores.push(s);
            }
            let rep = summarise(scores);
            let bias: f64 = circ.iter().map(|(t, d, _, _)| d - t).sum::<f64>() / circ.len().max(1) as f64;
            let cbias: f64 = circ.iter().map(|(_, _, t, d)| d - t).sum::<f64>() / circ.len().max(1) as f64;
            let cerr: f64 = (circ.iter().map(|(_, _, t, d)| (d - t).powi(2)).sum::<f64>() / circ.len().max(1) as f64).sqrt();
            println!("{name} ground={use_ground}: iou {:.3} (mean {:.3}) P {:.3} R {:.3} feat c {:.2} s {:.2} col {:.2} circ bias {:.3} colour bias {:.3} rms {:.3} ms {:.1}", rep.pixel_iou, rep.mean_image_iou, rep.precision, rep.recall, rep.feature_accuracy.circularity.unwrap_or(0.0), rep.feature_accuracy.size.unwrap_or(0.0), rep.feature_accuracy.colour.unwrap_or(0.0), bias, cbias, cerr, rep.mean_detect_ms);
        }
    }
}
