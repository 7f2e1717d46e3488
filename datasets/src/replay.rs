//! Replay: the `hal` traits played from a recorded log (ours, or a rosbag2 MCAP with configured
//! topic names). `capture` returns the next recorded frame; `pose` the recorded pose at or just
//! before the last frame returned; the clock stands at that frame's stamp, and `wait` moves it on
//! without skipping frames. Drive commands, `stop` and the lamp are accepted and ignored: the
//! recording already holds what the rover did. After the last frame every sensor call is
//! `HalError::Disconnected`. Frames that cannot be used (bad size, unknown encoding) are skipped
//! and kept in [`Replay::problems`]. The camera model comes from the caller's settings, the
//! log's `camera_info` and the image channel's metadata (see `camera`).

use std::path::Path;

use hal::Stamped;
use hal::{
    ArmCamera, CameraModel, Clock, Frame, HalError, Localization, OmniDrive, Pose2, Twist2, UvLamp,
};

use crate::camera::{camera_model, CameraOrigin, CameraSettings};
use crate::error::DatasetError;
use crate::msgs::RosMsg;
use crate::reader::{read_log, LogContents};
use crate::recorder::{META_ARENA_X, META_ARENA_Y};
use crate::topics::Topics;

/// One recorded frame with what was known when it was taken.
#[derive(Debug, Clone, PartialEq)]
pub struct RecordedFrame {
    /// The frame.
    pub frame: Frame,
    /// Whether the UV lamp was on (the last lamp message at or before the frame).
    pub uv_on: bool,
    /// The recorded pose at or just before the frame, with its stamp, if any.
    pub pose: Option<Stamped<Pose2>>,
    /// The message's sequence number.
    pub sequence: u32,
}

/// A rover that plays a log.
#[derive(Debug, Clone)]
pub struct Replay {
    frames: Vec<RecordedFrame>,
    next: usize,
    now_s: f64,
    camera: CameraModel,
    camera_origin: CameraOrigin,
    arena_m: Option<(f64, f64)>,
    problems: Vec<DatasetError>,
}

impl Replay {
    /// Opens a log file (see [`Replay::from_contents`]).
    pub fn open(
        path: &Path,
        topics: &Topics,
        camera: &CameraSettings,
    ) -> Result<Self, DatasetError> {
        Self::from_contents(&read_log(path)?, topics, camera)
    }

    /// Builds a replay from a read log. The camera model is built from `camera`, the log's
    /// `camera_info` and the image channel's metadata (see [`CameraSettings`]); a log with no
    /// usable frame, or without the ground sampling anywhere, is an error.
    pub fn from_contents(
        contents: &LogContents,
        topics: &Topics,
        camera: &CameraSettings,
    ) -> Result<Self, DatasetError> {
        let mut problems: Vec<DatasetError> = contents.damage.iter().cloned().collect();
        // Poses and lamp states in log order, then frames matched against them.
        let mut poses: Vec<Stamped<Pose2>> = Vec::new();
        // The lamp's state when each image was logged, in log order: the lamp is switched on,
        // the frame taken and the lamp switched off at one instant of the rover's clock, so
        // only the order of the messages tells which frames were UV-lit.
        let mut lamp_on = false;
        let mut images = Vec::new();
        for m in &contents.messages {
            if m.topic == topics.pose {
                match m.pose() {
                    Ok(p) if p.value.is_finite() => poses.push(p),
                    Ok(_) => problems.push(m.error("non-finite pose")),
                    Err(e) => problems.push(e),
                }
            } else if m.topic == topics.uv_lamp {
                match m.decode() {
                    Ok(RosMsg::Bool(on)) => lamp_on = on,
                    Ok(other) => problems.push(m.error(format!(
                        "expected std_msgs/msg/Bool, found {}",
                        other.type_name()
                    ))),
                    Err(e) => problems.push(e),
                }
            } else if m.topic == topics.image {
                images.push((m, lamp_on));
            }
        }
        poses.sort_by(|a, b| a.stamp_s.total_cmp(&b.stamp_s));
        let mut arena_m = None;
        let metadata = images
            .first()
            .map(|(m, _)| m.channel_metadata.clone())
            .unwrap_or_default();
        let mut frames = Vec::new();
        for (m, uv_on) in images {
            let meta = &m.channel_metadata;
            let num = |k: &str| meta.get(k).and_then(|v| v.parse::<f64>().ok());
            if let (Some(ax), Some(ay)) = (num(META_ARENA_X), num(META_ARENA_Y)) {
                arena_m = Some((ax, ay));
            }
            let frame = match m.frame() {
                Ok(f) => f,
                Err(e) => {
                    problems.push(e);
                    continue;
                }
            };
            let j = poses.partition_point(|p| p.stamp_s <= frame.stamp_s);
            let pose = (j > 0).then(|| poses[j - 1]);
            frames.push(RecordedFrame {
                frame,
                uv_on,
                pose,
                sequence: m.sequence,
            });
        }
        frames.sort_by(|a, b| a.frame.stamp_s.total_cmp(&b.frame.stamp_s));
        if frames.is_empty() {
            let why = problems
                .first()
                .map(|p| format!(" (first problem: {p})"))
                .unwrap_or_default();
            return Err(DatasetError::Corrupt {
                path: contents.path.clone(),
                messages_read: contents.messages.len(),
                detail: format!("no usable frame on {}{why}", topics.image),
            });
        }
        let first = &frames[0].frame;
        let size = (first.width, first.height);
        let now_s = first.stamp_s;
        let (camera, camera_origin) =
            camera_model(contents, topics, camera, size, &metadata, &mut problems)?;
        Ok(Self {
            frames,
            next: 0,
            now_s,
            camera,
            camera_origin,
            arena_m,
            problems,
        })
    }

    /// Where the camera model's ground sampling and footprint centre came from.
    pub fn camera_origin(&self) -> CameraOrigin {
        self.camera_origin
    }

    /// Usable frames in the log.
    pub fn frame_count(&self) -> usize {
        self.frames.len()
    }

    /// Frames not yet returned.
    pub fn remaining(&self) -> usize {
        self.frames.len() - self.next
    }

    /// What in the log could not be used.
    pub fn problems(&self) -> &[DatasetError] {
        &self.problems
    }

    /// The arena size stored with the log, if any.
    pub fn arena_m(&self) -> Option<(f64, f64)> {
        self.arena_m
    }

    /// The next frame with its lamp state and pose; `None` at the end of the log.
    pub fn next_recorded(&mut self) -> Option<&RecordedFrame> {
        let f = self.frames.get(self.next)?;
        self.next += 1;
        self.now_s = self.now_s.max(f.frame.stamp_s);
        Some(f)
    }

    fn last(&self) -> Option<&RecordedFrame> {
        self.next.checked_sub(1).and_then(|i| self.frames.get(i))
    }

    fn end(what: &str) -> HalError {
        HalError::Disconnected {
            what: what.to_string(),
            detail: "end of the replayed log".to_string(),
        }
    }
}

impl ArmCamera for Replay {
    fn capture(&mut self) -> Result<Frame, HalError> {
        self.next_recorded()
            .map(|f| f.frame.clone())
            .ok_or_else(|| Self::end("arm camera"))
    }

    fn model(&self) -> CameraModel {
        self.camera
    }
}

impl Localization for Replay {
    fn pose(&mut self) -> Result<Stamped<Pose2>, HalError> {
        let current = self.last().or_else(|| self.frames.first());
        match current.and_then(|f| f.pose) {
            Some(p) => Ok(p),
            None => Err(HalError::Timeout {
                what: "localisation (replay: no pose recorded before this frame)".to_string(),
                after_s: 0.0,
            }),
        }
    }
}

impl OmniDrive for Replay {
    fn command(&mut self, _twist: Twist2) -> Result<(), HalError> {
        Ok(())
    }

    fn stop(&mut self) -> Result<(), HalError> {
        Ok(())
    }
}

impl UvLamp for Replay {
    fn set_uv(&mut self, _on: bool) -> Result<(), HalError> {
        Ok(())
    }
}

impl Clock for Replay {
    fn now_s(&self) -> f64 {
        self.now_s
    }

    fn wait(&mut self, dt_s: f64) -> Result<(), HalError> {
        if !(dt_s.is_finite() && dt_s >= 0.0) {
            return Err(HalError::InvalidCommand {
                what: "replay clock".to_string(),
                detail: format!("wait of {dt_s} s"),
            });
        }
        self.now_s += dt_s;
        Ok(())
    }
}
