//! `continuum dataset info|export|eval|recover`: what a recorded run holds, its frames and poses
//! as files, the belief map rebuilt from its frames offline, and a killed or damaged recording
//! rewritten as a whole file.

use std::io::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{anyhow, Context as _};
use autonomy::mission::{MissionSetup, MissionSite};
use clap::{Args, Subcommand};
use datasets::msgs::RosMsg;
use datasets::{
    evaluate, export, read_log, CameraSettings, DatasetError, EvalReport, LogContents, LogInfo,
    Replay, Topics,
};
use knowledge::mars_network;
use simrover::LocationType;
use studies::mars::{MarsBelief, Sensor, LOCATION_TYPES};

use super::mission::{cell_beliefs, load, sensor_footprints};
use super::{Failure, InputError as _, RuntimeError as _};
use crate::report::{mission_map_png, MissionPicture, Track};

/// `continuum dataset ...`.
#[derive(Debug, Subcommand)]
pub enum DatasetCommand {
    /// Topics, message types, counts and duration of a recorded run.
    Info(InfoArgs),
    /// The frames as PNG files and the poses as CSV.
    Export(ExportArgs),
    /// Rebuild the belief map from the recorded frames (perception and belief update, no
    /// planning); metrics against the recorded ground truth when present; report.png.
    Eval(EvalArgs),
    /// Rewrite a killed (no summary) or damaged recording as a whole MCAP file with a summary
    /// and footer: every message that can be read intact, in whole chunks.
    Recover(RecoverArgs),
}

/// Topic names, for logs recorded on the physical rover with other names.
#[derive(Debug, Args)]
pub struct TopicArgs {
    /// Arm-camera topic (`sensor_msgs/msg/Image`).
    #[arg(long, default_value = "/arm_camera/image_raw")]
    image_topic: String,
    /// Pose topic (`geometry_msgs/msg/PoseStamped` or `nav_msgs/msg/Odometry`).
    #[arg(long, default_value = "/localization/pose")]
    pose_topic: String,
    /// UV lamp state topic (`std_msgs/msg/Bool`).
    #[arg(long, default_value = "/uv_lamp")]
    uv_topic: String,
}

impl TopicArgs {
    fn topics(&self) -> Topics {
        Topics {
            image: self.image_topic.clone(),
            pose: self.pose_topic.clone(),
            uv_lamp: self.uv_topic.clone(),
            ..Topics::default()
        }
    }
}

#[derive(Debug, Args)]
pub struct InfoArgs {
    /// The MCAP file.
    file: PathBuf,
    /// Print JSON instead of a table.
    #[arg(long)]
    json: bool,
}

#[derive(Debug, Args)]
pub struct ExportArgs {
    /// The MCAP file.
    file: PathBuf,
    /// Output folder (frames as frame_NNNNN.png, frames.csv, poses.csv).
    #[arg(long, default_value = "out/export")]
    out: PathBuf,
    #[command(flatten)]
    topics: TopicArgs,
}

#[derive(Debug, Args)]
pub struct EvalArgs {
    /// The MCAP file.
    file: PathBuf,
    /// Output folder (eval.json, report.png).
    #[arg(long, default_value = "out/dataset-eval")]
    out: PathBuf,
    /// The mission file the run used (`[mission]`: cell size, perception; defaults are
    /// embedded).
    #[arg(long)]
    config: Option<PathBuf>,
    /// Arena size `X,Y` in metres (each at most 1000), for logs that do not store it (ours do).
    #[arg(long, value_name = "X,Y")]
    arena: Option<String>,
    /// Ground sampling distance of the camera, millimetres per pixel (positive, at most 1000;
    /// overrides the log's).
    #[arg(long, allow_negative_numbers = true, value_parser = super::values::gsd_mm)]
    gsd_mm: Option<f64>,
    /// The camera's height above the ground, metres: with a calibrated `camera_info` beside the
    /// image topic, the ground sampling is this over its focal length.
    #[arg(long, value_name = "H", allow_negative_numbers = true)]
    camera_height_m: Option<f64>,
    /// The camera footprint's centre in the rover's body frame `X,Y` (forward, left), metres
    /// (overrides the log's; default 0.5,0).
    #[arg(long, value_name = "X,Y", allow_hyphen_values = true)]
    camera_centre: Option<String>,
    #[command(flatten)]
    topics: TopicArgs,
}

#[derive(Debug, Args)]
pub struct RecoverArgs {
    /// The recording to recover (read only).
    input: PathBuf,
    /// The whole file to write (not the input).
    output: PathBuf,
}

/// Runs a dataset command.
pub fn run(cmd: DatasetCommand) -> Result<(), Failure> {
    match cmd {
        DatasetCommand::Info(args) => info(&args),
        DatasetCommand::Export(args) => export_cmd(&args),
        DatasetCommand::Eval(args) => eval(&args),
        DatasetCommand::Recover(args) => recover(&args),
    }
}

/// Reads a log; damage after some messages is a warning here, and an error once the command's
/// results are written ([`partial`]) if it may have cost messages.
fn open(path: &Path) -> Result<LogContents, Failure> {
    let contents = match read_log(path) {
        Ok(contents) => contents,
        Err(e @ DatasetError::Inconsistent { .. }) => {
            return Err(anyhow!(
                "{e}; `continuum dataset recover {} OUT.mcap` rewrites it from what can be read",
                path.display()
            ))
            .input()
        }
        Err(e) => return Err(e).input(),
    };
    if let Some(damage) = &contents.damage {
        #[allow(clippy::print_stderr)]
        {
            eprintln!(
                "warning: {damage}; using the {} messages that could be read",
                contents.messages.len()
            );
        }
    }
    Ok(contents)
}

/// A log whose damage may have cost messages gives its results from what could be read, and
/// then the damage is an error (exit code 2), so a script cannot mistake part of a run for all
/// of it. Damage past the data section (a lost summary or footer) stays a warning.
fn partial(path: &Path, contents: &LogContents) -> Result<(), Failure> {
    let messages = contents.messages.len();
    match contents
        .damage
        .as_ref()
        .filter(|_| contents.messages_missing)
    {
        None => Ok(()),
        Some(damage) => Err(anyhow!(
            "{damage}: the results above come from the {messages} messages that could be read, \
             not the whole log; `continuum dataset recover {} OUT.mcap` rewrites them as a whole \
             file",
            path.display()
        ))
        .input(),
    }
}

fn info(args: &InfoArgs) -> Result<(), Failure> {
    let contents = open(&args.file)?;
    let info = LogInfo::of(&contents);
    let mut out = std::io::stdout().lock();
    if args.json {
        let doc = serde_json::json!({
            "file": args.file.display().to_string(),
            "messages": info.messages,
            "start_s": info.start_s,
            "end_s": info.end_s,
            "duration_s": info.duration_s(),
            "damaged": contents.damage.as_ref().map(ToString::to_string),
            "topics": info.topics.iter().map(|t| serde_json::json!({
                "topic": t.topic, "type": t.schema, "count": t.count,
                "first_s": t.first_s, "last_s": t.last_s,
            })).collect::<Vec<_>>(),
        });
        writeln!(out, "{}", serde_json::to_string_pretty(&doc).runtime()?).runtime()?;
        drop(out);
        return partial(&args.file, &contents);
    }
    writeln!(
        out,
        "{}: {} messages over {:.1} s",
        args.file.display(),
        info.messages,
        info.duration_s()
    )
    .runtime()?;
    writeln!(
        out,
        "{:<36} {:<32} {:>7} {:>9}",
        "topic", "type", "count", "rate Hz"
    )
    .runtime()?;
    for t in &info.topics {
        let span = t.last_s - t.first_s;
        let rate = if span > 0.0 && t.count > 1 {
            format!("{:.2}", (t.count - 1) as f64 / span)
        } else {
            "-".to_string()
        };
        writeln!(
            out,
            "{:<36} {:<32} {:>7} {:>9}",
            t.topic, t.schema, t.count, rate
        )
        .runtime()?;
    }
    drop(out);
    partial(&args.file, &contents)
}

fn export_cmd(args: &ExportArgs) -> Result<(), Failure> {
    let contents = open(&args.file)?;
    let summary = export(&contents, &args.topics.topics(), &args.out).runtime()?;
    let mut out = std::io::stdout().lock();
    writeln!(
        out,
        "{} frames and {} poses written to {} (frames.csv, poses.csv)",
        summary.frames,
        summary.poses,
        args.out.display()
    )
    .runtime()?;
    for p in &summary.problems {
        writeln!(out, "skipped: {p}").runtime()?;
    }
    drop(out);
    partial(&args.file, &contents)
}

fn recover(args: &RecoverArgs) -> Result<(), Failure> {
    let report = datasets::recover(&args.input, &args.output).map_err(|e| Failure {
        // Writing the output is what failed while running; anything else is the input's fault.
        code: if matches!(e, DatasetError::Write { .. }) {
            1
        } else {
            2
        },
        error: e.into(),
    })?;
    writeln!(
        std::io::stdout().lock(),
        "{} -> {}: {report}",
        args.input.display(),
        args.output.display()
    )
    .runtime()
}

/// Two numbers `X,Y`.
fn parse_pair(flag: &str, text: &str) -> anyhow::Result<(f64, f64)> {
    let parts: Vec<f64> = text
        .split(',')
        .map(|p| p.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|_| anyhow!("{flag}: `{text}` is not X,Y"))?;
    match parts[..] {
        [x, y] if x.is_finite() && y.is_finite() => Ok((x, y)),
        _ => Err(anyhow!("{flag}: `{text}` is not two numbers X,Y")),
    }
}

fn parse_arena(text: &str) -> anyhow::Result<(f64, f64)> {
    match parse_pair("--arena", text)? {
        // The lab's own limit on its arena (`[sim.arena]`).
        (x, y) if x > 0.0 && y > 0.0 && x <= 1000.0 && y <= 1000.0 => Ok((x, y)),
        _ => Err(anyhow!(
            "--arena: `{text}` is not two positive sizes X,Y of at most 1000 m"
        )),
    }
}

/// The camera flags of `dataset eval`, checked; the default footprint centre is the simulated
/// camera's (also the `[ros2.camera]` default).
fn camera_settings(args: &EvalArgs) -> anyhow::Result<CameraSettings> {
    let positive = |flag: &str, v: Option<f64>| match v {
        Some(v) if !(v.is_finite() && v > 0.0) => {
            Err(anyhow!("{flag} must be a positive number, not {v}"))
        }
        v => Ok(v),
    };
    let sim = simrover::SimConfig::default().camera;
    Ok(CameraSettings {
        ground_sampling_m: positive("--gsd-mm", args.gsd_mm)?.map(|g| g * 1e-3),
        height_above_ground_m: positive("--camera-height-m", args.camera_height_m)?,
        centre_m: args
            .camera_centre
            .as_deref()
            .map(|t| parse_pair("--camera-centre", t))
            .transpose()?,
        default_centre_m: (sim.centre_x_m, sim.centre_y_m),
    })
}

/// The last recorded ground truth, if the log holds one of the map's size.
fn ground_truth(
    contents: &LogContents,
    topics: &Topics,
    cells: usize,
) -> Option<Vec<Option<usize>>> {
    contents
        .messages
        .iter()
        .rev()
        .filter(|m| m.topic == topics.ground_truth)
        .find_map(|m| match m.decode() {
            Ok(RosMsg::OccupancyGrid(g)) if g.data.len() == cells => Some(
                g.data
                    .iter()
                    .map(|&v| usize::try_from(v).ok().filter(|&v| v < LOCATION_TYPES))
                    .collect(),
            ),
            _ => None,
        })
}

fn eval(args: &EvalArgs) -> Result<(), Failure> {
    // Flags before files: a bad value is refused without reading anything.
    let arena_flag = args.arena.as_deref().map(parse_arena).transpose().input()?;
    let settings = camera_settings(args).input()?;
    let file = load(args.config.as_deref()).input()?;
    let contents = open(&args.file)?;
    let topics = args.topics.topics();
    let mut replay = match Replay::from_contents(&contents, &topics, &settings) {
        Err(e @ DatasetError::Camera { .. }) => {
            return Err(anyhow!(
                "{e}; give --gsd-mm G, or --camera-height-m H with a calibrated camera_info"
            ))
            .input()
        }
        replay => replay.input()?,
    };
    let arena = match (arena_flag, replay.arena_m()) {
        (Some(a), _) => a,
        (None, Some(a)) => a,
        (None, None) => {
            return Err(anyhow!(
                "{}: the log does not store the arena's size; give --arena X,Y",
                args.file.display()
            ))
            .input()
        }
    };
    // Offline there is no driving: the site is the open arena, the camera the log's.
    let camera = hal::ArmCamera::model(&replay);
    let site = MissionSite::open(arena).input()?;
    let net = mars_network().runtime()?;
    let setup = MissionSetup::for_rover(file.mission.clone(), &net, site, &replay, None)
        .with_context(|| format!("setting up the evaluation of {}", args.file.display()))
        .input()?;
    let report = evaluate(&mut replay, &setup);
    let cells = report.belief.grid() * report.belief.rows();
    let truth = ground_truth(&contents, &topics, cells);
    let recognition = truth
        .as_ref()
        .map(|truth| report.belief.recognition_of(truth.iter().copied()));
    let accuracy = truth
        .as_ref()
        .map(|truth| map_accuracy(&report.belief, truth));
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))
        .runtime()?;
    let cameras = report
        .steps
        .iter()
        .filter(|s| s.sensor == Sensor::Camera)
        .count();
    let doc = serde_json::json!({
        "file": args.file.display().to_string(),
        "frames": report.steps.len(),
        "camera_frames": cameras,
        "uv_frames": report.steps.len() - cameras,
        "frames_used": report.frames_used(),
        "rocks_registered": report.rocks_registered,
        "info_gain_nats": report.info_gain(),
        "recognition": recognition,
        "map_accuracy": accuracy,
        "camera": {
            "width": camera.width, "height": camera.height,
            "ground_sampling_m": camera.ground_sampling_m,
            "centre_m": [camera.centre_x_m, camera.centre_y_m],
            "ground_sampling_from": replay.camera_origin().ground_sampling.name(),
            "centre_from": replay.camera_origin().centre.name(),
        },
        "problems": replay.problems().iter().map(ToString::to_string).collect::<Vec<_>>(),
        "wall_s": report.wall_s,
        "steps": report.steps.iter().map(|s| serde_json::json!({
            "stamp_s": s.stamp_s,
            "sensor": match s.sensor { Sensor::Camera => "camera", Sensor::Uv => "uv" },
            "pose": s.pose.map(|p| [p.x_m, p.y_m, p.theta_rad]),
            "rocks": s.rocks, "uv_level": s.uv_level, "used": s.used, "note": s.note.as_ref().map(ToString::to_string),
        })).collect::<Vec<_>>(),
    });
    let json_path = args.out.join("eval.json");
    std::fs::write(&json_path, serde_json::to_string_pretty(&doc).runtime()?)
        .with_context(|| format!("writing {}", json_path.display()))
        .runtime()?;
    let poses: Vec<_> = report
        .steps
        .iter()
        .filter_map(|s| s.pose.map(|p| (p, s.sensor == Sensor::Uv)))
        .collect();
    let picture = MissionPicture {
        arena_m: arena,
        cell_m: file.mission.cell_size_m,
        grid_width: report.belief.grid(),
        truth: truth.clone().unwrap_or_else(|| vec![None; cells]),
        belief: cell_beliefs(&report.belief),
        type_names: LocationType::ALL.map(|t| t.name().to_string()),
        obstacles: Vec::new(),
        track: Track {
            path: poses.iter().map(|(p, _)| (p.x_m, p.y_m)).collect(),
            footprints: sensor_footprints(&camera, poses.iter().copied()),
            rocks: Vec::new(),
        },
        title: format!(
            "offline evaluation of {}: {} of {} frames used, {:.1} nats",
            args.file
                .file_name()
                .map_or_else(String::new, |n| n.to_string_lossy().into_owned()),
            report.frames_used(),
            report.steps.len(),
            report.info_gain()
        ),
    };
    mission_map_png(&args.out.join("report.png"), &picture).runtime()?;
    print_eval(args, &report, &camera, &replay, recognition.zip(accuracy)).runtime()?;
    partial(&args.file, &contents)
}

/// The share of the cells with a recorded type whose most likely type is the true one.
fn map_accuracy(belief: &MarsBelief, truth: &[Option<usize>]) -> f64 {
    let (mut right, mut n) = (0usize, 0usize);
    for (i, t) in truth.iter().enumerate() {
        if let Some(t) = *t {
            let p = belief.probabilities(i);
            let best = (0..p.len())
                .max_by(|&a, &b| p[a].total_cmp(&p[b]))
                .unwrap_or(0);
            right += usize::from(best == t);
            n += 1;
        }
    }
    right as f64 / n.max(1) as f64
}

/// What `dataset eval` prints: the frames, the camera, what was learned and, with recorded
/// ground truth, the recognition score and map accuracy (`scores`).
fn print_eval(
    args: &EvalArgs,
    report: &EvalReport,
    camera: &hal::CameraModel,
    replay: &Replay,
    scores: Option<(f64, f64)>,
) -> anyhow::Result<()> {
    let cameras = report
        .steps
        .iter()
        .filter(|s| s.sensor == Sensor::Camera)
        .count();
    let mut out = std::io::stdout().lock();
    writeln!(
        out,
        "{}: {} frames ({} camera, {} UV), {} used; {} rocks registered",
        args.file.display(),
        report.steps.len(),
        cameras,
        report.steps.len() - cameras,
        report.frames_used(),
        report.rocks_registered
    )?;
    let origin = replay.camera_origin();
    writeln!(
        out,
        "camera: {}x{}, {:.3} mm per pixel ({}), footprint centre {:.3}, {:.3} m ({})",
        camera.width,
        camera.height,
        camera.ground_sampling_m * 1e3,
        origin.ground_sampling.name(),
        camera.centre_x_m,
        camera.centre_y_m,
        origin.centre.name()
    )?;
    writeln!(
        out,
        "learned: {:.2} nats of information",
        report.info_gain()
    )?;
    match scores {
        Some((r, a)) => writeln!(
            out,
            "against the recorded ground truth: recognition score {r:.4}, most likely type right in {:.1}% of cells",
            100.0 * a
        )
        ?,
        _ => writeln!(out, "no ground truth in the log: no metrics")?,
    }
    for p in replay.problems() {
        writeln!(out, "skipped: {p}")?;
    }
    writeln!(
        out,
        "results in {} (eval.json, report.png)",
        args.out.display()
    )?;
    Ok(())
}
