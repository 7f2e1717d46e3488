//! Recording as a decorator: [`Recorder`] wraps any `hal` rover, forwards every call to it and
//! writes what went through (frames, poses, drive commands, the lamp) to an MCAP file with the
//! `ros2` profile, `ros2msg` schemas and CDR messages. The executive's caller adds belief maps
//! and planner decisions through [`Recorder::log_belief`] and [`Recorder::log_decision`].
//!
//! Messages go into uncompressed chunks that are closed and flushed to the file at least once a
//! second of wall time (and once a second of rover time, and whenever a chunk passes
//! [`RecorderOptions::chunk_bytes`]), so a crash loses at most the last second and a truncated
//! file reads up to its last whole chunk. A failure to write never fails the rover call it
//! happened in: recording stops, a warning is logged, and [`Recorder::finish`] returns the error.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::time::Instant;

use hal::Stamped;
use hal::{
    ArmCamera, CameraModel, Clock, Frame, HalError, Localization, OmniDrive, Pose2, Twist2, UvLamp,
};

use crate::error::DatasetError;
use crate::msgs::{
    schema_text, seconds_to_ns, yaw_to_quaternion, CameraInfoMsg, Header, ImageMsg,
    OccupancyGridMsg, PoseStampedMsg, RosMsg, TwistMsg, BOOL, CAMERA_INFO, IMAGE, OCCUPANCY_GRID,
    POSE_STAMPED, STRING, TWIST,
};
use crate::topics::Topics;

/// Channel metadata keys under which the arm camera's model is stored (on the image channel).
pub(crate) const META_GSD: &str = "continuum.ground_sampling_m";
pub(crate) const META_CX: &str = "continuum.centre_x_m";
pub(crate) const META_CY: &str = "continuum.centre_y_m";
pub(crate) const META_ARENA_X: &str = "continuum.arena_x_m";
pub(crate) const META_ARENA_Y: &str = "continuum.arena_y_m";

/// Settings of a recording.
#[derive(Debug, Clone, PartialEq)]
pub struct RecorderOptions {
    /// Topic names.
    pub topics: Topics,
    /// Close and flush the current chunk after this much wall or rover time, seconds.
    pub flush_interval_s: f64,
    /// Close the current chunk once it holds this many bytes.
    pub chunk_bytes: u64,
    /// The world frame's name in headers.
    pub world_frame: String,
    /// The arena's size (x, y), metres, stored with the log so an evaluation can rebuild the map.
    pub arena_m: Option<(f64, f64)>,
}

impl Default for RecorderOptions {
    fn default() -> Self {
        Self {
            topics: Topics::default(),
            flush_interval_s: 1.0,
            chunk_bytes: 4 << 20,
            world_frame: "map".to_string(),
            arena_m: None,
        }
    }
}

/// What a finished recording holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct RecordingStats {
    /// Messages written.
    pub messages: u64,
    /// Chunk flushes (periodic and final).
    pub flushes: u64,
}

/// The MCAP side of a recording: channels, sequence numbers, periodic flushes.
struct LogWriter {
    path: PathBuf,
    writer: mcap::Writer<BufWriter<File>>,
    channels: BTreeMap<String, (u16, u32)>,
    schemas: BTreeMap<&'static str, u16>,
    options: RecorderOptions,
    camera: CameraModel,
    last_flush_wall: Instant,
    last_flush_rover_s: f64,
    stats: RecordingStats,
    /// Messages on disk at the last flush.
    flushed_messages: u64,
    /// The stamp of the last message written, rover seconds.
    last_stamp_s: f64,
}

impl LogWriter {
    fn err(&self, e: impl std::fmt::Display) -> DatasetError {
        DatasetError::Write {
            path: self.path.display().to_string(),
            detail: e.to_string(),
        }
    }

    fn channel(
        &mut self,
        topic: &str,
        type_name: &'static str,
    ) -> Result<(u16, u32), DatasetError> {
        if let Some(&(id, seq)) = self.channels.get(topic) {
            return Ok((id, seq));
        }
        let schema_id = match self.schemas.get(type_name) {
            Some(&id) => id,
            None => {
                let text = schema_text(type_name).unwrap_or_default();
                let id = self
                    .writer
                    .add_schema(type_name, "ros2msg", text.as_bytes())
                    .map_err(|e| self.err(e))?;
                self.schemas.insert(type_name, id);
                id
            }
        };
        let mut meta = BTreeMap::new();
        if topic == self.options.topics.image {
            meta.insert(
                META_GSD.to_string(),
                self.camera.ground_sampling_m.to_string(),
            );
            meta.insert(META_CX.to_string(), self.camera.centre_x_m.to_string());
            meta.insert(META_CY.to_string(), self.camera.centre_y_m.to_string());
            if let Some((ax, ay)) = self.options.arena_m {
                meta.insert(META_ARENA_X.to_string(), ax.to_string());
                meta.insert(META_ARENA_Y.to_string(), ay.to_string());
            }
        }
        let id = self
            .writer
            .add_channel(schema_id, topic, "cdr", &meta)
            .map_err(|e| self.err(e))?;
        self.channels.insert(topic.to_string(), (id, 0));
        Ok((id, 0))
    }

    fn write(&mut self, topic: &str, stamp_s: f64, msg: &RosMsg) -> Result<(), DatasetError> {
        let (id, seq) = self.channel(topic, msg.type_name())?;
        let t = seconds_to_ns(stamp_s);
        let header = mcap::records::MessageHeader {
            channel_id: id,
            sequence: seq,
            log_time: t,
            publish_time: t,
        };
        self.writer
            .write_to_known_channel(&header, &msg.encode())
            .map_err(|e| self.err(e))?;
        self.channels
            .insert(topic.to_string(), (id, seq.wrapping_add(1)));
        self.stats.messages += 1;
        self.last_stamp_s = stamp_s;
        let rover_due = stamp_s - self.last_flush_rover_s >= self.options.flush_interval_s;
        let wall_due =
            self.last_flush_wall.elapsed().as_secs_f64() >= self.options.flush_interval_s;
        if rover_due || wall_due {
            self.flush(stamp_s)?;
        }
        Ok(())
    }

    fn flush(&mut self, stamp_s: f64) -> Result<(), DatasetError> {
        self.writer.flush().map_err(|e| self.err(e))?;
        self.stats.flushes += 1;
        self.flushed_messages = self.stats.messages;
        self.last_flush_wall = Instant::now();
        self.last_flush_rover_s = stamp_s;
        Ok(())
    }
}

/// A `hal` rover that records everything that passes through it (see the module docs).
pub struct Recorder<R> {
    inner: R,
    log: Option<LogWriter>,
    error: Option<DatasetError>,
    uv_on: bool,
}

impl<R: ArmCamera + Clock> Recorder<R> {
    /// Starts recording `inner` into a new file at `path`.
    pub fn create(path: &Path, inner: R, options: RecorderOptions) -> Result<Self, DatasetError> {
        let io = |e: std::io::Error| DatasetError::Io {
            path: path.display().to_string(),
            detail: e.to_string(),
        };
        let file = File::create(path).map_err(io)?;
        let writer = mcap::WriteOptions::new()
            .profile("ros2")
            .library(concat!("continuum-datasets ", env!("CARGO_PKG_VERSION")))
            .compression(None)
            .chunk_size(Some(options.chunk_bytes))
            .create(BufWriter::new(file))
            .map_err(|e| DatasetError::Write {
                path: path.display().to_string(),
                detail: e.to_string(),
            })?;
        let start_s = inner.now_s();
        let camera = inner.model();
        Ok(Self {
            log: Some(LogWriter {
                path: path.to_path_buf(),
                writer,
                channels: BTreeMap::new(),
                schemas: BTreeMap::new(),
                options,
                camera,
                last_flush_wall: Instant::now(),
                last_flush_rover_s: start_s,
                flushed_messages: 0,
                last_stamp_s: start_s,
                stats: RecordingStats::default(),
            }),
            inner,
            error: None,
            uv_on: false,
        })
    }
}

impl<R> Recorder<R> {
    /// The wrapped rover.
    pub fn inner(&self) -> &R {
        &self.inner
    }

    /// The wrapped rover, mutably (calls made on it directly are not recorded).
    pub fn inner_mut(&mut self) -> &mut R {
        &mut self.inner
    }

    /// The first write error, if recording has stopped.
    pub fn error(&self) -> Option<&DatasetError> {
        self.error.as_ref()
    }

    fn record(&mut self, topic: impl FnOnce(&Topics) -> String, stamp_s: f64, msg: RosMsg) {
        let Some(log) = self.log.as_mut() else {
            return;
        };
        let topic = topic(&log.options.topics);
        if let Err(e) = log.write(&topic, stamp_s, &msg) {
            self.stop(e);
        }
    }

    /// A write failed: the recording stops (what is on disk stays), the rover goes on.
    fn stop(&mut self, e: DatasetError) {
        tracing::warn!("recording stopped: {e}");
        self.error = Some(e);
        self.log = None;
    }

    fn frame_id(&self) -> String {
        self.log
            .as_ref()
            .map(|l| l.options.world_frame.clone())
            .unwrap_or_default()
    }

    /// Writes one belief map on `<belief_prefix><name>`: `probabilities` are row-major from the
    /// map origin (0, 0), each 0..=100 (or -1 for unknown), `width * height` of them.
    pub fn log_belief(
        &mut self,
        stamp_s: f64,
        name: &str,
        width: u32,
        height: u32,
        resolution_m: f64,
        probabilities: &[i8],
    ) -> Result<(), DatasetError> {
        self.log_grid(
            |t| format!("{}{name}", t.belief_prefix),
            stamp_s,
            (width, height, resolution_m),
            probabilities,
        )
    }

    /// Writes the true location type of every cell on the ground-truth topic (values 0, 1, 2,
    /// -1 where unknown; layout as [`Recorder::log_belief`]).
    pub fn log_ground_truth(
        &mut self,
        stamp_s: f64,
        width: u32,
        height: u32,
        resolution_m: f64,
        types: &[i8],
    ) -> Result<(), DatasetError> {
        self.log_grid(
            |t| t.ground_truth.clone(),
            stamp_s,
            (width, height, resolution_m),
            types,
        )
    }

    fn log_grid(
        &mut self,
        topic: impl FnOnce(&Topics) -> String,
        stamp_s: f64,
        (width, height, resolution_m): (u32, u32, f64),
        data: &[i8],
    ) -> Result<(), DatasetError> {
        if data.len() != width as usize * height as usize {
            return Err(DatasetError::Write {
                path: self
                    .log
                    .as_ref()
                    .map(|l| l.path.display().to_string())
                    .unwrap_or_default(),
                detail: format!("{} cells for a {width}x{height} grid", data.len()),
            });
        }
        let msg = RosMsg::OccupancyGrid(OccupancyGridMsg {
            header: Header::at(stamp_s, &self.frame_id()),
            map_load_time: Header::at(stamp_s, ""),
            resolution: resolution_m as f32,
            width,
            height,
            origin_position: [0.0; 3],
            origin_orientation: [0.0, 0.0, 0.0, 1.0],
            data: data.to_vec(),
        });
        self.record(topic, stamp_s, msg);
        self.error.clone().map_or(Ok(()), Err)
    }

    /// Writes one planner decision on the decision topic as `std_msgs/msg/String` whose `data`
    /// is the given JSON text (by convention an object with `step`, `motion`, `sensor`, `pose`
    /// `[x_m, y_m, theta_rad]`, `remaining` and `note`).
    pub fn log_decision(&mut self, stamp_s: f64, json: &str) -> Result<(), DatasetError> {
        self.record(
            |t| t.decision.clone(),
            stamp_s,
            RosMsg::String(json.to_string()),
        );
        self.error.clone().map_or(Ok(()), Err)
    }

    /// Writes what is recorded so far to disk (ends the current chunk), if anything is new:
    /// before a pause in the recording, such as planning, so that a crash in it loses nothing.
    pub fn flush(&mut self) -> Result<(), DatasetError> {
        if let Some(log) = self.log.as_mut() {
            if log.stats.messages > log.flushed_messages {
                if let Err(e) = log.flush(log.last_stamp_s) {
                    self.stop(e);
                }
            }
        }
        self.error.clone().map_or(Ok(()), Err)
    }

    /// Ends the recording (writes the summary) and gives the rover back, with what was written
    /// or the first write error (the file then holds everything up to its last flushed chunk).
    pub fn finish(mut self) -> (R, Result<RecordingStats, DatasetError>) {
        if let Some(e) = self.error.take() {
            return (self.inner, Err(e));
        }
        let Some(mut log) = self.log.take() else {
            return (self.inner, Ok(RecordingStats::default()));
        };
        let result = match log.writer.finish() {
            Ok(_) => {
                log.stats.flushes += 1;
                Ok(log.stats)
            }
            Err(e) => Err(log.err(e)),
        };
        (self.inner, result)
    }
}

impl<R: ArmCamera> ArmCamera for Recorder<R> {
    fn capture(&mut self) -> Result<Frame, HalError> {
        let frame = self.inner.capture()?;
        let msg = RosMsg::Image(ImageMsg {
            header: Header::at(frame.stamp_s, "arm_camera"),
            height: frame.height,
            width: frame.width,
            encoding: frame.encoding.ros_name().to_string(),
            is_bigendian: 0,
            step: frame.width * frame.encoding.channels() as u32,
            data: frame.data.clone(),
        });
        self.record(|t| t.image.clone(), frame.stamp_s, msg);
        let info = camera_info(&frame);
        self.record(Topics::camera_info, frame.stamp_s, info);
        Ok(frame)
    }

    fn model(&self) -> CameraModel {
        self.inner.model()
    }
}

impl<R: UvLamp + Clock> UvLamp for Recorder<R> {
    fn set_uv(&mut self, on: bool) -> Result<(), HalError> {
        let result = self.inner.set_uv(on);
        // A lamp that fails to light is off: record the state it is in, once per change.
        let state = on && result.is_ok();
        if state != self.uv_on || self.log.as_ref().is_some_and(|l| l.stats.messages == 0) {
            self.uv_on = state;
            let now = self.inner.now_s();
            self.record(|t| t.uv_lamp.clone(), now, RosMsg::Bool(state));
        }
        result
    }
}

impl<R: OmniDrive + Clock> OmniDrive for Recorder<R> {
    fn command(&mut self, twist: Twist2) -> Result<(), HalError> {
        self.inner.command(twist)?;
        let now = self.inner.now_s();
        let msg = RosMsg::Twist(TwistMsg {
            linear: [twist.vx_mps, twist.vy_mps, 0.0],
            angular: [0.0, 0.0, twist.wz_radps],
        });
        self.record(|t| t.cmd_vel.clone(), now, msg);
        Ok(())
    }

    fn stop(&mut self) -> Result<(), HalError> {
        self.inner.stop()?;
        let now = self.inner.now_s();
        let msg = RosMsg::Twist(TwistMsg {
            linear: [0.0; 3],
            angular: [0.0; 3],
        });
        self.record(|t| t.cmd_vel.clone(), now, msg);
        Ok(())
    }
}

impl<R: Localization> Localization for Recorder<R> {
    fn pose(&mut self) -> Result<Stamped<Pose2>, HalError> {
        let Stamped {
            value: pose,
            stamp_s,
        } = self.inner.pose()?;
        let msg = RosMsg::PoseStamped(PoseStampedMsg {
            header: Header::at(stamp_s, &self.frame_id()),
            position: [pose.x_m, pose.y_m, 0.0],
            orientation: yaw_to_quaternion(pose.theta_rad),
        });
        self.record(|t| t.pose.clone(), stamp_s, msg);
        Ok(Stamped::new(pose, stamp_s))
    }
}

impl<R: Clock> Clock for Recorder<R> {
    fn now_s(&self) -> f64 {
        self.inner.now_s()
    }

    fn wait(&mut self, dt_s: f64) -> Result<(), HalError> {
        self.inner.wait(dt_s)
    }
}

/// The `camera_info` published with a frame, as a rosbag2 recording of a camera driver has it.
/// Our camera model is a ground sampling distance and a footprint on the ground, not a focal
/// length and a height above it, so the camera is uncalibrated in CameraInfo's terms
/// (`k[0] == 0`, no distortion model): the message carries the image size, and the ground
/// sampling and footprint stay in the image channel's metadata.
fn camera_info(frame: &Frame) -> RosMsg {
    RosMsg::CameraInfo(Box::new(CameraInfoMsg {
        header: Header::at(frame.stamp_s, "arm_camera"),
        height: frame.height,
        width: frame.width,
        distortion_model: String::new(),
        d: Vec::new(),
        k: [0.0; 9],
        r: [0.0; 9],
        p: [0.0; 12],
        binning_x: 0,
        binning_y: 0,
        roi: [0; 4],
        roi_do_rectify: false,
    }))
}

/// The schema names this crate writes, for listings.
pub const WRITTEN_TYPES: [&str; 7] = [
    IMAGE,
    CAMERA_INFO,
    POSE_STAMPED,
    TWIST,
    BOOL,
    STRING,
    OCCUPANCY_GRID,
];
