//! `continuum perceive IMAGE` and `continuum perceive eval DIR`: the arm-camera perception on
//! image files, and its evaluation on a labelled set.

use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{anyhow, bail, Context as _};
use clap::{Args, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};
use perception::{
    camera_for, contact_sheet, read_frame, read_mask, render_overlay, rock_ground_positions,
    score_image, segmenter_for, summarise, uv_level, write_png, CameraModel, Classifier,
    EvalReport, LabelledImage, LabelledSet, PerceptionConfig, PerceptionError, Pose2,
    RockSegmenter, SheetRow, SlicConfig, TrainConfig,
};

use super::values::{count, gsd_mm, MAX_JOBS, MAX_RUNS};
use super::{read_settings, Failure, InputError as _, RuntimeError as _};

/// Ground sampling distance of the arm camera by default, millimetres per pixel: an 800-pixel-wide
/// camera with a 53-degree horizontal field of view about 40 cm above the ground sees a
/// footprint of 40 x 30 cm (the simulated Mars Lab's camera).
const DEFAULT_GSD_MM: f64 = 0.5;

/// `continuum perceive IMAGE [...]` or `continuum perceive eval DIR [...]`.
#[derive(Debug, Args)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct PerceiveArgs {
    #[command(subcommand)]
    command: Option<PerceiveCommand>,
    /// The arm-camera image (PNG, JPEG, ...; 8-bit colour).
    #[arg(required = true)]
    image: Option<PathBuf>,
    /// A frame of bare ground of the same size, the training image of the comparison (default:
    /// each image is compared with its own majority).
    #[arg(long, value_name = "GROUND_IMAGE")]
    ground: Option<PathBuf>,
    /// The image is UV-lit: report its blue-to-red ratio and UV level instead of rocks.
    #[arg(long)]
    uv: bool,
    /// Rover pose `X,Y,THETA` (metres, metres, radians) for rock positions in the world frame
    /// (default: positions relative to the footprint centre, x up the image, y to its left).
    #[arg(long, allow_hyphen_values = true, value_name = "X,Y,THETA")]
    pose: Option<String>,
    /// Print JSON instead of a table.
    #[arg(long)]
    json: bool,
    /// Output folder for the overlay picture.
    #[arg(long, default_value = "out/perceive")]
    out: PathBuf,
    #[command(flatten)]
    common: CommonArgs,
}

/// Settings shared by both forms.
#[derive(Debug, Args)]
pub(super) struct CommonArgs {
    /// Ground sampling distance of the camera, millimetres of ground per pixel (positive, at
    /// most 1000).
    #[arg(long, default_value_t = DEFAULT_GSD_MM, allow_negative_numbers = true, value_parser = gsd_mm)]
    pub(super) gsd_mm: f64,
    /// A TOML file with the keys of `perception::PerceptionConfig` (unknown keys are errors).
    #[arg(long)]
    config: Option<PathBuf>,
    /// Use the reference superpixels (OpenCV SLICO, 10 iterations) instead of the configured
    /// ones.
    #[arg(long)]
    reference: bool,
    /// Classify superpixels with this learned model (from `continuum perceive train`) instead
    /// of the configured classifier.
    #[arg(long, value_name = "MODEL_JSON")]
    model: Option<PathBuf>,
}

#[derive(Debug, Subcommand)]
enum PerceiveCommand {
    /// Evaluate on a labelled set (see docs/perception.md): pixel IoU, rock precision and recall,
    /// feature accuracy.
    Eval(EvalArgs),
    /// Train a superpixel classifier on labelled sets, with a k-fold held-out evaluation.
    Train(TrainArgs),
}

#[derive(Debug, Args)]
pub(super) struct TrainArgs {
    /// Labelled sets' folders (the layout of `perceive eval`).
    #[arg(required = true)]
    pub(super) dirs: Vec<PathBuf>,
    /// Where to write the model (JSON).
    #[arg(long)]
    pub(super) out: PathBuf,
    /// Folds of the held-out evaluation; frames whose names share their first run of digits
    /// (one sol, one scene) stay in one fold. 0 or 1 skips it.
    #[arg(long, default_value_t = 5, allow_negative_numbers = true, value_parser = count::<0, MAX_RUNS>)]
    pub(super) folds: usize,
    /// Boosting rounds, 1 to 5000.
    #[arg(long, default_value_t = TrainConfig::default().rounds, allow_negative_numbers = true, value_parser = count::<1, 5000>)]
    pub(super) rounds: usize,
    /// Depth of each tree, 1 to 12.
    #[arg(long, default_value_t = TrainConfig::default().depth, allow_negative_numbers = true, value_parser = count::<1, 12>)]
    pub(super) depth: usize,
    /// Worker threads for describing the frames and for the folds, 1 to 1024 (default: all
    /// cores). The model and the figures do not depend on it.
    #[arg(long, allow_negative_numbers = true, value_parser = count::<1, MAX_JOBS>)]
    pub(super) jobs: Option<usize>,
    #[command(flatten)]
    pub(super) common: CommonArgs,
}

#[derive(Debug, Args)]
struct EvalArgs {
    /// The labelled set's folder.
    dir: PathBuf,
    /// Print JSON instead of a table.
    #[arg(long)]
    json: bool,
    /// Output folder for eval.json.
    #[arg(long, default_value = "out/perceive-eval")]
    out: PathBuf,
    #[command(flatten)]
    common: CommonArgs,
}

/// Runs `continuum perceive`.
pub fn run(args: PerceiveArgs) -> Result<(), Failure> {
    match &args.command {
        Some(PerceiveCommand::Eval(eval_args)) => eval(eval_args),
        Some(PerceiveCommand::Train(train_args)) => super::train::train(train_args),
        None => perceive(&args),
    }
}

/// Perception errors are the input's fault, except OpenCV failing.
pub(super) fn classify<T>(result: Result<T, PerceptionError>) -> Result<T, Failure> {
    match result {
        Err(e @ PerceptionError::OpenCv { .. }) => Err(e).runtime(),
        other => other.input(),
    }
}

pub(super) fn load_config(common: &CommonArgs) -> Result<PerceptionConfig, Failure> {
    let mut config = match &common.config {
        Some(path) => read_settings::<PerceptionConfig>(path).input()?,
        None => PerceptionConfig::default(),
    };
    if common.reference {
        config.slic = SlicConfig::reference();
    }
    if let Some(model) = &common.model {
        config.classifier = Classifier::Learned;
        config.model = Some(model.clone());
    }
    config
        .validate()
        .with_context(|| match &common.config {
            Some(path) => format!("configuration {}", path.display()),
            None => "configuration".to_string(),
        })
        .input()?;
    Ok(config)
}

fn parse_pose(text: &str) -> anyhow::Result<Pose2> {
    let parts: Vec<&str> = text.split(',').map(str::trim).collect();
    if parts.len() != 3 {
        bail!("--pose: `{text}` is not X,Y,THETA");
    }
    let mut v = [0.0f64; 3];
    for (slot, part) in v.iter_mut().zip(&parts) {
        *slot = part
            .parse()
            .map_err(|_| anyhow!("--pose: `{part}` is not a number"))?;
        if !slot.is_finite() {
            bail!("--pose: `{part}` is not finite");
        }
    }
    Ok(Pose2::new(v[0], v[1], v[2]))
}

fn output_name(image: &Path, suffix: &str) -> String {
    let stem = image
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("image");
    format!("{stem}.{suffix}")
}

fn perceive(args: &PerceiveArgs) -> Result<(), Failure> {
    let image = args
        .image
        .as_deref()
        .ok_or_else(|| anyhow!("give an IMAGE, or `eval DIR`"))
        .input()?;
    let config = load_config(&args.common)?;
    let pose = args
        .pose
        .as_deref()
        .map(parse_pose)
        .transpose()
        .input()?
        .unwrap_or_default();
    let frame = classify(read_frame(image))?;
    let mut out = std::io::stdout().lock();
    if args.uv {
        let reading = classify(uv_level(&frame, &config.uv_thresholds))
            .map_err(|f| with_context(f, image))?;
        if args.json {
            let doc = serde_json::json!({
                "image": image.display().to_string(),
                "width": frame.width,
                "height": frame.height,
                "uv": reading,
            });
            writeln!(out, "{}", serde_json::to_string_pretty(&doc).runtime()?).runtime()?;
        } else {
            writeln!(
                out,
                "{}: blue-to-red ratio {:.4}, UV level {}",
                image.display(),
                reading.blue_to_red,
                reading.level
            )
            .runtime()?;
        }
        return Ok(());
    }
    let ground = match &args.ground {
        Some(path) => Some(classify(read_frame(path)).map_err(|f| with_context(f, path))?),
        None => None,
    };
    let segmenter = classify(RockSegmenter::new(config, ground.as_ref()))
        .map_err(|f| with_context(f, args.ground.as_deref().unwrap_or(image)))?;
    let camera = CameraModel {
        width: frame.width,
        height: frame.height,
        ground_sampling_m: args.common.gsd_mm * 1e-3,
        centre_x_m: 0.0,
        centre_y_m: 0.0,
    };
    let start = Instant::now();
    let seg = classify(segmenter.detect(&frame, &camera)).map_err(|f| with_context(f, image))?;
    let detect_ms = start.elapsed().as_secs_f64() * 1e3;
    let positions = rock_ground_positions(&seg.rocks, &camera, pose);
    let overlay = classify(render_overlay(&frame, &seg))?;
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))
        .runtime()?;
    let overlay_path = args.out.join(output_name(image, "overlay.png"));
    write_png(&overlay_path, &overlay)
        .with_context(|| format!("writing {}", overlay_path.display()))
        .runtime()?;
    let [ground_sp, rock_sp, shadow_sp] = seg.class_counts();
    if args.json {
        let rocks: Vec<serde_json::Value> = seg
            .rocks
            .iter()
            .zip(&positions)
            .map(|(r, p)| {
                serde_json::json!({
                    "centroid_px": [r.centroid_px.0, r.centroid_px.1],
                    "ground_m": [p.0, p.1],
                    "area_px": r.area_px,
                    "perimeter_px": r.perimeter_px,
                    "mask_bbox": r.mask_bbox,
                    "touches_border": r.touches_border,
                    "features": r.features,
                    "levels": r.levels,
                })
            })
            .collect();
        let doc = serde_json::json!({
            "image": image.display().to_string(),
            "width": frame.width,
            "height": frame.height,
            "ground_sampling_m": camera.ground_sampling_m,
            "superpixels": {
                "count": seg.superpixels.count,
                "ground": ground_sp,
                "rock": rock_sp,
                "shadow": shadow_sp,
            },
            "detect_ms": detect_ms,
            "rocks": rocks,
            "overlay": overlay_path.display().to_string(),
        });
        writeln!(out, "{}", serde_json::to_string_pretty(&doc).runtime()?).runtime()?;
        return Ok(());
    }
    writeln!(
        out,
        "{}: {}x{}, {} rock(s); {} superpixels ({ground_sp} ground, {rock_sp} rock, \
         {shadow_sp} shadow); {detect_ms:.1} ms",
        image.display(),
        frame.width,
        frame.height,
        seg.rocks.len(),
        seg.superpixels.count,
    )
    .runtime()?;
    if !seg.rocks.is_empty() {
        writeln!(
            out,
            "{:>3}  {:>16}  {:>18}  {:>8}  {:>6}  {:>6}  {:<7} {:<7} {:<7}",
            "#", "centroid px", "ground m", "area cm2", "circ", "colour", "Z1", "Z2", "Z3"
        )
        .runtime()?;
    }
    for (k, (r, p)) in seg.rocks.iter().zip(&positions).enumerate() {
        let cut = if r.touches_border {
            "  (cut by the edge)"
        } else {
            ""
        };
        writeln!(
            out,
            "{:>3}  {:>16}  {:>18}  {:>8.2}  {:>6.3}  {:>6.3}  {:<7} {:<7} {:<7}{cut}",
            k + 1,
            format!("({:.1}, {:.1})", r.centroid_px.0, r.centroid_px.1),
            format!("({:+.4}, {:+.4})", p.0, p.1),
            r.features.area_m2 * 1e4,
            r.features.circularity,
            r.features.colour,
            r.levels.circularity.name(),
            r.levels.size.name(),
            r.levels.colour.name(),
        )
        .runtime()?;
    }
    writeln!(out, "overlay: {}", overlay_path.display()).runtime()?;
    Ok(())
}

/// Names the file in an input failure's message.
pub(super) fn with_context(failure: Failure, path: &Path) -> Failure {
    let message = failure.error.to_string();
    if message.contains(&path.display().to_string()) {
        failure
    } else {
        Failure {
            code: failure.code,
            error: failure.error.context(path.display().to_string()),
        }
    }
}

fn eval(args: &EvalArgs) -> Result<(), Failure> {
    let config = load_config(&args.common)?;
    let set = classify(LabelledSet::open(&args.dir))?;
    let segmenter = classify(segmenter_for(&set, config))?;
    let gsd_m = args.common.gsd_mm * 1e-3;
    let bar = ProgressBar::new(set.images.len() as u64);
    bar.set_style(
        ProgressStyle::with_template("{elapsed_precise} [{bar:40}] {pos}/{len} images, eta {eta}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let mut scores = Vec::with_capacity(set.images.len());
    for image in &set.images {
        let score = classify(score_image(&segmenter, image, gsd_m))
            .map_err(|f| with_context(f, &image.image))?;
        scores.push(score);
        bar.inc(1);
    }
    bar.finish_and_clear();
    let report = summarise(scores);
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))
        .runtime()?;
    let json = serde_json::to_string_pretty(&report).runtime()?;
    let report_path = args.out.join("eval.json");
    std::fs::write(&report_path, &json)
        .with_context(|| format!("writing {}", report_path.display()))
        .runtime()?;
    let mut out = std::io::stdout().lock();
    if args.json {
        writeln!(out, "{json}").runtime()?;
        return Ok(());
    }
    writeln!(
        out,
        "{:<24} {:>6} {:>6} {:>6} {:>7} {:>9}",
        "image", "IoU", "rocks", "found", "matched", "time ms"
    )
    .runtime()?;
    for s in &report.images {
        writeln!(
            out,
            "{:<24} {:>6.3} {:>6} {:>6} {:>7} {:>9.1}",
            s.name,
            s.iou(),
            s.truth_rocks,
            s.detected_rocks,
            s.matched,
            s.detect_ms
        )
        .runtime()?;
    }
    let pct = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{:.1}%", 100.0 * v));
    writeln!(
        out,
        "pixel IoU {:.3} (mean per image {:.3}); rocks: precision {:.3}, recall {:.3}",
        report.pixel_iou, report.mean_image_iou, report.precision, report.recall
    )
    .runtime()?;
    writeln!(
        out,
        "feature accuracy over matched rocks: circularity {}, size {}, colour {}; {:.1} ms per image",
        pct(report.feature_accuracy.circularity),
        pct(report.feature_accuracy.size),
        pct(report.feature_accuracy.colour),
        report.mean_detect_ms
    )
    .runtime()?;
    let cam = &report.camera;
    writeln!(
        out,
        "camera model (for [mission.camera_model]): {:.2} whole rocks detected per frame; P(detected level | true level) of whole rocks, rows low/medium/high:",
        cam.detected_rocks_per_frame
    )
    .runtime()?;
    for (name, (rows, support)) in ["circularity", "size", "colour"]
        .iter()
        .zip(cam.confusion.iter().zip(&cam.support))
    {
        let text: Vec<String> = rows
            .iter()
            .zip(support)
            .map(|(r, n)| format!("[{:.3}, {:.3}, {:.3}] (n {n})", r[0], r[1], r[2]))
            .collect();
        writeln!(out, "  {name:<12} {}", text.join("  ")).runtime()?;
    }
    if let Some(detection) = &cam.detection {
        writeln!(
            out,
            "  P(registered | true level) of the labelled rocks centred in the frame, low/medium/high (for camera_model.detection):"
        )
        .runtime()?;
        for (name, (rates, support)) in ["circularity", "size", "colour"]
            .iter()
            .zip(detection.iter().zip(&cam.detection_support))
        {
            writeln!(
                out,
                "  {name:<12} [{:.3}, {:.3}, {:.3}] (n {}, {}, {})",
                rates[0], rates[1], rates[2], support[0], support[1], support[2]
            )
            .runtime()?;
        }
    }
    let fit = &report.fitted_thresholds;
    let fitted: Vec<String> = [
        ("circularity", fit.circularity),
        ("size_m2", fit.size_m2),
        ("colour", fit.colour),
    ]
    .iter()
    .filter_map(|(name, cut)| {
        cut.map(|c| {
            format!(
                "{name} = [{}, {}] ({} of {} misread; {} at the network's levels)",
                significant(c.thresholds[0]),
                significant(c.thresholds[1]),
                c.misread,
                c.rocks,
                c.misread_at_network_levels
            )
        })
    })
    .collect();
    if !fitted.is_empty() {
        writeln!(
            out,
            "calibrated thresholds over whole rocks (for [mission.perception.feature_thresholds]): {}",
            fitted.join("; ")
        )
        .runtime()?;
    }
    let sheet = write_contact_sheet(&segmenter, &set.images, &report, gsd_m, &args.out)?;
    let worst: Vec<String> = worst_first(&report)
        .iter()
        .take(5)
        .map(|&i| {
            let s = &report.images[i];
            format!("{} (IoU {:.3})", s.name, s.iou())
        })
        .collect();
    writeln!(out, "worst frames: {}", worst.join(", ")).runtime()?;
    writeln!(out, "report: {}", report_path.display()).runtime()?;
    writeln!(
        out,
        "contact sheet (worst and best frames): {}",
        sheet.display()
    )
    .runtime()?;
    Ok(())
}

/// Frame indices, lowest IoU first (ties by name).
fn worst_first(report: &EvalReport) -> Vec<usize> {
    let mut order: Vec<usize> = (0..report.images.len()).collect();
    order.sort_by(|&a, &b| {
        report.images[a]
            .iou()
            .total_cmp(&report.images[b].iou())
            .then_with(|| report.images[a].name.cmp(&report.images[b].name))
    });
    order
}

/// Writes `contact_sheet.png`: the four worst frames by IoU and the two best.
fn write_contact_sheet(
    segmenter: &RockSegmenter,
    images: &[LabelledImage],
    report: &EvalReport,
    gsd_m: f64,
    out: &Path,
) -> Result<PathBuf, Failure> {
    let order = worst_first(report);
    let mut picked: Vec<usize> = order.iter().take(4).copied().collect();
    for &i in order.iter().rev().take(2) {
        if !picked.contains(&i) {
            picked.push(i);
        }
    }
    let mut frames = Vec::new();
    for &i in &picked {
        let image = &images[i];
        let frame =
            classify(read_frame(&image.image)).map_err(|f| with_context(f, &image.image))?;
        let truth =
            classify(read_mask(&image.mask, &frame)).map_err(|f| with_context(f, &image.mask))?;
        let seg = classify(segmenter.detect(&frame, &camera_for(&frame, gsd_m)))
            .map_err(|f| with_context(f, &image.image))?;
        let caption = format!("{}  IoU {:.3}", image.name, report.images[i].iou());
        frames.push((frame, truth, seg.rock_mask(), caption));
    }
    let rows: Vec<SheetRow<'_>> = frames
        .iter()
        .map(|(frame, truth, detected, caption)| SheetRow {
            frame,
            truth,
            detected,
            caption,
        })
        .collect();
    let sheet = classify(contact_sheet(&rows, 320))?;
    let path = out.join("contact_sheet.png");
    classify(write_png(&path, &sheet)).map_err(|f| with_context(f, &path))?;
    Ok(path)
}

/// A value to four significant digits (areas in square metres are of order 1e-4).
fn significant(x: f64) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    let decimals = (3 - x.abs().log10().floor() as i32).max(0) as usize;
    format!("{x:.decimals$}")
}
