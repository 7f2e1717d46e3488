//! Reading a log: every readable message, with the damage reported as an error that says how
//! far the file was readable (the bounded walk over the file is in `scan`); decoding of each
//! message with errors that name it.

use std::collections::BTreeMap;
use std::path::Path;
use std::sync::Arc;

use hal::{Frame, Pose2, Stamped};

use crate::error::DatasetError;
use crate::msgs::{quaternion_to_yaw, ImageMsg, PoseStampedMsg, RosMsg};
use crate::scan::{scan, After};

/// One raw message of a log with its channel.
#[derive(Debug, Clone)]
pub struct LogMessage {
    /// The topic.
    pub topic: String,
    /// The schema name (`sensor_msgs/msg/Image`), empty when the channel has none.
    pub schema: String,
    /// The message encoding (`cdr`).
    pub encoding: String,
    /// The sequence number within its channel.
    pub sequence: u32,
    /// Log time, nanoseconds.
    pub log_time_ns: u64,
    /// The serialised message.
    pub data: Vec<u8>,
    /// The channel's metadata.
    pub channel_metadata: Arc<BTreeMap<String, String>>,
}

impl LogMessage {
    /// Log time, seconds.
    pub fn log_time_s(&self) -> f64 {
        self.log_time_ns as f64 * 1e-9
    }

    /// An error about this message.
    pub fn error(&self, detail: impl Into<String>) -> DatasetError {
        DatasetError::BadMessage {
            topic: self.topic.clone(),
            sequence: self.sequence,
            log_time_s: self.log_time_s(),
            detail: detail.into(),
        }
    }

    /// Decodes the message (CDR messages of the types in [`crate::msgs`] only).
    pub fn decode(&self) -> Result<RosMsg, DatasetError> {
        let unknown = || DatasetError::UnknownSchema {
            topic: self.topic.clone(),
            sequence: self.sequence,
            log_time_s: self.log_time_s(),
            schema: self.schema.clone(),
            encoding: self.encoding.clone(),
        };
        if self.encoding != "cdr" {
            return Err(unknown());
        }
        match RosMsg::decode(&self.schema, &self.data) {
            None => Err(unknown()),
            Some(Err(detail)) => Err(self.error(detail)),
            Some(Ok(m)) => Ok(m),
        }
    }

    /// Decodes an image message into a frame, checking its size against its encoding.
    pub fn frame(&self) -> Result<Frame, DatasetError> {
        match self.decode()? {
            RosMsg::Image(img) => image_to_frame(&img).map_err(|d| self.error(d)),
            other => Err(self.error(format!("expected an image, found {}", other.type_name()))),
        }
    }

    /// Decodes a pose message (`PoseStamped` or `Odometry`): the planar pose (yaw from the
    /// quaternion) and its header stamp.
    pub fn pose(&self) -> Result<Stamped<Pose2>, DatasetError> {
        match self.decode()? {
            RosMsg::PoseStamped(p) => Ok(planar(&p)),
            RosMsg::Odometry(o) => Ok(planar(&PoseStampedMsg {
                header: o.header,
                position: o.position,
                orientation: o.orientation,
            })),
            other => Err(self.error(format!("expected a pose, found {}", other.type_name()))),
        }
    }
}

/// The planar pose of a pose message and its stamp, seconds.
pub fn planar(p: &PoseStampedMsg) -> Stamped<Pose2> {
    Stamped::new(
        Pose2::new(
            p.position[0],
            p.position[1],
            quaternion_to_yaw(p.orientation),
        ),
        p.header.stamp_s(),
    )
}

/// An image message as a tightly packed frame; row padding (`step` beyond the row) is removed.
/// The layout is checked as the ROS 2 backend checks what it receives ([`hal::RowImage`]), up to
/// [`hal::MAX_IMAGE_BYTES`].
pub fn image_to_frame(img: &ImageMsg) -> Result<Frame, String> {
    hal::RowImage {
        width: img.width,
        height: img.height,
        encoding: &img.encoding,
        step: img.step,
        data: &img.data,
    }
    .to_frame(img.header.stamp_s(), hal::MAX_IMAGE_BYTES)
    .map_err(|d| format!("image: {d}"))
}

/// Every readable message of a log, in file order, and the damage that ended it early, if any.
#[derive(Debug, Clone)]
pub struct LogContents {
    /// The file (for messages).
    pub path: String,
    /// Messages up to the end or the damage.
    pub messages: Vec<LogMessage>,
    /// Why reading stopped before the end of the file.
    pub damage: Option<DatasetError>,
    /// Whether the damage may have cost messages: it lies in the data section (where reading
    /// stopped or skipped ahead), not only in the summary or footer after it.
    pub messages_missing: bool,
}

/// Reads a log file (see [`read_log_bytes`]).
pub fn read_log(path: &Path) -> Result<LogContents, DatasetError> {
    let bytes = std::fs::read(path).map_err(|e| DatasetError::Io {
        path: path.display().to_string(),
        detail: e.to_string(),
    })?;
    read_log_bytes(&path.display().to_string(), &bytes)
}

/// Reads every message of an MCAP file held in memory, whatever the bytes: never a panic, and
/// memory in proportion to the file, never to what a length field in it claims.
///
/// A file that is not MCAP, that has no readable message, or whose data section is no longer
/// what was written ([`DatasetError::Inconsistent`]: the data-end CRC fails although every chunk
/// is intact, a chunk repeats an earlier one, the chunks disagree with the summary's chunk
/// index) is an error. A file cut short, or damaged in places that can be located (a record
/// running past the end, a chunk failing its CRC), returns what it could read (up to the cut,
/// or every intact chunk when the summary's chunk index survived) and the first damage in
/// [`LogContents::damage`].
pub fn read_log_bytes(path: &str, bytes: &[u8]) -> Result<LogContents, DatasetError> {
    let scan = scan(bytes).map_err(|detail| DatasetError::Corrupt {
        path: path.to_string(),
        messages_read: 0,
        detail,
    })?;
    if !scan.inconsistencies.is_empty() {
        return Err(DatasetError::Inconsistent {
            path: path.to_string(),
            detail: scan.inconsistencies.join("; "),
        });
    }
    let mut metas: BTreeMap<u16, Arc<BTreeMap<String, String>>> = BTreeMap::new();
    let mut messages = Vec::with_capacity(scan.messages.len());
    for m in &scan.messages {
        // The scan accepts a message only on a channel it knows.
        let Some(channel) = scan.channels.get(&m.header.channel_id) else {
            continue;
        };
        let meta = metas
            .entry(channel.id)
            .or_insert_with(|| Arc::new(channel.metadata.clone()))
            .clone();
        let schema = scan
            .schemas
            .get(&channel.schema_id)
            .map(|(h, _)| h.name.clone())
            .unwrap_or_default();
        messages.push(LogMessage {
            topic: channel.topic.clone(),
            schema,
            encoding: channel.message_encoding.clone(),
            sequence: m.header.sequence,
            log_time_ns: m.header.log_time,
            data: m.data.to_vec(),
            channel_metadata: meta,
        });
    }
    let damage = scan.damage.first().map(|first| {
        // Past the first hundred, places read past are counted, not listed.
        let listed = scan
            .damage
            .iter()
            .filter(|d| matches!(d.after, After::ReadOn(_)));
        let more = scan.damage.len() - 1 + (scan.skipped_places - listed.count());
        let resumed = match first.after {
            After::ReadOn(at) => format!("; read on from byte {at}"),
            After::Stopped | After::PastData => String::new(),
        };
        let others = match more {
            0 => String::new(),
            n => format!("; {n} more damaged places"),
        };
        DatasetError::Corrupt {
            path: path.to_string(),
            messages_read: first.messages_before,
            detail: format!("{}{resumed}{others}", first.detail),
        }
    });
    let messages_missing = scan
        .damage
        .iter()
        .any(|d| !matches!(d.after, After::PastData));
    match damage {
        Some(d) if messages.is_empty() => Err(d),
        damage => Ok(LogContents {
            path: path.to_string(),
            messages,
            damage,
            messages_missing,
        }),
    }
}

/// One topic of a log.
#[derive(Debug, Clone, PartialEq)]
pub struct TopicInfo {
    /// The topic.
    pub topic: String,
    /// Its schema name.
    pub schema: String,
    /// Messages on it.
    pub count: usize,
    /// First log time, seconds.
    pub first_s: f64,
    /// Last log time, seconds.
    pub last_s: f64,
}

/// What is in a log: its topics (sorted by name), message count and time span.
#[derive(Debug, Clone, PartialEq)]
pub struct LogInfo {
    /// Topics, sorted by name.
    pub topics: Vec<TopicInfo>,
    /// Messages.
    pub messages: usize,
    /// First log time, seconds (0 for an empty log).
    pub start_s: f64,
    /// Last log time, seconds.
    pub end_s: f64,
}

impl LogInfo {
    /// Summarises the readable part of a log.
    pub fn of(contents: &LogContents) -> Self {
        let mut topics: BTreeMap<&str, TopicInfo> = BTreeMap::new();
        let (mut start, mut end) = (f64::INFINITY, f64::NEG_INFINITY);
        for m in &contents.messages {
            let t = m.log_time_s();
            start = start.min(t);
            end = end.max(t);
            let e = topics.entry(&m.topic).or_insert_with(|| TopicInfo {
                topic: m.topic.clone(),
                schema: m.schema.clone(),
                count: 0,
                first_s: t,
                last_s: t,
            });
            e.count += 1;
            e.first_s = e.first_s.min(t);
            e.last_s = e.last_s.max(t);
        }
        if contents.messages.is_empty() {
            (start, end) = (0.0, 0.0);
        }
        Self {
            topics: topics.into_values().collect(),
            messages: contents.messages.len(),
            start_s: start,
            end_s: end,
        }
    }

    /// Time from the first to the last message, seconds.
    pub fn duration_s(&self) -> f64 {
        self.end_s - self.start_s
    }
}
