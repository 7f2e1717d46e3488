//! `continuum sim snapshot`: a look at the simulated Mars Lab; `continuum sim labelled-set`:
//! rendered frames with their true rock masks, in the layout `continuum perceive eval` reads.

use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use anyhow::{anyhow, Context as _};
use clap::{Args, Subcommand};
use hal::{ArmCamera as _, Pose2, UvLamp as _};
use plotters::prelude::*;
use plotters::style::register_font;
use simrover::{
    footprint_colour, location_colour, obstacle_colour, rock_colour, LocationType, MarsLab,
    ObstacleKind, RockKind, SimConfig, POWDER_COLOUR,
};

use super::values::{count, MAX_RUNS};
use super::{Failure, InputError as _, RuntimeError as _};

#[derive(Debug, Subcommand)]
pub enum SimCommand {
    /// Render the arm camera at a pose and draw the whole lab: frame.png, mask.png, lab.png and
    /// truth.json in --out.
    Snapshot(SnapshotArgs),
    /// Render arm-camera frames at random poses in the lab with their true rock masks and rock
    /// features, as a labelled set for `continuum perceive eval`.
    LabelledSet(LabelledSetArgs),
}

#[derive(Debug, Args)]
pub struct LabelledSetArgs {
    /// Number of frames (at most 10000).
    #[arg(long, default_value_t = 20, allow_negative_numbers = true, value_parser = count::<1, MAX_RUNS>)]
    frames: usize,
    /// Seed of the lab's layout and of the poses.
    #[arg(long, default_value_t = 1, allow_negative_numbers = true)]
    seed: u64,
    /// A TOML file with the keys of `simrover::SimConfig` (unknown keys are errors).
    #[arg(long)]
    config: Option<PathBuf>,
    /// Output folder.
    #[arg(long, default_value = "out/sim-labelled")]
    out: PathBuf,
}

#[derive(Debug, Args)]
pub struct SnapshotArgs {
    /// Seed of the lab's layout, noise and faults.
    #[arg(long, default_value_t = 1, allow_negative_numbers = true)]
    seed: u64,
    /// Rover pose `X,Y,THETA` in the world frame (metres, metres, radians); default: the lab's
    /// start pose for the seed.
    #[arg(long, allow_hyphen_values = true, value_name = "X,Y,THETA")]
    pose: Option<String>,
    /// Capture with the UV lamp on.
    #[arg(long)]
    uv: bool,
    /// A TOML file with the keys of `simrover::SimConfig` (unknown keys are errors).
    #[arg(long)]
    config: Option<PathBuf>,
    /// Output folder.
    #[arg(long, default_value = "out/sim-snapshot")]
    out: PathBuf,
}

pub fn run(cmd: SimCommand) -> Result<(), Failure> {
    match cmd {
        SimCommand::Snapshot(args) => snapshot(&args),
        SimCommand::LabelledSet(args) => labelled_set(&args),
    }
}

fn parse_pose(text: &str) -> anyhow::Result<Pose2> {
    let parts: Vec<&str> = text.split(',').map(str::trim).collect();
    let [x, y, theta] = parts.as_slice() else {
        return Err(anyhow!(
            "--pose `{text}`: expected X,Y,THETA (three numbers)"
        ));
    };
    let number = |s: &str| -> anyhow::Result<f64> {
        let v: f64 = s
            .parse()
            .map_err(|_| anyhow!("--pose `{text}`: `{s}` is not a number"))?;
        if v.is_finite() {
            Ok(v)
        } else {
            Err(anyhow!("--pose `{text}`: `{s}` is not finite"))
        }
    };
    Ok(Pose2::new(number(x)?, number(y)?, number(theta)?))
}

/// Map scale of lab.png, pixels per metre.
const MAP_PX_PER_M: f64 = 100.0;
/// Height of the legend strip under the map, pixels.
const LEGEND_PX: u32 = 64;

fn snapshot(args: &SnapshotArgs) -> Result<(), Failure> {
    let config = match &args.config {
        Some(path) => SimConfig::from_file(path).input()?,
        None => SimConfig::default(),
    };
    let pose = args.pose.as_deref().map(parse_pose).transpose().input()?;
    let mut lab = MarsLab::new(config, args.seed).input()?;
    if let Some(pose) = pose {
        lab.teleport(pose).input()?;
    }
    lab.set_uv(args.uv)
        .context("switching the UV lamp")
        .runtime()?;
    let frame = lab.capture().context("capturing a frame").runtime()?;
    let truth = lab
        .last_frame_truth()
        .cloned()
        .ok_or_else(|| anyhow!("no ground truth for the captured frame"))
        .runtime()?;
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))
        .runtime()?;
    let frame_png = args.out.join("frame.png");
    image::RgbImage::from_raw(frame.width, frame.height, frame.data.clone())
        .ok_or_else(|| anyhow!("frame of the wrong size"))
        .and_then(|img| {
            img.save(&frame_png)
                .with_context(|| format!("writing {}", frame_png.display()))
        })
        .runtime()?;
    let mask_png = args.out.join("mask.png");
    truth
        .mask_image()
        .save(&mask_png)
        .with_context(|| format!("writing {}", mask_png.display()))
        .runtime()?;
    let lab_png = args.out.join("lab.png");
    write_lab_png(&lab, &lab_png).runtime()?;
    let truth_json = args.out.join("truth.json");
    let doc = truth_document(&lab, &truth);
    std::fs::write(
        &truth_json,
        serde_json::to_string_pretty(&doc).unwrap_or_default(),
    )
    .with_context(|| format!("writing {}", truth_json.display()))
    .runtime()?;

    let p = truth.pose;
    let mut out = std::io::stdout().lock();
    let fractions = truth.location_fractions();
    writeln!(
        out,
        "seed {}: rover at ({:.3} m, {:.3} m, {:.3} rad), UV lamp {}",
        args.seed,
        p.x_m,
        p.y_m,
        p.theta_rad,
        if truth.uv_on { "on" } else { "off" }
    )
    .runtime()?;
    writeln!(
        out,
        "frame {}x{}: {} rocks ({} whole), {:.1} % rock pixels; location types desert {:.2}, volcanic {:.2}, riverbed {:.2}; mean powder {:.2}",
        truth.width,
        truth.height,
        truth.rocks.len(),
        truth.rocks.iter().filter(|r| r.whole).count(),
        100.0 * truth.rock_mask().iter().filter(|&&m| m).count() as f64
            / (truth.width as f64 * truth.height as f64),
        fractions[0],
        fractions[1],
        fractions[2],
        truth.mean_powder_quantity
    )
    .runtime()?;
    writeln!(
        out,
        "lab: {} rocks, {} obstacles, {:.1} % of the occupancy grid occupied",
        lab.rocks().len(),
        lab.obstacles().len(),
        100.0 * lab.occupancy().occupied_fraction()
    )
    .runtime()?;
    writeln!(
        out,
        "wrote frame.png, mask.png, lab.png and truth.json to {}",
        args.out.display()
    )
    .runtime()?;
    Ok(())
}

/// Rocks per frame a labelled mask can hold (one byte per pixel, 0 for ground).
const MAX_LABELLED_ROCKS: usize = 255;

fn labelled_set(args: &LabelledSetArgs) -> Result<(), Failure> {
    use rand::{Rng as _, SeedableRng as _};
    let config = match &args.config {
        Some(path) => SimConfig::from_file(path).input()?,
        None => SimConfig::default(),
    };
    let mut lab = MarsLab::new(config, args.seed).input()?;
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))
        .runtime()?;
    // The poses have a stream of their own, so the lab's noise does not move them.
    let mut rng = planning::PlanRng::seed_from_u64(args.seed ^ 0x6c61_6265_6c6c_6564);
    let (w_m, h_m) = lab.arena_m();
    let progress = indicatif::ProgressBar::new(args.frames as u64);
    let (mut written, mut tries, mut skipped) = (0usize, 0usize, 0usize);
    let (mut rocks_total, mut whole_total) = (0usize, 0usize);
    while written < args.frames {
        tries += 1;
        if tries > args.frames.saturating_mul(200) {
            return Err(anyhow!(
                "found only {written} of {} poses where the rover fits and the camera sees no \
                 obstacle in {tries} tries",
                args.frames
            ))
            .runtime();
        }
        let pose = Pose2::new(
            rng.random_range(0.0..w_m),
            rng.random_range(0.0..h_m),
            rng.random_range(-std::f64::consts::PI..std::f64::consts::PI),
        );
        if lab.teleport(pose).is_err() {
            continue; // the rover does not fit there
        }
        let frame = match lab.capture() {
            Ok(f) => f,
            Err(hal::HalError::Timeout { .. }) => continue, // an injected dropped frame
            Err(e) => return Err(anyhow!("capturing a frame: {e}")).runtime(),
        };
        let Some(truth) = lab.last_frame_truth().cloned() else {
            return Err(anyhow!("no ground truth for the captured frame")).runtime();
        };
        // Walls, supports and large rocks are obstacles, not rocks of the network: a frame
        // showing one is not a fair test of rock segmentation.
        if truth.labels.contains(&simrover::OBSTACLE_LABEL) {
            skipped += 1;
            continue;
        }
        if truth.rocks.len() > MAX_LABELLED_ROCKS {
            return Err(anyhow!(
                "a frame shows {} rocks, more than a one-byte mask holds ({MAX_LABELLED_ROCKS})",
                truth.rocks.len()
            ))
            .runtime();
        }
        let name = format!("sim{written:03}");
        let (mask, rocks) = labelled_frame(&lab, &truth);
        rocks_total += truth.rocks.len();
        whole_total += truth.rocks.iter().filter(|seen| seen.whole).count();
        let write = || -> anyhow::Result<()> {
            let png = args.out.join(format!("{name}.png"));
            image::RgbImage::from_raw(frame.width, frame.height, frame.data.clone())
                .ok_or_else(|| anyhow!("frame of the wrong size"))?
                .save(&png)
                .with_context(|| format!("writing {}", png.display()))?;
            let mask_png = args.out.join(format!("{name}.mask.png"));
            mask.save(&mask_png)
                .with_context(|| format!("writing {}", mask_png.display()))?;
            let json = args.out.join(format!("{name}.rocks.json"));
            std::fs::write(
                &json,
                serde_json::to_string_pretty(&serde_json::json!({ "rocks": rocks }))?,
            )
            .with_context(|| format!("writing {}", json.display()))?;
            Ok(())
        };
        write().runtime()?;
        written += 1;
        progress.inc(1);
    }
    progress.finish_and_clear();
    writeln!(
        std::io::stdout().lock(),
        "{written} frames of the lab (seed {}) in {}: {rocks_total} rocks, {whole_total} wholly \
         in frame; {skipped} poses skipped for an obstacle in view",
        args.seed,
        args.out.display()
    )
    .runtime()?;
    Ok(())
}

/// A frame's rock mask (the frame's rocks numbered 1, 2, ... in the order of its truth) and the
/// true features and centre of each of them.
fn labelled_frame(
    lab: &MarsLab,
    truth: &simrover::FrameTruth,
) -> (image::GrayImage, Vec<serde_json::Value>) {
    // Frame labels are rock id + 1; the mask numbers the frame's rocks 1, 2, ...
    let label_of: std::collections::HashMap<u32, u8> = truth
        .rocks
        .iter()
        .enumerate()
        .map(|(k, r)| (r.id.0 + 1, k as u8 + 1))
        .collect();
    let mask = image::GrayImage::from_fn(truth.width, truth.height, |u, v| {
        let l = truth.labels[(v * truth.width + u) as usize];
        image::Luma([label_of.get(&l).copied().unwrap_or(0)])
    });
    // True features and centre of every rock in the frame; `perceive eval` measures a rock
    // the border cuts on its mask, and counts which rocks centred in the frame a mission
    // would register.
    let camera = lab.config().camera.model;
    let rocks: Vec<serde_json::Value> = truth
        .rocks
        .iter()
        .enumerate()
        .filter_map(|(k, seen)| lab.rock(seen.id).map(|rock| (k, seen, rock)))
        .map(|(k, seen, rock)| {
            let (u, v) = camera.world_to_pixel(truth.pose, rock.centre_m.0, rock.centre_m.1);
            serde_json::json!({
                "label": k + 1,
                "circularity": rock.features.circularity,
                "area_m2": rock.features.area_m2,
                "colour": rock.features.colour,
                "whole": seen.whole,
                "centre_px": [u, v],
            })
        })
        .collect();
    (mask, rocks)
}

fn truth_document(lab: &MarsLab, truth: &simrover::FrameTruth) -> serde_json::Value {
    let rocks: Vec<serde_json::Value> = truth
        .rocks
        .iter()
        .filter_map(|seen| lab.rock(seen.id).map(|rock| (seen, rock)))
        .map(|(seen, rock)| {
            serde_json::json!({
                "id": rock.id.0,
                "kind": rock.kind.name(),
                "modelled": rock.kind.network_state().is_some(),
                "centre_m": [rock.centre_m.0, rock.centre_m.1],
                "pixels": seen.pixels,
                "whole": seen.whole,
                "circularity": rock.features.circularity,
                "area_m2": rock.features.area_m2,
                "colour": rock.features.colour,
                "levels": {
                    "circularity": rock.levels.circularity.name(),
                    "size": rock.levels.size.name(),
                    "colour": rock.levels.colour.name(),
                },
                "location": rock.location.name(),
                "valuable": rock.valuable,
            })
        })
        .collect();
    let fractions = truth.location_fractions();
    serde_json::json!({
        "seed": lab.seed(),
        "pose": {"x_m": truth.pose.x_m, "y_m": truth.pose.y_m, "theta_rad": truth.pose.theta_rad},
        "uv_on": truth.uv_on,
        "width": truth.width,
        "height": truth.height,
        "location_fractions": {
            "desert": fractions[0], "volcanic": fractions[1], "riverbed": fractions[2]
        },
        "powder_pixels": {
            "low": truth.powder_pixels[0], "medium": truth.powder_pixels[1],
            "high": truth.powder_pixels[2]
        },
        "mean_powder_quantity": truth.mean_powder_quantity,
        "rocks": rocks,
    })
}

/// DejaVu Sans, shipped in `assets/fonts` with its licence.
const DEJAVU_SANS: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");

fn ensure_font() -> anyhow::Result<()> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED
        .get_or_init(|| register_font("sans-serif", FontStyle::Normal, DEJAVU_SANS).is_ok());
    if ok {
        Ok(())
    } else {
        Err(anyhow!("the embedded DejaVu Sans font could not be parsed"))
    }
}

/// The lab map with a legend strip under it.
fn write_lab_png(lab: &MarsLab, path: &Path) -> anyhow::Result<()> {
    ensure_font()?;
    let map = lab.lab_map(MAP_PX_PER_M);
    let (w, h) = (map.width(), map.height());
    let mut buffer = vec![255u8; (w * (h + LEGEND_PX) * 3) as usize];
    buffer[..map.as_raw().len()].copy_from_slice(map.as_raw());
    {
        let root = BitMapBackend::with_buffer(&mut buffer, (w, h + LEGEND_PX)).into_drawing_area();
        let font = ("sans-serif", 15).into_font().color(&BLACK);
        let rgb = |c: [u8; 3]| RGBColor(c[0], c[1], c[2]);
        let mut entries: Vec<(String, RGBColor, bool)> = Vec::new();
        for location in LocationType::ALL {
            entries.push((
                location.name().to_string(),
                rgb(location_colour(location)),
                true,
            ));
        }
        entries.push((
            "UV powder (larger: more)".to_string(),
            rgb(POWDER_COLOUR),
            true,
        ));
        for (kind, name) in [
            (ObstacleKind::Wall, "wall"),
            (ObstacleKind::Support, "support"),
            (ObstacleKind::LargeRock, "large rock"),
        ] {
            entries.push((name.to_string(), rgb(obstacle_colour(kind)), true));
        }
        for kind in RockKind::ALL {
            let suffix = if kind.network_state().is_none() {
                " (unmodelled)"
            } else {
                ""
            };
            entries.push((
                format!("{}{suffix}", kind.name()),
                rgb(rock_colour(kind)),
                true,
            ));
        }
        entries.push(("valuable rock".to_string(), RGBColor(255, 230, 0), false));
        entries.push(("camera".to_string(), rgb(footprint_colour(false)), false));
        entries.push((
            "camera + UV".to_string(),
            rgb(footprint_colour(true)),
            false,
        ));
        let column_px = 200i32;
        let per_row = (w as i32 / column_px).max(1);
        for (k, (label, colour, filled)) in entries.iter().enumerate() {
            let (col, row) = (k as i32 % per_row, k as i32 / per_row);
            let x = 10 + col * column_px;
            let y = h as i32 + 8 + row * 20;
            let swatch = [(x, y), (x + 14, y + 14)];
            if *filled {
                root.draw(&Rectangle::new(swatch, colour.filled()))?;
                root.draw(&Rectangle::new(swatch, BLACK.stroke_width(1)))?;
            } else {
                root.draw(&Rectangle::new(swatch, colour.stroke_width(3)))?;
            }
            root.draw(&Text::new(label.as_str(), (x + 20, y), font.clone()))?;
        }
        root.present()?;
    }
    let img = image::RgbImage::from_raw(w, h + LEGEND_PX, buffer)
        .ok_or_else(|| anyhow!("lab map buffer of the wrong size"))?;
    img.save(path)
        .with_context(|| format!("writing {}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn poses_parse_and_bad_ones_are_named() {
        let p = parse_pose("1.5, -2,0.5").unwrap();
        assert_eq!((p.x_m, p.y_m, p.theta_rad), (1.5, -2.0, 0.5));
        assert!(parse_pose("1,2")
            .unwrap_err()
            .to_string()
            .contains("X,Y,THETA"));
        assert!(parse_pose("1,2,x").unwrap_err().to_string().contains("`x`"));
        assert!(parse_pose("1,inf,0")
            .unwrap_err()
            .to_string()
            .contains("finite"));
    }
}
