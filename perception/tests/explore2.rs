#![allow(clippy::unwrap_used, clippy::expect_used, clippy::needless_range_loop, clippy::print_stdout, missing_docs)]
#[path = "support/synth.rs"]
mod synth;
use perception::dev::*;
use perception::*;

fn frame(img: &synth::Image) -> Frame {
    Frame::new(0.0, img.width as u32, img.height as u32, PixelEncoding::Rgb8, img.rgb.clone()).unwrap()
}

#[test]
#[ignore]
fn explore_confusion() {
    let spec = synth::Spec::vga();
    let mut cfg = PerceptionConfig { slic: SlicConfig::reference(), ..Default::default() };
    if let Ok(extra) = std::env::var("CFG") { cfg = serde_json::from_str(&extra).unwrap(); }
    let seg = RockSegmenter::new(cfg, None).unwrap();
    let n: u64 = std::env::var("N").ok().and_then(|v| v.parse().ok()).unwrap_or(4);
    let verbose = std::env::var("VERBOSE").is_ok();
    let mut conf = [[0usize; 4]; 3]; // truth (ground, rock, shadow) x (ground, rock, shadow, uncertain)
    let mut zsum = vec![[0f32; 8]; 3];
    for seed in 0..n {
        let sc = synth::scene(&spec, seed);
        let f = frame(&sc.image);
        let sp = seg.superpixels(&f).unwrap();
        let d = cfg.slic.downscale as usize;
        let (ww, wh) = (sp.width, sp.height);
        let mut small = vec![0u8; ww * wh * 3];
        for y in 0..wh { for x in 0..ww { let i = (y * d * spec.width + x * d) * 3; let j = (y * ww + x) * 3; small[j] = f.data[i + 2]; small[j + 1] = f.data[i + 1]; small[j + 2] = f.data[i]; } }
        let desc = describe(&small, &sp, &cfg.classify, cfg.slic.downscale).unwrap();
        let model = GroundModel::self_calibrated(&desc, &cfg.classify);
        let mut votes = vec![[0usize; 3]; sp.count];
        for y in 0..wh { for x in 0..ww { let i = y * d * spec.width + x * d; let c = if sc.mask[i] != 0 { 1 } else if sc.shadow[i] { 2 } else { 0 }; votes[sp.labels[y * ww + x] as usize][c] += 1; } }
        for k in 0..sp.count {
            let v = votes[k]; let tot: usize = v.iter().sum();
            let Some(t) = (0..3).find(|&c| v[c] * 10 >= tot * 8) else { continue };
            let s = &desc.stats[k];
            let c = match model.threshold_class(s, &cfg.classify) { Some(SuperpixelClass::Ground) => 0, Some(SuperpixelClass::Rock) => 1, Some(SuperpixelClass::Shadow) => 2, None => 3 };
            conf[t][c] += 1;
            let z = model.z_scores(s);
            let zz = [z.intensity, z.texture, z.edges, z.lab_a, z.lab_b, z.histogram, z.chroma, 1.0];
            for j in 0..8 { zsum[t][j] += zz[j]; }
            if verbose && t == 1 && c != 1 {
                println!("seed {seed} rock sp at ({:.0},{:.0}) -> {c} D {:.1} Dsh {:.1} z I {:.1} t {:.1} e {:.1} a {:.1} b {:.1} h {:.1} chr {:.1} I {:.2} tex {:.4}", s.centroid.0, s.centroid.1, model.dissimilarity(s), model.shade_dissimilarity(s), z.intensity, z.texture, z.edges, z.lab_a, z.lab_b, z.histogram, z.chroma, s.intensity, s.texture);
            }
        }
    }
    let names = ["ground", "rock", "shadow"];
    for t in 0..3 {
        let m = zsum[t][7].max(1.0);
        println!("truth {:6}: -> ground {:5} rock {:5} shadow {:5} uncertain {:5} | mean z I {:.1} t {:.1} e {:.1} a {:.1} b {:.1} h {:.1} chr {:.1}", names[t], conf[t][0], conf[t][1], conf[t][2], conf[t][3], zsum[t][0]/m, zsum[t][1]/m, zsum[t][2]/m, zsum[t][3]/m, zsum[t][4]/m, zsum[t][5]/m, zsum[t][6]/m);
    }
}
