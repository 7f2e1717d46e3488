//! The mission executive (Alg. 2's Main loop on a rover): localise, plan, drive to the action's
//! pose through `control`, capture with the chosen sensor, perceive, register the observations to
//! the map through the camera pose, update the belief, pay the cost; until the budget is spent.
//! It is generic over the `hal` traits: the same loop drives the simulated Mars Lab, the physical
//! rover over ROS 2 and a replayed log.
//!
//! Planning happens on a lattice: location cells of `cell_size_m` and 8 headings, the rover
//! experiment's motions (forward, diagonals, rotations) moving between lattice poses. Motions
//! whose swept footprint meets an obstacle or a valuable rock are removed once, before the first
//! decision, for the tree and the rollouts alike.

use std::sync::Arc;
use std::time::Instant;

use hal::Stamped;
use hal::{Frame, HalError, Pose2, Rover};
use perception::{rock_ground_positions, uv_level};

use super::config::MissionConfig;
use super::log::{
    HardwareFailure, MissionEnd, MissionLog, MissionTimings, StepNote, StepRecord, UnusableFrame,
};
use super::registry::RockRegistry;
use super::setup::MissionSetup;
use studies::mars::{
    CellIndex, GridPose, MarsAction, MarsBelief, MarsDomain, MarsObservation, MarsPolicy,
    RockSighting, Sensor,
};

/// Captures a frame with the lamp in the given state, retrying dropped frames.
fn capture<R: Rover + ?Sized>(rover: &mut R, uv: bool, attempts: u32) -> Result<Frame, HalError> {
    rover.set_uv(uv)?;
    let mut last = None;
    for _ in 0..attempts.max(1) {
        match rover.capture() {
            Ok(frame) => {
                // The frame is good whatever the lamp does next: a failed switch-off is
                // logged, and the next capture switches the lamp to what it needs anyway.
                if uv {
                    if let Err(e) = rover.set_uv(false) {
                        tracing::warn!("switching the UV lamp off after a reading: {e}");
                    }
                }
                return Ok(frame);
            }
            Err(e @ HalError::Timeout { .. }) | Err(e @ HalError::InvalidData { .. }) => {
                last = Some(e)
            }
            Err(e) => {
                let _ = rover.set_uv(false);
                return Err(e);
            }
        }
    }
    if uv {
        let _ = rover.set_uv(false);
    }
    Err(last.unwrap_or(HalError::Timeout {
        what: "arm camera".to_string(),
        after_s: 0.0,
    }))
}

/// Drives to `goal`. A drive that fails with a device fault (a stall) is stopped, waited out
/// for `drive_retry_wait_s` and retried, up to `drive_retries` times; other failures (lost
/// localisation, a timeout, a disconnected device) and the last fault are returned.
fn drive<R: Rover + ?Sized>(
    rover: &mut R,
    goal: Pose2,
    config: &MissionConfig,
) -> Result<(), control::ControlError> {
    let wait_s = if config.drive_retry_wait_s.is_finite() {
        config.drive_retry_wait_s.max(0.0)
    } else {
        0.0
    };
    let mut retries = 0;
    loop {
        match control::drive_to(rover, goal, &config.drive) {
            Ok(_) => return Ok(()),
            Err(control::ControlError::Hal(HalError::Fault { what, detail }))
                if retries < config.drive_retries =>
            {
                retries += 1;
                tracing::warn!("{what}: {detail}; retrying the drive in {wait_s:.1} s");
                let _ = rover.stop();
                rover.wait(wait_s)?;
            }
            Err(e) => return Err(e),
        }
    }
}

/// True for failures the mission can carry on after (a lost frame, a failed lamp).
fn recoverable(e: &HalError) -> bool {
    matches!(
        e,
        HalError::Timeout { .. } | HalError::InvalidData { .. } | HalError::Fault { .. }
    )
}

/// What perception made of one frame, registered to the map.
#[derive(Debug, Clone, PartialEq)]
pub struct Perceived {
    /// The observation for the belief update (`None` for a UV reading off the map).
    pub observation: Option<MarsObservation>,
    /// Rocks registered from the image (camera frames).
    pub rocks: usize,
    /// The UV level read, 0..3 (UV frames).
    pub uv_level: Option<u8>,
}

/// Perceives one frame taken with `sensor` from `observed_from` (lattice pose `lattice`):
/// segments rocks and registers the whole ones in `registry`, or reads the UV level. The error
/// is a note saying why the frame is not usable. The executive and offline evaluation of
/// recorded runs share it.
pub fn perceive_frame(
    setup: &MissionSetup,
    registry: &mut RockRegistry,
    sensor: Sensor,
    frame: &Frame,
    observed_from: Pose2,
    lattice: GridPose,
) -> Result<Perceived, UnusableFrame> {
    match sensor {
        Sensor::Camera => {
            let seg = setup
                .segmenter
                .detect(frame, &setup.camera)
                .map_err(|e| UnusableFrame::Image(Arc::new(e)))?;
            let whole: Vec<_> = seg
                .rocks
                .iter()
                .filter(|r| !r.touches_border)
                .cloned()
                .collect();
            let positions = rock_ground_positions(&whole, &setup.camera, observed_from);
            let mut rocks = Vec::new();
            for (rock, (x, y)) in whole.iter().zip(positions) {
                let placed = registry.register(
                    x,
                    y,
                    setup.config.association_radius_m,
                    setup.setting.config.grid_cells as u32,
                    |px, py| setup.place(px, py),
                );
                if let Some(p) = placed {
                    let l = rock.levels;
                    let mut z = [0u8; studies::mars::MAX_FEATURES];
                    z[0] = l.circularity.index() as u8;
                    z[1] = l.size.index() as u8;
                    z[2] = l.colour.index() as u8;
                    rocks.push(RockSighting {
                        cell: p.cell,
                        bit: p.bit,
                        z,
                    });
                }
            }
            Ok(Perceived {
                rocks: rocks.len(),
                uv_level: None,
                observation: Some(MarsObservation::Camera {
                    pose: lattice,
                    rocks,
                }),
            })
        }
        Sensor::Uv => {
            let reading = uv_level(frame, &setup.config.perception.uv_thresholds)
                .map_err(|e| UnusableFrame::Uv(Arc::new(e)))?;
            let level = reading.level.index() as u8;
            Ok(Perceived {
                rocks: 0,
                uv_level: Some(level),
                observation: setup
                    .setting
                    .uv_cell(lattice)
                    .map(|cell| MarsObservation::Uv {
                        cell: CellIndex(cell as u32),
                        reading: level,
                    }),
            })
        }
    }
}

/// Runs a mission to the end of its budget (or the first unrecoverable failure).
pub fn run_mission<R: Rover + ?Sized>(
    rover: &mut R,
    setup: &MissionSetup,
    policy: &mut MarsPolicy,
) -> MissionLog {
    run_mission_observed(rover, setup, policy, &mut |_, _, _| {})
}

/// [`run_mission`], calling `on_step` after every action with the rover, the action's record
/// and the belief after its update (a recorder logs decisions and belief maps through it).
pub fn run_mission_observed<R: Rover + ?Sized>(
    rover: &mut R,
    setup: &MissionSetup,
    policy: &mut MarsPolicy,
    on_step: &mut dyn FnMut(&mut R, &StepRecord, &MarsBelief),
) -> MissionLog {
    let mut run = Run::new(setup, rover.now_s());
    let start = match run.settle(rover) {
        Ok(start) => start,
        Err((start, end)) => return run.finish(rover, start, end),
    };
    let mut lattice = start;
    let mut feasible = Vec::new();
    let end = loop {
        if let Err(end) = run.act(rover, policy, &mut lattice, &mut feasible, on_step) {
            break end;
        }
    };
    run.finish(rover, start, end)
}

/// A mission in progress: what it has learned, spent and recorded so far.
struct Run<'a> {
    setup: &'a MissionSetup,
    wall: Instant,
    rover_start_s: f64,
    timings: MissionTimings,
    belief: MarsBelief,
    initial_entropy: f64,
    registry: RockRegistry,
    steps: Vec<StepRecord>,
    remaining: u32,
    failed_in_a_row: u32,
}

impl<'a> Run<'a> {
    fn new(setup: &'a MissionSetup, rover_start_s: f64) -> Self {
        let belief = setup.setting.prior_belief();
        Self {
            setup,
            wall: Instant::now(),
            rover_start_s,
            timings: MissionTimings::default(),
            initial_entropy: belief.total_entropy(),
            belief,
            registry: RockRegistry::new(),
            steps: Vec::new(),
            remaining: setup.config.budget,
            failed_in_a_row: 0,
        }
    }

    /// Stops the rover and closes the log.
    fn finish<R: Rover + ?Sized>(
        mut self,
        rover: &mut R,
        start: GridPose,
        end: MissionEnd,
    ) -> MissionLog {
        let _ = rover.stop();
        self.timings.rover_s = rover.now_s() - self.rover_start_s;
        self.timings.wall_s = self.wall.elapsed().as_secs_f64();
        MissionLog {
            start,
            steps: self.steps,
            end,
            belief: self.belief,
            initial_entropy: self.initial_entropy,
            spent: self.setup.config.budget - self.remaining,
            rocks_known: self.registry.len(),
            rock_positions: self.registry.positions(),
            timings: self.timings,
        }
    }

    /// Localises and settles on the nearest safe lattice pose (free of charge): the start pose,
    /// or how the mission ended before it began, with the start it logs (the lattice origin when
    /// the rover could not be placed on the lattice).
    fn settle<R: Rover + ?Sized>(
        &mut self,
        rover: &mut R,
    ) -> Result<GridPose, (GridPose, MissionEnd)> {
        let nowhere = GridPose {
            x: 0,
            y: 0,
            heading: 0,
        };
        let failed = |f| (nowhere, MissionEnd::HalFailure(f));
        let here = match rover.pose() {
            Ok(Stamped { value: pose, .. }) if pose.is_finite() => pose,
            Ok(_) => return Err(failed(HardwareFailure::NonFinitePose)),
            Err(e) => return Err(failed(HardwareFailure::Hal(e))),
        };
        let Some(start) = self.setup.nearest_safe_pose(here) else {
            return Err((nowhere, MissionEnd::NoFeasibleAction));
        };
        let t = Instant::now();
        let drove = drive(rover, self.setup.world_pose(start), &self.setup.config);
        self.timings.drive_s += t.elapsed().as_secs_f64();
        drove.map_err(|e| {
            (
                start,
                MissionEnd::HalFailure(HardwareFailure::DriveToStart(e)),
            )
        })?;
        Ok(start)
    }

    /// One decision: plan from `lattice`, drive, capture, perceive, update the belief and pay.
    /// `Err` is how the mission ends.
    fn act<R: Rover + ?Sized>(
        &mut self,
        rover: &mut R,
        policy: &mut MarsPolicy,
        lattice: &mut GridPose,
        feasible: &mut Vec<MarsAction>,
        on_step: &mut dyn FnMut(&mut R, &StepRecord, &MarsBelief),
    ) -> Result<(), MissionEnd> {
        let setup = self.setup;
        if self.remaining == 0 {
            return Err(MissionEnd::BudgetSpent);
        }
        setup
            .setting
            .feasible_actions(*lattice, self.remaining, feasible);
        if feasible.is_empty() {
            return Err(MissionEnd::NoFeasibleAction);
        }
        let domain = MarsDomain {
            setting: &setup.setting,
            belief: &self.belief,
            pose: *lattice,
            remaining: self.remaining,
        };
        let t = Instant::now();
        let choice = policy.plan(&domain);
        self.timings.planning_s += t.elapsed().as_secs_f64();
        let Some(action) = choice.filter(|a| feasible.contains(a)) else {
            return Err(MissionEnd::NoFeasibleAction);
        };
        let next = action.motion.apply(*lattice);
        let t = Instant::now();
        let drove = drive(rover, setup.world_pose(next), &setup.config);
        self.timings.drive_s += t.elapsed().as_secs_f64();
        if let Err(e) = drove {
            return Err(MissionEnd::HalFailure(HardwareFailure::Drive {
                to: next,
                error: e,
            }));
        }
        self.remaining -= setup.setting.cost(action);
        let from = *lattice;
        *lattice = next;
        let observed_from = match rover.pose() {
            Ok(Stamped { value: p, .. }) if p.is_finite() => p,
            Ok(_) => return Err(MissionEnd::HalFailure(HardwareFailure::NonFinitePose)),
            Err(e) => return Err(MissionEnd::HalFailure(HardwareFailure::Hal(e))),
        };
        let t = Instant::now();
        let frame = capture(
            rover,
            action.sensor == Sensor::Uv,
            setup.config.capture_attempts,
        );
        self.timings.capture_s += t.elapsed().as_secs_f64();
        let mut record = StepRecord {
            action,
            from,
            to: next,
            observed_from,
            rocks: 0,
            uv_level: None,
            remaining: self.remaining,
            note: None,
        };
        let frame = match frame {
            Ok(f) => Some(f),
            Err(e) if recoverable(&e) => {
                record.note = Some(StepNote::NoObservation(e));
                None
            }
            Err(e) => {
                self.steps.push(record);
                return Err(MissionEnd::HalFailure(HardwareFailure::Hal(e)));
            }
        };
        let observation = frame.and_then(|frame| self.perceive(&mut record, &frame));
        match observation {
            Some(obs) => {
                self.belief
                    .update(&obs, &setup.setting.model, &setup.setting.footprints);
                self.failed_in_a_row = 0;
            }
            None => self.failed_in_a_row += 1,
        }
        on_step(rover, &record, &self.belief);
        self.steps.push(record);
        if self.failed_in_a_row >= setup.config.max_failed_actions.max(1) {
            return Err(MissionEnd::HalFailure(
                HardwareFailure::NoUsableObservation(self.failed_in_a_row),
            ));
        }
        Ok(())
    }

    /// The observation of a captured frame, with what it showed noted in the step's record.
    fn perceive(&mut self, record: &mut StepRecord, frame: &Frame) -> Option<MarsObservation> {
        let t = Instant::now();
        let perceived = perceive_frame(
            self.setup,
            &mut self.registry,
            record.action.sensor,
            frame,
            record.observed_from,
            record.to,
        );
        self.timings.perception_s += t.elapsed().as_secs_f64();
        match perceived {
            Ok(p) => {
                record.rocks = p.rocks;
                record.uv_level = p.uv_level;
                p.observation
            }
            Err(unusable) => {
                record.note = Some(unusable.into());
                None
            }
        }
    }
}
