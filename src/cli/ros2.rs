//! `continuum rover --config rover.toml` (the mission executive against a rover over ROS 2) and
//! `continuum sim-bridge` (the simulated Mars Lab served over the same ROS 2 interface).

use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use anyhow::{anyhow, Context as _};
use autonomy::mission::{MissionConfig, MissionLog, MissionSetup};
use clap::Args;
use hal::ros2::msgs::{Header, MapMetaData, OccupancyGrid, Pose, Time};
use hal::ros2::{Ros2Config, Ros2Device, Ros2Rover};
use hal::{Clock as _, Localization as _, OmniDrive as _, UvLamp as _};
use knowledge::mars_network;
use marslab::LabMission;
use planning::derive_seed;
use serde::{Deserialize, Serialize};
use simrover::SimConfig;
use studies::mars::{MarsBelief, MarsPolicy, PolicyKind};

use super::mission::{
    belief_snapshot, end_text, hardware_failure, log_fields, parse_policy, picture_title, prepare,
    recognition, run_recorded, sensor_counts, step_json, summary_doc, with_threads, write_pictures,
    MissionFile, PictureParts, RecordingOutcome,
};
use super::values::{count, domain_id, rate_hz, seconds};
use super::{parse_settings, write_settings, Failure, InputError as _, RuntimeError as _};
use planning::MAX_THREADS;

/// A rover file: the ROS 2 interface, the mission, and the lab model that gives the a-priori
/// map (and, for a simulated rover, the ground truth).
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RoverFile {
    /// Domain, topics, QoS, timeouts, the camera.
    pub ros2: Ros2Config,
    /// Budget, costs, planner, drive and perception.
    pub mission: MissionConfig,
    /// The lab model.
    pub sim: SimConfig,
}

/// The domain id from `ROS_DOMAIN_ID`, as every ROS 2 tool reads it (unset or empty: none).
fn env_domain_id() -> anyhow::Result<Option<u16>> {
    match std::env::var("ROS_DOMAIN_ID") {
        Ok(text) if text.trim().is_empty() => Ok(None),
        Ok(text) => match text.trim().parse::<u16>() {
            Ok(d) if d <= 232 => Ok(Some(d)),
            _ => Err(anyhow!(
                "ROS_DOMAIN_ID=`{text}` is not a ROS domain id (an integer from 0 to 232)"
            )),
        },
        Err(_) => Ok(None),
    }
}

/// Reads a rover file. The domain id comes from `--domain-id` (applied by the caller), else
/// from the file's `ros2.domain_id`, else from `ROS_DOMAIN_ID`, else 0.
fn load(path: Option<&Path>) -> anyhow::Result<RoverFile> {
    let Some(path) = path else {
        let mut file = RoverFile::default();
        if let Some(d) = env_domain_id()? {
            file.ros2.domain_id = d;
        }
        return Ok(file);
    };
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("reading configuration {}", path.display()))?;
    let mut file: RoverFile = parse_settings(&text, path)?;
    let explicit = toml::from_str::<toml::Table>(&text)
        .ok()
        .and_then(|t| t.get("ros2").and_then(|r| r.get("domain_id")).cloned())
        .is_some();
    if !explicit {
        if let Some(d) = env_domain_id()? {
            file.ros2.domain_id = d;
        }
    }
    file.ros2
        .validate()
        .map_err(|e| anyhow!("configuration {}: {e}", path.display()))?;
    file.mission
        .validate()
        .map_err(|e| anyhow!("configuration {}: {e}", path.display()))?;
    file.sim
        .validate()
        .map_err(|e| anyhow!("configuration {}: `sim`: {e}", path.display()))?;
    Ok(file)
}

#[derive(Debug, Args)]
pub struct RoverArgs {
    /// A TOML rover file with `[ros2]`, `[mission]` and `[sim]` tables (defaults are embedded).
    #[arg(long)]
    config: Option<PathBuf>,
    /// The planner: imcts (informed MCTS), mcts (the paper's), greedy, random or fixed.
    #[arg(long, default_value = "imcts")]
    policy: String,
    /// Seed of the lab model and the planner (as `continuum mission --seed`).
    #[arg(long, default_value_t = 1, allow_negative_numbers = true)]
    seed: u64,
    /// The ROS domain id, 0 to 232 (overrides `ros2.domain_id`).
    #[arg(long, allow_negative_numbers = true, value_parser = domain_id)]
    domain_id: Option<u16>,
    /// How long to wait for the first pose and frame, seconds (at most a day).
    #[arg(long, default_value_t = 30.0, allow_negative_numbers = true, value_parser = seconds)]
    connect_timeout: f64,
    /// Output folder.
    #[arg(long, default_value = "out/rover")]
    out: PathBuf,
    /// Do not record the run to `OUT/mission.mcap`.
    #[arg(long)]
    no_record: bool,
    /// Search trees per informed-MCTS decision, one per thread, 1 to 256 (overrides
    /// `mission.imcts.threads`; each tree searches a share of the first actions: decision 0008).
    #[arg(long, allow_negative_numbers = true, value_parser = count::<1, MAX_THREADS>)]
    threads: Option<usize>,
}

#[derive(Debug, Args)]
pub struct BridgeArgs {
    /// Seed of the lab and the start pose (as `continuum mission --seed`).
    #[arg(long, default_value_t = 1, allow_negative_numbers = true)]
    seed: u64,
    /// A TOML rover file (its `[ros2]` and `[sim]` tables are used).
    #[arg(long)]
    config: Option<PathBuf>,
    /// The ROS domain id, 0 to 232 (overrides `ros2.domain_id`).
    #[arg(long, allow_negative_numbers = true, value_parser = domain_id)]
    domain_id: Option<u16>,
    /// Camera frames published per second (at most 1000).
    #[arg(long, default_value_t = 5.0, allow_negative_numbers = true, value_parser = rate_hz)]
    camera_hz: f64,
    /// Poses published per second (at most 1000).
    #[arg(long, default_value_t = 50.0, allow_negative_numbers = true, value_parser = rate_hz)]
    pose_hz: f64,
    /// Stop after this many seconds, at most a day (default: run until killed).
    #[arg(long, allow_negative_numbers = true, value_parser = seconds)]
    duration: Option<f64>,
}

/// `continuum rover`.
pub fn rover(args: &RoverArgs) -> Result<(), Failure> {
    let policy = parse_policy(&args.policy).input()?;
    let mut file = load(args.config.as_deref()).input()?;
    if let Some(d) = args.domain_id {
        file.ros2.domain_id = d;
    }
    file.mission = with_threads(file.mission, args.threads).input()?;
    write_settings(&args.out, &file).runtime()?;
    let mission_file = MissionFile {
        mission: file.mission.clone(),
        sim: file.sim.clone(),
    };
    // The lab's twin gives the site (map, valuable rocks, arena) and the ground truth; the
    // camera geometry comes from the rover (`[ros2.camera]`), never from `[sim.camera]`.
    let LabMission { lab, truth, .. } = prepare(&mission_file, args.seed, args.seed).input()?;
    let site = marslab::lab_site(&lab);
    let arena = site.arena_m;
    let occupancy = site.occupancy.clone();
    drop(lab);
    let mut rover = Ros2Rover::connect(file.ros2.clone()).runtime()?;
    rover
        .wait_until_ready(args.connect_timeout)
        .context("waiting for the rover's first pose and frame")
        .runtime()?;
    let net = mars_network().input()?;
    let setup = MissionSetup::for_rover(file.mission.clone(), &net, site, &rover, None)
        .context("setting the mission up for the rover's camera (`[ros2.camera]`)")
        .input()?;
    let wall = Instant::now();
    let mut planner = MarsPolicy::new(policy, &setup.setting, derive_seed(args.seed, &[22]));
    let record = (!args.no_record).then(|| args.out.join("mission.mcap"));
    let (g, rows, cell) = (
        setup.setting.config.grid_cells as u32,
        setup.setting.config.rows() as u32,
        setup.config.cell_size_m,
    );
    let initial_entropy = setup.setting.prior_belief().total_entropy();
    let mut history = Vec::new();
    let mut publish = |rover: &mut Ros2Rover, belief: &MarsBelief, layers: &[Vec<i8>]| {
        history.push(belief_snapshot(
            belief,
            history.len() + 1,
            initial_entropy,
            &truth,
        ));
        let stamp = Time::from_seconds(rover.now_s());
        for (k, layer) in layers.iter().enumerate() {
            let grid = belief_grid(layer, stamp, cell, (g, rows));
            if let Err(e) = rover.publish_belief(&format!("location_type_{k}"), grid) {
                tracing::warn!("belief map not published: {e}");
            }
        }
    };
    let (rover, log, recording) = run_recorded(
        rover,
        &setup,
        &mut planner,
        &truth,
        record.as_deref(),
        arena,
        &mut publish,
    )
    .runtime()?;
    let wall_s = wall.elapsed().as_secs_f64();
    let run = RoverRun {
        policy,
        seed: args.seed,
        domain_id: file.ros2.domain_id,
        wall_s,
    };
    let doc = rover_summary(&run, &setup, &log, &truth, &rover, &recording);
    drop(rover);
    let path = args.out.join("summary.json");
    std::fs::write(&path, serde_json::to_string_pretty(&doc).runtime()?)
        .with_context(|| format!("writing {}", path.display()))
        .runtime()?;
    // An action that ended the mission with a hardware failure got no callback: the belief it
    // left is the final one.
    if history.len() < log.steps.len() {
        history.push(belief_snapshot(
            &log.belief,
            log.steps.len(),
            initial_entropy,
            &truth,
        ));
    }
    let start = setup.world_pose(log.start);
    let parts = PictureParts {
        occupancy: &occupancy,
        arena_m: arena,
        cell_m: setup.config.cell_size_m,
        camera: &setup.camera,
        start: (start.x_m, start.y_m),
        log: &log,
        truth: &truth,
        history: &history,
    };
    write_pictures(
        &args.out,
        &parts,
        picture_title(policy, args.seed, &log, &truth),
    )
    .runtime()?;
    print_rover_result(args, &run, &setup, &log, &truth).runtime()?;
    if let Some(Err(e)) = recording {
        return Err(anyhow!("the mission ran, but its recording failed: {e}")).runtime();
    }
    hardware_failure(&log.end, &args.out)
}

/// The rover mission's two lines on standard output.
fn print_rover_result(
    args: &RoverArgs,
    run: &RoverRun,
    setup: &MissionSetup,
    log: &MissionLog,
    truth: &[Option<usize>],
) -> anyhow::Result<()> {
    let mut out = std::io::stdout().lock();
    writeln!(
        out,
        "rover mission over ROS 2 (domain {}): {} planner, {} actions ({} camera), {} of {} spent, {:.2} nats, recognition {:.4}, {:.1} s",
        run.domain_id,
        run.policy.name(),
        log.steps.len(),
        sensor_counts(log).0,
        log.spent,
        setup.config.budget,
        log.info_gain(),
        recognition(log, truth),
        run.wall_s
    )
    ?;
    writeln!(
        out,
        "ended: {}; results in {} (summary.json, config.toml, report.png, timeline.png, timeline.gif{})",
        end_text(&log.end),
        args.out.display(),
        if args.no_record { "" } else { ", mission.mcap" }
    )
    ?;
    Ok(())
}

/// A belief layer as a ROS `OccupancyGrid` on the lattice (`size`: cells along x and y).
fn belief_grid(layer: &[i8], stamp: Time, cell_m: f64, size: (u32, u32)) -> OccupancyGrid {
    OccupancyGrid {
        header: Header {
            stamp,
            frame_id: "map".into(),
        },
        info: MapMetaData {
            map_load_time: stamp,
            resolution: cell_m as f32,
            width: size.0,
            height: size.1,
            origin: Pose::default(),
        },
        data: layer.to_vec(),
    }
}

/// What `summary.json` says of a rover run besides its log.
struct RoverRun {
    policy: PolicyKind,
    seed: u64,
    domain_id: u16,
    wall_s: f64,
}

/// `summary.json` of a rover mission.
fn rover_summary(
    run: &RoverRun,
    setup: &MissionSetup,
    log: &MissionLog,
    truth: &[Option<usize>],
    rover: &Ros2Rover,
    recording: &RecordingOutcome,
) -> serde_json::Value {
    let head = serde_json::json!({
        "policy": run.policy.name(),
        "seed": run.seed,
        "domain_id": run.domain_id,
    });
    let tail = serde_json::json!({
        "recognition": recognition(log, truth),
        "rejected_messages": rover.rejected(),
        "rejected_images": rover.rejected_images(),
        "rejected_poses": rover.rejected_poses(),
        "wall_s": run.wall_s,
        "recording": recording.as_ref().map(|r| match r {
            Ok(s) => serde_json::json!({"messages": s.messages}),
            Err(e) => serde_json::json!({"error": e}),
        }),
        "steps": log.steps.iter().map(step_json).collect::<Vec<_>>(),
    });
    summary_doc(head, log_fields(log, setup.config.budget), tail)
}

/// `continuum sim-bridge`.
pub fn sim_bridge(args: &BridgeArgs) -> Result<(), Failure> {
    let mut file = load(args.config.as_deref()).input()?;
    if let Some(d) = args.domain_id {
        file.ros2.domain_id = d;
    }
    let mission_file = MissionFile {
        mission: file.mission.clone(),
        sim: file.sim.clone(),
    };
    let LabMission { mut lab, start, .. } = prepare(&mission_file, args.seed, args.seed).input()?;
    // Frames are rendered on a thread of their own, on a twin of the lab (the same configuration
    // and seed): a frame takes tens of milliseconds to render, and the physics and the poses must
    // not wait for it (a stalled loop publishes no pose, and the rover stops on a stale one).
    let twin = simrover::MarsLab::new(file.sim.clone(), args.seed)
        .map_err(|e| anyhow!("the lab of seed {}: {e}", args.seed))
        .input()?;
    let (to_camera, requests) = std::sync::mpsc::sync_channel::<simrover::PendingFrame>(1);
    let (to_bridge, rendered) = std::sync::mpsc::channel();
    let camera = std::thread::Builder::new()
        .name("sim-bridge-camera".into())
        .spawn(move || {
            for pending in requests {
                let frame = twin.render_pending(pending).map(|(frame, _)| frame);
                if to_bridge.send(frame).is_err() {
                    break;
                }
            }
        })
        .context("starting the camera thread")
        .runtime()?;
    let mut device = Ros2Device::serve(file.ros2.clone(), "continuum_sim_bridge").runtime()?;
    tracing::info!(
        "serving the simulated Mars Lab (seed {}) on ROS domain {}, rover at ({:.3} m, {:.3} m) facing {:.3} rad",
        args.seed,
        file.ros2.domain_id,
        start.x_m,
        start.y_m,
        start.theta_rad
    );
    let dt = 0.01;
    let started = Instant::now();
    let (mut next_pose, mut next_frame) = (lab.now_s(), lab.now_s());
    let sim_start = lab.now_s();
    let mut collisions = lab.collisions();
    let (mut rendering, mut skipped_frames) = (false, 0u64);
    loop {
        let now = started.elapsed().as_secs_f64();
        if args.duration.is_some_and(|d| now >= d) {
            break;
        }
        // A lamp that fails to light answers a service call with the failure.
        let commands = device.poll_with(|on| lab.set_uv(on).map_err(|e| e.to_string()));
        if let Some(t) = commands.twist {
            if let Err(e) = lab.command(t) {
                tracing::warn!("drive: {e}");
            }
        }
        lab.wait(dt).map_err(|e| anyhow!("{e}")).runtime()?;
        let sim_now = lab.now_s();
        if sim_now >= next_pose {
            next_pose += 1.0 / args.pose_hz;
            match lab.pose() {
                Ok(hal::Stamped {
                    value: pose,
                    stamp_s: stamp,
                }) => {
                    if let Err(e) = device.publish_pose(pose, stamp) {
                        tracing::warn!("pose: {e}");
                    }
                }
                Err(e) => tracing::warn!("localisation: {e}"),
            }
        }
        if sim_now >= next_frame {
            next_frame += 1.0 / args.camera_hz;
            if rendering {
                // A camera that cannot keep up drops frames: the previous one is still rendering.
                skipped_frames += 1;
            } else {
                match lab.begin_capture() {
                    Ok(pending) => {
                        to_camera
                            .send(pending)
                            .map_err(|_| anyhow!("the camera thread stopped"))
                            .runtime()?;
                        rendering = true;
                    }
                    Err(e) => tracing::warn!("camera: {e}"),
                }
            }
        }
        for frame in rendered.try_iter() {
            rendering = false;
            match frame {
                Ok(frame) => {
                    if let Err(e) = device.publish_image(&frame, frame.stamp_s) {
                        tracing::warn!("camera: {e}");
                    }
                }
                Err(e) => tracing::warn!("camera: {e}"),
            }
        }
        if lab.collisions() > collisions {
            collisions = lab.collisions();
            let mut out = std::io::stdout().lock();
            writeln!(out, "collision {collisions} at {sim_now:.2} s").runtime()?;
        }
        // Real time: the simulation's clock keeps pace with the wall clock.
        let ahead = (sim_now - sim_start) - started.elapsed().as_secs_f64();
        if ahead > 0.0 {
            std::thread::sleep(Duration::from_secs_f64(ahead));
        }
    }
    let mut out = std::io::stdout().lock();
    writeln!(
        out,
        "sim-bridge: {:.1} s served on ROS domain {}, {} collisions, {skipped_frames} frames \
         skipped while the one before was rendering",
        started.elapsed().as_secs_f64(),
        file.ros2.domain_id,
        lab.collisions()
    )
    .runtime()?;
    drop(to_camera);
    camera
        .join()
        .map_err(|_| anyhow!("the camera thread failed"))
        .runtime()?;
    Ok(())
}
