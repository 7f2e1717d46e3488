//! `continuum mission`: one closed-loop mission in the simulated Mars Lab, and what the rover
//! command and `experiment marslab` (`lab_experiment.rs`) share with it: loading the mission
//! file, flying a mission, its scores and pictures.

use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{anyhow, Context as _};
use autonomy::mission::{run_mission_observed, MissionEnd, MissionLog, MissionSetup, StepRecord};
use clap::Args;
use datasets::{Recorder, RecorderOptions, RecordingStats};
use hal::{ArmCamera as _, Pose2};
use marslab::LabMission;
use planning::derive_seed;
use simrover::LocationType;
use studies::mars::{MarsBelief, MarsPolicy, PolicyKind, Sensor, LOCATION_TYPES};

use super::values::count;
use super::{read_settings, write_settings, Failure, InputError as _, RuntimeError as _};
use crate::report::{
    mission_map_png, timeline_gif, timeline_png, BeliefSnapshot, MissionPicture, Track,
};
use autonomy::mission::MissionConfig;
use planning::MAX_THREADS;

pub use marslab::MissionFile;

/// Reads a mission file over the embedded defaults (a key left out keeps its default value, even
/// inside a table the file gives); unknown keys name the file.
pub(super) fn load(path: Option<&Path>) -> anyhow::Result<MissionFile> {
    let Some(path) = path else {
        return Ok(MissionFile::default());
    };
    let file: MissionFile = read_settings(path)?;
    file.validate()
        .with_context(|| format!("configuration {}", path.display()))?;
    Ok(file)
}

/// `--threads` over the mission's planner settings, checked with the rest of them (a horizon
/// from the file and more than one tree cannot go together).
pub(super) fn with_threads(
    mut mission: MissionConfig,
    threads: Option<usize>,
) -> anyhow::Result<MissionConfig> {
    if let Some(t) = threads {
        mission.imcts.threads = t;
        mission.validate().context("--threads")?;
    }
    Ok(mission)
}

#[derive(Debug, Args)]
pub struct MissionArgs {
    /// The planner: imcts (informed MCTS), mcts (the paper's), greedy, random or fixed.
    #[arg(long, default_value = "imcts")]
    policy: String,
    /// Seed of the lab, the start pose, the sensor noise and the planner.
    #[arg(long, default_value_t = 1, allow_negative_numbers = true)]
    seed: u64,
    /// A TOML mission file with `[mission]` and `[sim]` tables (defaults are embedded).
    #[arg(long)]
    config: Option<PathBuf>,
    /// Output folder.
    #[arg(long, default_value = "out/mission")]
    out: PathBuf,
    /// Do not record the run to `OUT/mission.mcap`.
    #[arg(long)]
    no_record: bool,
    /// Replay trial N of `experiment marslab --seed SEED`: its start pose, noise and planner seed
    /// (the lab is the seed's).
    #[arg(long, value_name = "N")]
    trial: Option<usize>,
    /// Search trees per informed-MCTS decision, one per thread, 1 to 256 (overrides
    /// `mission.imcts.threads`; each tree searches a share of the first actions: decision 0008).
    #[arg(long, allow_negative_numbers = true, value_parser = count::<1, MAX_THREADS>)]
    threads: Option<usize>,
}

pub(super) fn parse_policy(name: &str) -> anyhow::Result<PolicyKind> {
    PolicyKind::parse(name.trim()).ok_or_else(|| {
        anyhow!(
            "unknown policy `{}` (known: random, fixed, greedy, mcts, imcts)",
            name.trim()
        )
    })
}

/// One mission's outcome with its ground-truth scores.
pub(super) struct Outcome {
    pub(super) log: MissionLog,
    pub(super) recognition: f64,
    /// Recognition over the cells the rover can reach from its start.
    pub(super) recognition_reachable: f64,
    /// The share of the lab's cells (with a known type) the rover can reach.
    pub(super) reachable_share: f64,
    pub(super) collisions: usize,
    truth: Vec<Option<usize>>,
    start: Pose2,
    /// What the recording holds, or why it failed (when recording).
    recording: RecordingOutcome,
    /// The belief after every action that observed or failed to.
    history: Vec<BeliefSnapshot>,
    /// The lab's a-priori occupancy map, arena and camera, for the mission's pictures.
    occupancy: hal::OccupancyGrid,
    arena_m: (f64, f64),
    camera: hal::CameraModel,
}

impl Outcome {
    /// What the mission's pictures are drawn from, on location cells of `cell_m`.
    pub(super) fn picture_parts(&self, cell_m: f64) -> PictureParts<'_> {
        PictureParts {
            occupancy: &self.occupancy,
            arena_m: self.arena_m,
            cell_m,
            camera: &self.camera,
            start: (self.start.x_m, self.start.y_m),
            log: &self.log,
            truth: &self.truth,
            history: &self.history,
        }
    }
}

/// The fields of `summary.json` that every mission writes of its log, in this order: the
/// budget, what was spent, how it ended, the actions by sensor, the rocks registered and the
/// information gained.
pub(super) fn log_fields(
    log: &MissionLog,
    budget: u32,
) -> serde_json::Map<String, serde_json::Value> {
    let (cameras, uvs) = sensor_counts(log);
    let positions: Vec<[f64; 2]> = log.rock_positions.iter().map(|&(x, y)| [x, y]).collect();
    let mut m = serde_json::Map::new();
    m.insert("budget".into(), budget.into());
    m.insert("spent".into(), log.spent.into());
    m.insert("end".into(), end_text(&log.end).into());
    m.insert("actions".into(), log.steps.len().into());
    m.insert("camera_actions".into(), cameras.into());
    m.insert("uv_actions".into(), uvs.into());
    m.insert("rocks_registered".into(), log.rocks_known.into());
    m.insert("rock_positions_m".into(), serde_json::json!(positions));
    m.insert("info_gain_nats".into(), log.info_gain().into());
    m
}

/// A summary document: the fields of `head`, then the log's, then those of `tail` (`head` and
/// `tail` are JSON objects).
pub(super) fn summary_doc(
    head: serde_json::Value,
    log: serde_json::Map<String, serde_json::Value>,
    tail: serde_json::Value,
) -> serde_json::Value {
    let object = |v: serde_json::Value| match v {
        serde_json::Value::Object(m) => m,
        _ => serde_json::Map::new(),
    };
    let mut doc = object(head);
    doc.extend(log);
    doc.extend(object(tail));
    serde_json::Value::Object(doc)
}

/// Actions of a mission with the camera and with the UV lamp.
pub(super) fn sensor_counts(log: &MissionLog) -> (usize, usize) {
    let cameras = log
        .steps
        .iter()
        .filter(|s| s.action.sensor == Sensor::Camera)
        .count();
    (cameras, log.steps.len() - cameras)
}

/// One action of a mission as JSON, as summaries list it.
pub(super) fn step_json(step: &StepRecord) -> serde_json::Value {
    serde_json::json!({
        "motion": step.action.motion.name(),
        "sensor": match step.action.sensor { Sensor::Camera => "camera", Sensor::Uv => "uv" },
        "pose": [step.observed_from.x_m, step.observed_from.y_m, step.observed_from.theta_rad],
        "rocks": step.rocks,
        "uv_level": step.uv_level,
        "remaining": step.remaining,
        "note": step.note.as_ref().map(ToString::to_string),
    })
}

/// The JSON text of one decision, as recorded on the decision topic: its step, numbered.
fn decision_json(step: &StepRecord, index: usize) -> String {
    let mut doc = step_json(step);
    doc["step"] = serde_json::json!(index);
    doc.to_string()
}

/// One belief map per location type of the network: `P(L = k)` in percent, row-major from the
/// map origin.
fn belief_layers(belief: &MarsBelief, cells: usize) -> Vec<Vec<i8>> {
    (0..LOCATION_TYPES)
        .map(|k| {
            (0..cells)
                .map(|i| {
                    (belief.probabilities(i)[k] * 100.0)
                        .round()
                        .clamp(0.0, 100.0) as i8
                })
                .collect()
        })
        .collect()
}

/// Builds the lab and the mission and puts the lab's rover at a random safe start, drawn from
/// `trial_seed` (the same start for every policy, and for `sim-bridge` and `rover`).
pub(super) fn prepare(
    file: &MissionFile,
    lab_seed: u64,
    trial_seed: u64,
) -> Result<LabMission, marslab::LabError> {
    LabMission::prepare(&file.mission, &file.sim, lab_seed, trial_seed)
}

/// The mean belief in the true type over the cells whose type is known.
pub(super) fn recognition(log: &MissionLog, truth: &[Option<usize>]) -> f64 {
    log.belief.recognition_of(truth.iter().copied())
}

/// The recognition score of a belief that knows nothing: one over the number of location types.
pub(super) const UNIFORM_RECOGNITION: f64 = 1.0 / LOCATION_TYPES as f64;

/// What a recording holds, or why it failed.
pub(super) type RecordingOutcome = Option<Result<RecordingStats, String>>;

/// What a mission run hands out after every action: the rover, the belief and its layers (one
/// occupancy-grid layer per location type, in percent).
pub(super) type Publish<'a, R> = dyn FnMut(&mut R, &MarsBelief, &[Vec<i8>]) + 'a;

/// Runs the mission on `rover`, recording it to `record` if given; `publish` receives the
/// belief and its layers after every action (a ROS 2 rover publishes them).
pub(super) fn run_recorded<R: hal::Rover>(
    mut rover: R,
    setup: &MissionSetup,
    planner: &mut MarsPolicy,
    truth: &[Option<usize>],
    record: Option<&Path>,
    arena_m: (f64, f64),
    publish: &mut Publish<'_, R>,
) -> anyhow::Result<(R, MissionLog, RecordingOutcome)> {
    let g = setup.setting.config.grid_cells;
    let rows = setup.setting.config.rows();
    let cell = setup.config.cell_size_m;
    let cells = setup.setting.config.cells();
    let Some(path) = record else {
        let log = run_mission_observed(&mut rover, setup, planner, &mut |rover, _, belief| {
            publish(rover, belief, &belief_layers(belief, cells));
        });
        return Ok((rover, log, None));
    };
    let options = RecorderOptions {
        arena_m: Some(arena_m),
        ..RecorderOptions::default()
    };
    let mut rover = Recorder::create(path, rover, options)?;
    let (w, h) = (g as u32, rows as u32);
    let types: Vec<i8> = truth.iter().map(|t| t.map_or(-1, |t| t as i8)).collect();
    let now = hal::Clock::now_s(&rover);
    // A failed write stops the recording, never the mission: finish() reports it.
    let _ = rover.log_ground_truth(now, w, h, cell, &types);
    let mut index = 0;
    let log = run_mission_observed(
        &mut rover,
        setup,
        planner,
        &mut |rover: &mut Recorder<R>, step, belief| {
            let now = hal::Clock::now_s(rover);
            let _ = rover.log_decision(now, &decision_json(step, index));
            let layers = belief_layers(belief, cells);
            for (k, layer) in layers.iter().enumerate() {
                let name = format!("location_type_{k}");
                let _ = rover.log_belief(now, &name, w, h, cell, layer);
            }
            publish(rover.inner_mut(), belief, &layers);
            // On disk before the next decision: a crash while planning loses nothing.
            let _ = rover.flush();
            index += 1;
        },
    );
    let (back, recording) = rover.finish();
    Ok((back, log, Some(recording.map_err(|e| e.to_string()))))
}

/// Builds the lab and the mission, puts the rover at a random safe start and runs the mission.
/// A lab or mission that cannot be built is bad input (exit code 2); a failure while running,
/// such as a recording that cannot be written, is exit code 1.
pub(super) fn fly(
    file: &MissionFile,
    policy: PolicyKind,
    lab_seed: u64,
    trial_seed: u64,
    record: Option<&Path>,
) -> Result<Outcome, Failure> {
    let LabMission {
        lab,
        setup,
        start,
        truth,
    } = prepare(file, lab_seed, trial_seed).input()?;
    let mut planner = MarsPolicy::new(policy, &setup.setting, derive_seed(trial_seed, &[22]));
    let reachable = setup
        .nearest_safe_pose(start)
        .map(|p| setup.setting.reachable_cells(p))
        .unwrap_or_else(|| vec![false; truth.len()]);
    let arena = lab.arena_m();
    let initial_entropy = setup.setting.prior_belief().total_entropy();
    let snapshot = |belief: &MarsBelief, actions: usize| {
        belief_snapshot(belief, actions, initial_entropy, &truth)
    };
    let mut history = Vec::new();
    let (lab, log, recording) = run_recorded(
        lab,
        &setup,
        &mut planner,
        &truth,
        record,
        arena,
        &mut |_, belief, _| history.push(snapshot(belief, history.len() + 1)),
    )
    .runtime()?;
    // An action that ended the mission with a hardware failure got no callback: the belief it
    // left is the final one.
    if history.len() < log.steps.len() {
        history.push(snapshot(&log.belief, log.steps.len()));
    }
    let known = truth.iter().filter(|t| t.is_some()).count().max(1);
    let reachable_known = truth
        .iter()
        .zip(&reachable)
        .filter(|(t, r)| t.is_some() && **r)
        .count();
    Ok(Outcome {
        recognition: recognition(&log, &truth),
        recognition_reachable: log.belief.recognition_of(
            truth
                .iter()
                .zip(&reachable)
                .map(|(t, &reach)| t.filter(|_| reach)),
        ),
        reachable_share: reachable_known as f64 / known as f64,
        collisions: lab.collisions(),
        truth,
        start,
        log,
        recording,
        history,
        occupancy: lab.occupancy().clone(),
        arena_m: arena,
        camera: lab.model(),
    })
}

pub(super) fn end_text(end: &MissionEnd) -> String {
    match end {
        MissionEnd::BudgetSpent => "budget spent".to_string(),
        MissionEnd::NoFeasibleAction => "no safe action left".to_string(),
        MissionEnd::HalFailure(e) => format!("hardware failure: {e}"),
    }
}

/// The ground corners of the camera's footprint from each pose, with whether the UV lamp was on.
pub(super) fn sensor_footprints(
    cam: &hal::CameraModel,
    poses: impl Iterator<Item = (Pose2, bool)>,
) -> Vec<([(f64, f64); 4], bool)> {
    let (w, h) = (f64::from(cam.width), f64::from(cam.height));
    poses
        .map(|(p, uv)| {
            let corners =
                [(0.0, 0.0), (w, 0.0), (w, h), (0.0, h)].map(|(u, v)| cam.pixel_to_world(p, u, v));
            (corners, uv)
        })
        .collect()
}

/// What a mission's pictures are drawn from: the site's occupancy map, the camera that drew the
/// footprints, where the mission started, its log, the true types (None where unknown) and the
/// belief after every action.
pub(super) struct PictureParts<'a> {
    pub occupancy: &'a hal::OccupancyGrid,
    pub arena_m: (f64, f64),
    pub cell_m: f64,
    pub camera: &'a hal::CameraModel,
    pub start: (f64, f64),
    pub log: &'a MissionLog,
    pub truth: &'a [Option<usize>],
    pub history: &'a [BeliefSnapshot],
}

/// The mission's title line: planner, seed, gain, recognition (when the truth is known) and the
/// sensor counts.
pub(super) fn picture_title(
    policy: PolicyKind,
    seed: u64,
    log: &MissionLog,
    truth: &[Option<usize>],
) -> String {
    let (cameras, uvs) = sensor_counts(log);
    let score = if truth.iter().any(Option::is_some) {
        let r = recognition(log, truth);
        format!(
            ", recognition {r:.3} ({:+.3} over uniform)",
            r - UNIFORM_RECOGNITION
        )
    } else {
        String::new()
    };
    format!(
        "{} mission, seed {seed}: {:.1} nats{score}, {cameras} camera + {uvs} UV actions",
        policy.name(),
        log.info_gain(),
    )
}

/// The occupied cells of an occupancy map as squares (x, y, side), metres.
fn obstacle_squares(occ: &hal::OccupancyGrid) -> Vec<(f64, f64, f64)> {
    let mut obstacles = Vec::new();
    for row in 0..occ.height {
        for col in 0..occ.width {
            if occ.is_occupied(col, row) {
                let (x, y) = occ.cell_centre(col, row);
                let h = occ.resolution_m / 2.0;
                obstacles.push((x - h, y - h, occ.resolution_m));
            }
        }
    }
    obstacles
}

impl PictureParts<'_> {
    /// The mission's path from its start, its footprints seen through its camera, and its rocks.
    pub(super) fn track(&self) -> Track {
        let steps = &self.log.steps;
        let mut path = vec![self.start];
        path.extend(
            steps
                .iter()
                .map(|s| (s.observed_from.x_m, s.observed_from.y_m)),
        );
        let footprints = sensor_footprints(
            self.camera,
            steps
                .iter()
                .map(|s| (s.observed_from, s.action.sensor == Sensor::Uv)),
        );
        Track {
            path,
            footprints,
            rocks: self.log.rock_positions.clone(),
        }
    }
}

/// A belief over the location types, per cell.
pub(super) fn cell_beliefs(belief: &MarsBelief) -> Vec<[f64; 3]> {
    let cells = belief.grid() * belief.rows();
    (0..cells).map(|i| *belief.probabilities(i)).collect()
}

/// The mission's picture: the site, the truth, the final belief and the mission's track.
pub(super) fn mission_picture(parts: &PictureParts<'_>, title: String) -> MissionPicture {
    let log = parts.log;
    MissionPicture {
        arena_m: parts.arena_m,
        cell_m: parts.cell_m,
        grid_width: log.belief.grid(),
        truth: parts.truth.to_vec(),
        belief: cell_beliefs(&log.belief),
        type_names: LocationType::ALL.map(|t| t.name().to_string()),
        obstacles: obstacle_squares(parts.occupancy),
        track: parts.track(),
        title,
    }
}

/// Writes `report.png`, `timeline.png` and `timeline.gif` into `out`.
pub(super) fn write_pictures(
    out: &Path,
    parts: &PictureParts<'_>,
    title: String,
) -> anyhow::Result<()> {
    let picture = mission_picture(parts, title);
    mission_map_png(&out.join("report.png"), &picture)?;
    timeline_png(&out.join("timeline.png"), &picture, parts.history)?;
    timeline_gif(&out.join("timeline.gif"), &picture, parts.history)?;
    Ok(())
}

/// The belief after `actions` actions, scored against `truth`.
pub(super) fn belief_snapshot(
    belief: &MarsBelief,
    actions: usize,
    initial_entropy: f64,
    truth: &[Option<usize>],
) -> BeliefSnapshot {
    BeliefSnapshot {
        actions,
        belief: cell_beliefs(belief),
        info_gain: initial_entropy - belief.total_entropy(),
        recognition: belief.recognition_of(truth.iter().copied()),
    }
}

pub fn mission(args: &MissionArgs) -> Result<(), Failure> {
    let policy = parse_policy(&args.policy).input()?;
    let mut file = load(args.config.as_deref()).input()?;
    file.mission = with_threads(file.mission, args.threads).input()?;
    write_settings(&args.out, &file).runtime()?;
    let wall = Instant::now();
    let record = (!args.no_record).then(|| args.out.join("mission.mcap"));
    let trial_seed = args
        .trial
        .map_or(args.seed, |t| marslab::trial_seed(args.seed, t));
    let outcome = fly(&file, policy, args.seed, trial_seed, record.as_deref())?;
    let wall_s = wall.elapsed().as_secs_f64();
    let log = &outcome.log;
    let (cameras, uvs) = sensor_counts(log);
    let t = log.timings;
    let head = serde_json::json!({
        "policy": policy.name(),
        "seed": args.seed,
        "trial": args.trial,
    });
    let tail = serde_json::json!({
        "recognition": outcome.recognition,
        "recognition_uniform": UNIFORM_RECOGNITION,
        "recognition_above_uniform": outcome.recognition - UNIFORM_RECOGNITION,
        "recognition_reachable": outcome.recognition_reachable,
        "reachable_share": outcome.reachable_share,
        "collisions": outcome.collisions,
        "start": [outcome.start.x_m, outcome.start.y_m, outcome.start.theta_rad],
        "recording": match (&outcome.recording, &record) {
            (Some(Ok(stats)), Some(path)) => serde_json::json!({
                "file": path.display().to_string(), "messages": stats.messages,
                "flushes": stats.flushes,
            }),
            (Some(Err(e)), _) => serde_json::json!({ "error": e }),
            _ => serde_json::Value::Null,
        },
        "timings_s": {
            "wall": wall_s, "planning": t.planning_s, "perception": t.perception_s,
            "drive": t.drive_s, "capture": t.capture_s, "rover_clock": t.rover_s,
        },
        "steps": log.steps.iter().map(step_json).collect::<Vec<_>>(),
    });
    let doc = summary_doc(head, log_fields(log, file.mission.budget), tail);
    let summary_path = args.out.join("summary.json");
    std::fs::write(&summary_path, serde_json::to_string_pretty(&doc).runtime()?)
        .with_context(|| format!("writing {}", summary_path.display()))
        .runtime()?;
    let parts = outcome.picture_parts(file.mission.cell_size_m);
    let title = picture_title(policy, args.seed, log, &outcome.truth);
    write_pictures(&args.out, &parts, title).runtime()?;
    let mut out = std::io::stdout().lock();
    writeln!(
        out,
        "mission: {} planner, seed {}{}, budget {}",
        policy.name(),
        args.seed,
        args.trial
            .map(|t| format!(" (experiment marslab trial {t})"))
            .unwrap_or_default(),
        file.mission.budget
    )
    .runtime()?;
    writeln!(
        out,
        "ended:   {} after {} actions ({cameras} camera, {uvs} UV), {} of {} spent",
        end_text(&log.end),
        log.steps.len(),
        log.spent,
        file.mission.budget
    )
    .runtime()?;
    writeln!(
        out,
        "learned: {:.2} nats of information, {} rocks registered; recognition score {:.4}, {:+.4} over a belief that knows nothing ({:.4}); over the {:.0}% of cells the rover can reach {:.4}",
        log.info_gain(),
        log.rocks_known,
        outcome.recognition,
        outcome.recognition - UNIFORM_RECOGNITION,
        UNIFORM_RECOGNITION,
        100.0 * outcome.reachable_share,
        outcome.recognition_reachable,
    )
    .runtime()?;
    writeln!(out, "safety:  {} collisions", outcome.collisions).runtime()?;
    writeln!(out, "time:    {wall_s:.1} s wall for {:.1} s on the rover clock ({:.1}x); planning {:.1} s, perception {:.1} s, driving {:.1} s, capture {:.1} s", t.rover_s, t.rover_s / wall_s.max(1e-9), t.planning_s, t.perception_s, t.drive_s, t.capture_s).runtime()?;
    let recorded = match (&outcome.recording, &record) {
        (Some(Ok(stats)), Some(path)) => {
            writeln!(
                out,
                "record:  {} ({} messages)",
                path.display(),
                stats.messages
            )
            .runtime()?;
            ", mission.mcap"
        }
        _ => "",
    };
    writeln!(
        out,
        "results in {} (summary.json, config.toml, report.png, timeline.png, timeline.gif{recorded})",
        args.out.display()
    )
    .runtime()?;
    if let Some(Err(e)) = &outcome.recording {
        return Err(anyhow!(
            "the mission ran and its results are written, but its recording failed: {e}"
        ))
        .runtime();
    }
    hardware_failure(&log.end, &args.out)
}

/// A mission that a hardware failure ended is a failed run (exit code 1), reported after its
/// results are written.
pub(super) fn hardware_failure(end: &MissionEnd, out: &Path) -> Result<(), Failure> {
    match end {
        MissionEnd::HalFailure(why) => Err(anyhow!(
            "the mission was ended by a hardware failure ({why}); what it learned is in {}",
            out.display()
        ))
        .runtime(),
        MissionEnd::BudgetSpent | MissionEnd::NoFeasibleAction => Ok(()),
    }
}
