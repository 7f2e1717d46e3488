//! `MarsLab`: the simulated rover in the Mars Lab, implementing every `hal` trait, with the
//! ground truth an evaluation needs.

use hal::Stamped;
use hal::{
    ArmCamera, CameraModel, Clock, Frame, HalError, Localization, OccupancyGrid, OmniDrive, Pose2,
    Twist2, UvLamp,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::config::SimConfig;
use crate::error::SimError;
use crate::geom;
use crate::kinds::LocationType;
use crate::physics::Physics;
use crate::random::{gauss, stream, uniform};
use crate::render::{FrameTruth, Renderer, View};
use crate::rocks::{Rock, RockId};
use crate::texture::mix64;
use crate::world::{Layout, LocationGrid, Obstacle, PowderSample};

/// Longest single wait on the simulated clock, seconds (a guard against runaway requests).
const MAX_WAIT_S: f64 = 3600.0;

/// Counters of what the simulation has done.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SimStats {
    /// Simulated time, seconds.
    pub sim_time_s: f64,
    /// Physics steps taken.
    pub physics_steps: u64,
    /// Frames rendered (captures that returned a frame).
    pub frames: u64,
    /// Captures that returned no frame (injected drops).
    pub dropped_frames: u64,
    /// Switch-ons of the UV lamp that failed (injected).
    pub uv_failures: u64,
    /// Localisation jumps started (injected).
    pub localization_jumps: u64,
    /// Drive stalls started (injected).
    pub drive_stalls: u64,
    /// Contacts between the rover and an obstacle (each contact counted once, when it starts).
    pub collisions: usize,
    /// Physics steps spent touching an obstacle.
    pub contact_steps: u64,
}

/// The slip applied to one motion (resampled whenever the drive stops).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Slip {
    scale: f64,
    yaw_scale: f64,
    drift: f64,
}

const NO_SLIP: Slip = Slip {
    scale: 1.0,
    yaw_scale: 1.0,
    drift: 0.0,
};

/// The simulated Continuum rover in the Mars Lab: a `hal::Rover` (arm camera, UV lamp, omni
/// drive, localisation, clock) on rapier2d physics and a rendered camera, deterministic from its
/// seed, with ground-truth accessors for evaluation.
pub struct MarsLab {
    config: SimConfig,
    seed: u64,
    layout: Layout,
    renderer: Renderer,
    camera: CameraModel,
    physics: Physics,
    time_s: f64,
    uv_on: bool,
    commanded: Twist2,
    actual: Twist2,
    slip: Slip,
    stall_until_s: f64,
    jump: (f64, f64, f64),
    jump_until_s: f64,
    camera_rng: ChaCha8Rng,
    noise_rng: ChaCha8Rng,
    slip_rng: ChaCha8Rng,
    fault_rng: ChaCha8Rng,
    last_truth: Option<FrameTruth>,
    stats: SimStats,
}

impl std::fmt::Debug for MarsLab {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("MarsLab")
            .field("seed", &self.seed)
            .field("pose", &self.true_pose())
            .field("time_s", &self.time_s)
            .field("rocks", &self.layout.rocks.len())
            .finish_non_exhaustive()
    }
}

impl MarsLab {
    /// Lays out the lab from the configuration and the seed, and puts the rover at rest on a
    /// free pose drawn from the seed.
    pub fn new(config: SimConfig, seed: u64) -> Result<Self, SimError> {
        config.validate().map_err(|detail| SimError::Config {
            origin: "configuration".to_string(),
            detail,
        })?;
        let layout = Layout::build(&config, seed)?;
        let camera = config.camera.model;
        let mut lab = Self {
            physics: Physics::new(&config, &layout.obstacles, Pose2::default())?,
            renderer: Renderer::new(mix64(seed ^ 0x7E47)),
            camera,
            layout,
            seed,
            time_s: 0.0,
            uv_on: false,
            commanded: Twist2::default(),
            actual: Twist2::default(),
            slip: NO_SLIP,
            stall_until_s: f64::NEG_INFINITY,
            jump: (0.0, 0.0, 0.0),
            jump_until_s: f64::NEG_INFINITY,
            camera_rng: stream(seed, "camera"),
            noise_rng: stream(seed, "localization"),
            slip_rng: stream(seed, "slip"),
            fault_rng: stream(seed, "faults"),
            last_truth: None,
            stats: SimStats::default(),
            config,
        };
        let mut start_rng = stream(seed, "start");
        let start = lab
            .sample_free_pose(&mut start_rng, 0.3)
            .ok_or_else(|| SimError::Layout("no free pose for the rover".to_string()))?;
        lab.teleport(start)?;
        lab.resample_slip();
        Ok(lab)
    }

    /// The configuration.
    pub fn config(&self) -> &SimConfig {
        &self.config
    }

    /// The seed.
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// The arena's extent (x, y), metres; it spans from the world origin.
    pub fn arena_m(&self) -> (f64, f64) {
        (self.layout.width_m, self.layout.height_m)
    }

    /// The rover's outline at a pose: a rectangle, counter-clockwise, world frame.
    pub fn rover_outline(&self, pose: Pose2) -> Vec<(f64, f64)> {
        let r = &self.config.rover;
        geom::rectangle(
            (pose.x_m, pose.y_m),
            r.length_m / 2.0,
            r.width_m / 2.0,
            pose.theta_rad,
        )
    }

    /// Radius of the circle around the rover centre that contains its body, metres (for
    /// dilating the occupancy map).
    pub fn rover_radius_m(&self) -> f64 {
        let r = &self.config.rover;
        0.5 * r.length_m.hypot(r.width_m)
    }

    /// Checks that a rover pose is finite, inside the arena and clear of every obstacle.
    pub fn check_pose(&self, pose: Pose2) -> Result<(), SimError> {
        if !pose.is_finite() {
            return Err(SimError::InvalidPose(format!(
                "({}, {}, {}) is not finite",
                pose.x_m, pose.y_m, pose.theta_rad
            )));
        }
        let (w, h) = self.arena_m();
        let outline = self.rover_outline(pose);
        let (x0, y0, x1, y1) = geom::bounds(&outline);
        if x0 < 0.0 || y0 < 0.0 || x1 > w || y1 > h {
            return Err(SimError::InvalidPose(format!(
                "the rover at ({:.3}, {:.3}) m does not fit in the {w} m x {h} m arena",
                pose.x_m, pose.y_m
            )));
        }
        for o in &self.layout.obstacles {
            if geom::polygon_distance(&o.outline_m, &outline) <= 0.0 {
                return Err(SimError::InvalidPose(format!(
                    "the rover at ({:.3}, {:.3}) m overlaps a {}",
                    pose.x_m,
                    pose.y_m,
                    match o.kind {
                        crate::world::ObstacleKind::Wall => "wall",
                        crate::world::ObstacleKind::Support => "support structure",
                        crate::world::ObstacleKind::LargeRock => "large rock",
                    }
                )));
            }
        }
        Ok(())
    }

    /// Distance from the rover's body at `pose` to the nearest obstacle, metres (0 on contact).
    pub fn clearance_m(&self, pose: Pose2) -> f64 {
        let outline = self.rover_outline(pose);
        self.layout
            .obstacles
            .iter()
            .map(|o| geom::polygon_distance(&o.outline_m, &outline))
            .fold(f64::INFINITY, f64::min)
    }

    /// A random pose whose body is at least `clearance_m` from every obstacle and inside the
    /// arena, or `None` after 10 000 tries.
    pub fn sample_free_pose<R: Rng + ?Sized>(
        &self,
        rng: &mut R,
        clearance_m: f64,
    ) -> Option<Pose2> {
        let (w, h) = self.arena_m();
        for _ in 0..10_000 {
            let pose = Pose2::new(
                rng.random::<f64>() * w,
                rng.random::<f64>() * h,
                (rng.random::<f64>() * 2.0 - 1.0) * std::f64::consts::PI,
            );
            if self.check_pose(pose).is_ok() && self.clearance_m(pose) >= clearance_m {
                return Some(pose);
            }
        }
        None
    }

    /// Puts the rover at rest on a pose (checked with [`Self::check_pose`]).
    pub fn teleport(&mut self, pose: Pose2) -> Result<(), SimError> {
        self.check_pose(pose)?;
        self.physics.teleport(pose);
        self.commanded = Twist2::default();
        self.actual = Twist2::default();
        Ok(())
    }

    /// The rover's true pose (ground truth; the robot sees [`Localization::pose`]).
    pub fn true_pose(&self) -> Pose2 {
        self.physics.pose()
    }

    /// The rover's body-frame velocity after acceleration limits, before slip.
    pub fn true_twist(&self) -> Twist2 {
        self.actual
    }

    /// Contacts between the rover and obstacles so far.
    pub fn collisions(&self) -> usize {
        self.physics.collisions()
    }

    /// Counters of the simulation.
    pub fn stats(&self) -> SimStats {
        SimStats {
            sim_time_s: self.time_s,
            physics_steps: self.physics.steps(),
            collisions: self.physics.collisions(),
            contact_steps: self.physics.contact_steps(),
            ..self.stats
        }
    }

    /// Whether the UV lamp is lit.
    pub fn uv_on(&self) -> bool {
        self.uv_on
    }

    /// The static obstacles (walls, supports, large rocks).
    pub fn obstacles(&self) -> &[Obstacle] {
        &self.layout.obstacles
    }

    /// The a-priori occupancy grid of the static obstacles, the map the robot is given (origin at
    /// the world origin, `obstacles.occupancy_resolution_m` cells, undilated).
    pub fn occupancy(&self) -> &OccupancyGrid {
        &self.layout.occupancy
    }

    /// The location-type regions as a grid (ground truth).
    pub fn location_grid(&self) -> &LocationGrid {
        &self.layout.locations
    }

    /// The location type at a world point, `None` outside the arena.
    pub fn location_at(&self, x_m: f64, y_m: f64) -> Option<LocationType> {
        self.layout.locations.at(x_m, y_m)
    }

    /// The UV powder at a world point, `None` outside the arena.
    pub fn powder_at(&self, x_m: f64, y_m: f64) -> Option<PowderSample> {
        let location = self.location_at(x_m, y_m)?;
        self.layout.powder.at(x_m, y_m, location)
    }

    /// Every small rock (ground truth), indexed by id.
    pub fn rocks(&self) -> &[Rock] {
        &self.layout.rocks
    }

    /// One rock.
    pub fn rock(&self, id: RockId) -> Option<&Rock> {
        self.layout.rocks.get(id.0 as usize)
    }

    /// Ids of the rocks whose centroid lies in the axis-aligned box, ascending.
    pub fn rocks_in(&self, min_x_m: f64, min_y_m: f64, max_x_m: f64, max_y_m: f64) -> Vec<RockId> {
        self.layout
            .rock_index
            .query(min_x_m, min_y_m, max_x_m, max_y_m)
            .into_iter()
            .filter_map(|i| self.layout.rocks.get(i as usize))
            .filter(|r| {
                let (x, y) = r.centre_m;
                x >= min_x_m && x <= max_x_m && y >= min_y_m && y <= max_y_m
            })
            .map(|r| r.id)
            .collect()
    }

    /// The ground truth of the last frame [`ArmCamera::capture`] returned.
    pub fn last_frame_truth(&self) -> Option<&FrameTruth> {
        self.last_truth.as_ref()
    }

    /// Renders what the camera would see from `pose` without touching the simulation (sensor
    /// noise seeded from the lab's seed and the pose, so the same call gives the same frame).
    pub fn render_view(&self, pose: Pose2, uv_on: bool) -> Result<(Frame, FrameTruth), SimError> {
        if !pose.is_finite() {
            return Err(SimError::InvalidPose("non-finite view pose".to_string()));
        }
        let key = mix64(
            self.seed
                ^ mix64(pose.x_m.to_bits())
                ^ mix64(pose.y_m.to_bits().rotate_left(21))
                ^ mix64(pose.theta_rad.to_bits().rotate_left(42))
                ^ u64::from(uv_on),
        );
        let mut rng = ChaCha8Rng::seed_from_u64(key);
        let view = View {
            pose,
            stamp_s: self.time_s,
            uv_on,
        };
        self.renderer
            .render(&self.layout, &self.config, &self.camera, view, &mut rng)
            .map_err(|e| SimError::Layout(format!("rendering: {e}")))
    }

    /// A top-down picture of the whole lab at `px_per_m` (clamped to 5..400; regions, powder,
    /// obstacles, rocks, the rover and its camera footprint), image rows downwards and world y
    /// upwards (see [`crate::world_to_map_px`]; colours in [`crate::location_colour`],
    /// [`crate::rock_colour`], [`crate::obstacle_colour`], [`crate::footprint_colour`]).
    pub fn lab_map(&self, px_per_m: f64) -> image::RgbImage {
        crate::map::draw(self, px_per_m)
    }

    fn resample_slip(&mut self) {
        let s = &self.config.slip;
        self.slip = if s.enabled {
            Slip {
                scale: uniform(&mut self.slip_rng, s.scale),
                yaw_scale: uniform(&mut self.slip_rng, s.yaw_scale),
                drift: s.drift_std * gauss(&mut self.slip_rng),
            }
        } else {
            NO_SLIP
        };
    }

    /// One physics step: acceleration-limited drive, slip, rapier.
    fn step_physics(&mut self, dt: f64) {
        let target = if self.time_s < self.stall_until_s {
            Twist2::default()
        } else {
            self.commanded
        };
        let r = &self.config.rover;
        let (dvx, dvy) = (
            target.vx_mps - self.actual.vx_mps,
            target.vy_mps - self.actual.vy_mps,
        );
        let dv = dvx.hypot(dvy);
        let max_dv = r.max_accel_mps2 * dt;
        let k = if dv > max_dv { max_dv / dv } else { 1.0 };
        self.actual.vx_mps += dvx * k;
        self.actual.vy_mps += dvy * k;
        let max_dw = r.max_yaw_accel_radps2 * dt;
        self.actual.wz_radps += (target.wz_radps - self.actual.wz_radps).clamp(-max_dw, max_dw);
        // Slip: the wheels carry out a scaled velocity and drift sideways in proportion to speed.
        let (vx, vy) = (
            self.actual.vx_mps * self.slip.scale - self.actual.vy_mps * self.slip.drift,
            self.actual.vy_mps * self.slip.scale + self.actual.vx_mps * self.slip.drift,
        );
        let wz = self.actual.wz_radps * self.slip.yaw_scale;
        let theta = self.physics.pose().theta_rad;
        let (s, c) = theta.sin_cos();
        self.physics.step(c * vx - s * vy, s * vx + c * vy, wz);
    }
}

/// A frame taken but not yet rendered: the camera's view at one instant and the noise it is
/// drawn with. [`MarsLab::begin_capture`] makes one; [`MarsLab::render_pending`] renders it on
/// any lab of the same configuration and seed, so that a real-time loop (the ROS 2 bridge) can
/// keep stepping the physics and publishing poses while another thread renders.
#[derive(Debug, Clone)]
pub struct PendingFrame {
    view: View,
    rng: ChaCha8Rng,
    seed: u64,
}

impl PendingFrame {
    /// Capture time, seconds on the lab's clock.
    pub fn stamp_s(&self) -> f64 {
        self.view.stamp_s
    }
}

impl MarsLab {
    /// Takes a frame as [`ArmCamera::capture`] does (an injected drop waits
    /// `faults.frame_timeout_s` and returns `HalError::Timeout`), without rendering it: the
    /// camera's pose, lamp and time now, and a noise stream drawn from the lab's camera noise.
    /// The frames differ from `capture`'s in their noise only.
    pub fn begin_capture(&mut self) -> Result<PendingFrame, HalError> {
        self.drop_frame_if_faulty()?;
        self.stats.frames += 1;
        Ok(PendingFrame {
            view: self.view_now(),
            rng: ChaCha8Rng::seed_from_u64(self.camera_rng.random()),
            seed: self.seed,
        })
    }

    /// What the camera sees now: the true pose, the lab's clock and the lamp.
    fn view_now(&self) -> View {
        View {
            pose: self.physics.pose(),
            stamp_s: self.time_s,
            uv_on: self.uv_on,
        }
    }

    /// The injected frame drop of a capture: with `faults.dropped_frame_probability`, waits
    /// `faults.frame_timeout_s` and returns `HalError::Timeout`.
    fn drop_frame_if_faulty(&mut self) -> Result<(), HalError> {
        let f = &self.config.faults;
        if f.dropped_frame_probability > 0.0
            && self.fault_rng.random::<f64>() < f.dropped_frame_probability
        {
            let after_s = f.frame_timeout_s;
            self.stats.dropped_frames += 1;
            self.wait(after_s)?;
            return Err(HalError::Timeout {
                what: "arm camera".to_string(),
                after_s,
            });
        }
        Ok(())
    }

    /// Renders a frame [`MarsLab::begin_capture`] took, on this lab or a twin of it (the same
    /// configuration and seed); a frame of another lab is refused.
    pub fn render_pending(&self, pending: PendingFrame) -> Result<(Frame, FrameTruth), HalError> {
        if pending.seed != self.seed {
            return Err(HalError::InvalidCommand {
                what: "arm camera".to_string(),
                detail: format!(
                    "a frame taken in the lab of seed {} cannot be rendered in the lab of seed {}",
                    pending.seed, self.seed
                ),
            });
        }
        let mut rng = pending.rng;
        self.renderer.render(
            &self.layout,
            &self.config,
            &self.camera,
            pending.view,
            &mut rng,
        )
    }
}

impl ArmCamera for MarsLab {
    /// Renders the footprint at the true pose with the lamp as it is; an injected drop waits
    /// `faults.frame_timeout_s` and returns `HalError::Timeout`.
    fn capture(&mut self) -> Result<Frame, HalError> {
        self.drop_frame_if_faulty()?;
        let (frame, truth) = self.renderer.render(
            &self.layout,
            &self.config,
            &self.camera,
            self.view_now(),
            &mut self.camera_rng,
        )?;
        self.stats.frames += 1;
        self.last_truth = Some(truth);
        Ok(frame)
    }

    fn model(&self) -> CameraModel {
        self.camera
    }
}

impl UvLamp for MarsLab {
    /// An injected failure leaves the lamp off and returns `HalError::Fault`.
    fn set_uv(&mut self, on: bool) -> Result<(), HalError> {
        let p = self.config.faults.uv_failure_probability;
        if on && p > 0.0 && self.fault_rng.random::<f64>() < p {
            self.uv_on = false;
            self.stats.uv_failures += 1;
            return Err(HalError::Fault {
                what: "uv lamp".to_string(),
                detail: "the lamp did not light".to_string(),
            });
        }
        self.uv_on = on;
        Ok(())
    }
}

impl OmniDrive for MarsLab {
    /// Saturates the twist to the drive's limits; a non-finite twist is
    /// `HalError::InvalidCommand`; while stalled (injected) the rover stands and every command
    /// returns `HalError::Fault`.
    fn command(&mut self, twist: Twist2) -> Result<(), HalError> {
        if !(twist.vx_mps.is_finite() && twist.vy_mps.is_finite() && twist.wz_radps.is_finite()) {
            return Err(HalError::InvalidCommand {
                what: "omni drive".to_string(),
                detail: format!(
                    "non-finite twist ({}, {}, {})",
                    twist.vx_mps, twist.vy_mps, twist.wz_radps
                ),
            });
        }
        let stalled = |until: f64| HalError::Fault {
            what: "omni drive".to_string(),
            detail: format!("drive stalled until t = {until:.2} s"),
        };
        if self.time_s < self.stall_until_s {
            return Err(stalled(self.stall_until_s));
        }
        let f = &self.config.faults;
        if f.drive_stall_probability > 0.0
            && self.fault_rng.random::<f64>() < f.drive_stall_probability
        {
            self.stall_until_s = self.time_s + f.stall_duration_s;
            self.commanded = Twist2::default();
            self.stats.drive_stalls += 1;
            return Err(stalled(self.stall_until_s));
        }
        let r = &self.config.rover;
        let speed = twist.vx_mps.hypot(twist.vy_mps);
        let k = if speed > r.max_speed_mps {
            r.max_speed_mps / speed
        } else {
            1.0
        };
        self.commanded = Twist2 {
            vx_mps: twist.vx_mps * k,
            vy_mps: twist.vy_mps * k,
            wz_radps: twist
                .wz_radps
                .clamp(-r.max_yaw_rate_radps, r.max_yaw_rate_radps),
        };
        Ok(())
    }

    /// Commands zero velocity (the rover decelerates at its limits) and draws the next motion's
    /// slip.
    fn stop(&mut self) -> Result<(), HalError> {
        self.commanded = Twist2::default();
        self.resample_slip();
        Ok(())
    }
}

impl Localization for MarsLab {
    /// The true pose plus Gaussian noise; during an injected jump, plus a constant offset.
    fn pose(&mut self) -> Result<Stamped<Pose2>, HalError> {
        let f = &self.config.faults;
        if self.time_s >= self.jump_until_s {
            self.jump = (0.0, 0.0, 0.0);
            if f.localization_jump_probability > 0.0
                && self.fault_rng.random::<f64>() < f.localization_jump_probability
            {
                self.jump = (
                    f.jump_position_std_m * gauss(&mut self.fault_rng),
                    f.jump_position_std_m * gauss(&mut self.fault_rng),
                    f.jump_heading_std_rad * gauss(&mut self.fault_rng),
                );
                self.jump_until_s = self.time_s + f.jump_duration_s;
                self.stats.localization_jumps += 1;
            }
        }
        let z = &self.config.localization;
        let truth = self.physics.pose();
        let pose = Pose2::new(
            truth.x_m + self.jump.0 + z.position_std_m * gauss(&mut self.noise_rng),
            truth.y_m + self.jump.1 + z.position_std_m * gauss(&mut self.noise_rng),
            truth.theta_rad + self.jump.2 + z.heading_std_rad * gauss(&mut self.noise_rng),
        );
        Ok(Stamped::new(pose, self.time_s))
    }
}

impl Clock for MarsLab {
    fn now_s(&self) -> f64 {
        self.time_s
    }

    /// Steps the physics through `dt_s` simulated seconds (in `physics.dt_s` steps; remainders
    /// carry over to the next wait).
    fn wait(&mut self, dt_s: f64) -> Result<(), HalError> {
        if !(dt_s.is_finite() && (0.0..=MAX_WAIT_S).contains(&dt_s)) {
            return Err(HalError::InvalidCommand {
                what: "clock".to_string(),
                detail: format!("cannot wait {dt_s} s (0 to {MAX_WAIT_S} s)"),
            });
        }
        let dt = self.config.physics.dt_s;
        let end_s = self.time_s + dt_s;
        let mut next_step_s = (self.physics.steps() + 1) as f64 * dt;
        while next_step_s <= end_s + 1e-9 {
            self.time_s = next_step_s;
            self.step_physics(dt);
            next_step_s = (self.physics.steps() + 1) as f64 * dt;
        }
        self.time_s = end_s;
        Ok(())
    }
}
