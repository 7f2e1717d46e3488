//! Writes a labelled set of synthetic arm-camera frames in the layout `continuum perceive eval`
//! reads (see `perception::LabelledSet`): `fSEED.png`, `fSEED.mask.png`, `fSEED.rocks.json`,
//! and `ground.png`, a frame of bare ground.
//!
//! ```text
//! cargo run --release -p perception --example labelled_set -- OUT_DIR [FRAMES] [FIRST_SEED]
//! ```
//!
//! The frames come from the tests' generator (`tests/support/synth.rs`): sand with grain and
//! mottling, rocks close to the ground's colour, cast shadows, lighting gradients and exposure
//! changes, at 640 x 480 and 0.5 mm per pixel (`--gsd-mm 0.5`, the default of `perceive`).

#![allow(clippy::print_stdout, clippy::print_stderr)]

#[path = "../tests/support/synth.rs"]
mod synth;

use std::path::PathBuf;
use std::process::ExitCode;

use perception::{mask_frame, write_png, Frame, PixelEncoding};

fn frame(img: &synth::Image) -> Result<Frame, String> {
    Frame::new(
        0.0,
        img.width as u32,
        img.height as u32,
        PixelEncoding::Rgb8,
        img.rgb.clone(),
    )
    .map_err(|e| e.to_string())
}

fn run() -> Result<(), String> {
    let mut args = std::env::args().skip(1);
    let out = PathBuf::from(
        args.next()
            .ok_or("usage: labelled_set OUT_DIR [FRAMES] [FIRST_SEED]")?,
    );
    let parse = |v: Option<String>, default: u64, what: &str| -> Result<u64, String> {
        v.map_or(Ok(default), |v| {
            v.parse()
                .map_err(|_| format!("{what}: `{v}` is not a number"))
        })
    };
    let frames = parse(args.next(), 20, "FRAMES")?;
    let first = parse(args.next(), 1000, "FIRST_SEED")?;
    std::fs::create_dir_all(&out).map_err(|e| format!("{}: {e}", out.display()))?;
    let spec = synth::Spec::vga();
    let err = |e: perception::PerceptionError| e.to_string();
    write_png(
        &out.join("ground.png"),
        &frame(&synth::bare_ground(&spec, first + frames))?,
    )
    .map_err(err)?;
    for seed in first..first + frames {
        let scene = synth::scene(&spec, seed);
        write_png(&out.join(format!("f{seed}.png")), &frame(&scene.image)?).map_err(err)?;
        let mask = mask_frame(spec.width as u32, spec.height as u32, &scene.mask).map_err(err)?;
        write_png(&out.join(format!("f{seed}.mask.png")), &mask).map_err(err)?;
        let rocks: Vec<serde_json::Value> = scene
            .rocks
            .iter()
            .map(|r| {
                serde_json::json!({"label": r.label, "circularity": r.circularity,
                    "area_m2": r.area_m2, "colour": r.colour})
            })
            .collect();
        let doc = serde_json::json!({ "rocks": rocks });
        std::fs::write(out.join(format!("f{seed}.rocks.json")), doc.to_string())
            .map_err(|e| format!("{}: {e}", out.display()))?;
    }
    println!("{frames} labelled frames in {}", out.display());
    Ok(())
}

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
