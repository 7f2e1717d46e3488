//! Reading a log: every message up to the first damage, with the damage reported as an error
//! that says how far the file was readable; decoding of each message with errors that name it.

use std::collections::BTreeMap;
use std::path::Path;
use std::sync::Arc;

use hal::{Frame, PixelEncoding, Pose2};

use crate::error::DatasetError;
use crate::msgs::{quaternion_to_yaw, ImageMsg, PoseStampedMsg, RosMsg};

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
    pub fn pose(&self) -> Result<(Pose2, f64), DatasetError> {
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
pub fn planar(p: &PoseStampedMsg) -> (Pose2, f64) {
    (
        Pose2::new(
            p.position[0],
            p.position[1],
            quaternion_to_yaw(p.orientation),
        ),
        p.header.stamp_s(),
    )
}

/// An image message as a tightly packed frame; row padding (`step` beyond the row) is removed.
pub fn image_to_frame(img: &ImageMsg) -> Result<Frame, String> {
    let encoding = PixelEncoding::from_ros_name(&img.encoding).ok_or_else(|| {
        format!(
            "image encoding `{}` is not supported (rgb8, bgr8, mono8)",
            img.encoding
        )
    })?;
    let row = img.width as usize * encoding.channels();
    let step = img.step as usize;
    let expected = step * img.height as usize;
    if step < row || img.data.len() != expected {
        return Err(format!(
            "image data of {} bytes does not match {}x{} {} with step {} (expected {} bytes, rows of at least {row})",
            img.data.len(),
            img.width,
            img.height,
            img.encoding,
            img.step,
            expected
        ));
    }
    let data = if step == row {
        img.data.clone()
    } else {
        img.data
            .chunks(step)
            .flat_map(|r| r[..row].iter().copied())
            .collect()
    };
    Frame::new(img.header.stamp_s(), img.width, img.height, encoding, data)
        .map_err(|e| e.to_string())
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
}

/// Reads a log file (see [`read_log_bytes`]).
pub fn read_log(path: &Path) -> Result<LogContents, DatasetError> {
    let bytes = std::fs::read(path).map_err(|e| DatasetError::Io {
        path: path.display().to_string(),
        detail: e.to_string(),
    })?;
    read_log_bytes(&path.display().to_string(), &bytes)
}

/// Reads every message of an MCAP file held in memory. A file that is not MCAP at all (or has no
/// readable message) is an error; a damaged file returns the messages it could read (those
/// before a cut, or every intact chunk when its summary survived) and the first damage in
/// [`LogContents::damage`].
pub fn read_log_bytes(path: &str, bytes: &[u8]) -> Result<LogContents, DatasetError> {
    let corrupt = |n: usize, e: mcap::McapError| DatasetError::Corrupt {
        path: path.to_string(),
        messages_read: n,
        detail: e.to_string(),
    };
    let stream =
        mcap::MessageStream::new_with_options(bytes, mcap::read::Options::ValidateChunkCrcs.into())
            .map_err(|e| corrupt(0, e))?;
    let mut messages = Vec::new();
    let mut metas: BTreeMap<u16, Arc<BTreeMap<String, String>>> = BTreeMap::new();
    let mut damage = None;
    for item in stream {
        match item {
            Ok(m) => messages.push(log_message(&mut metas, m)),
            Err(e) => {
                damage = Some(corrupt(messages.len(), e));
                break;
            }
        }
    }
    // Damage before the end of a file whose summary survived (a corrupt chunk, not a cut): read
    // chunk by chunk through the summary's index, skipping only the damaged chunks.
    let recovered = damage.as_ref().and_then(|_| read_by_chunks(path, bytes));
    let mut contents = recovered.unwrap_or(LogContents {
        path: path.to_string(),
        messages,
        damage: None,
    });
    if contents.damage.is_none() {
        contents.damage = damage; // the stream's damage, outside any chunk the index reads
    }
    match contents.damage {
        Some(d) if contents.messages.is_empty() => Err(d),
        _ => Ok(contents),
    }
}

fn log_message(
    metas: &mut BTreeMap<u16, Arc<BTreeMap<String, String>>>,
    m: mcap::Message<'_>,
) -> LogMessage {
    let meta = metas
        .entry(m.channel.id)
        .or_insert_with(|| Arc::new(m.channel.metadata.clone()))
        .clone();
    LogMessage {
        topic: m.channel.topic.clone(),
        schema: m
            .channel
            .schema
            .as_ref()
            .map(|s| s.name.clone())
            .unwrap_or_default(),
        encoding: m.channel.message_encoding.clone(),
        sequence: m.sequence,
        log_time_ns: m.log_time,
        data: m.data.into_owned(),
        channel_metadata: meta,
    }
}

/// The messages of every intact chunk, in file order, when the file has a readable summary
/// with a chunk index; the first damaged chunk is reported as the damage. `None` when there is
/// no usable summary.
fn read_by_chunks(path: &str, bytes: &[u8]) -> Option<LogContents> {
    let summary = mcap::Summary::read(bytes).ok()??;
    if summary.chunk_indexes.is_empty() {
        return None;
    }
    let mut chunks = summary.chunk_indexes.clone();
    chunks.sort_by_key(|c| c.chunk_start_offset);
    let mut metas = BTreeMap::new();
    let mut messages = Vec::new();
    let (mut bad, mut first_error) = (0usize, None);
    for index in &chunks {
        let before = messages.len();
        // The index itself may be damaged: a chunk must lie inside the file.
        let inside = index
            .chunk_start_offset
            .checked_add(index.chunk_length)
            .is_some_and(|end| index.chunk_length >= 9 && end <= bytes.len() as u64);
        if !inside {
            bad += 1;
            first_error.get_or_insert((
                before,
                format!(
                    "a chunk index points outside the file (offset {}, length {})",
                    index.chunk_start_offset, index.chunk_length
                ),
            ));
            continue;
        }
        if let Some(detail) = chunk_crc_mismatch(bytes, index) {
            bad += 1;
            first_error.get_or_insert((before, detail));
            continue;
        }
        let result = summary.stream_chunk(bytes, index).and_then(|iter| {
            let mut chunk = Vec::new();
            for m in iter {
                chunk.push(log_message(&mut metas, m?));
            }
            Ok(chunk)
        });
        match result {
            Ok(chunk) => messages.extend(chunk),
            Err(e) => {
                bad += 1;
                first_error.get_or_insert((before, e.to_string()));
            }
        }
    }
    let damage = first_error.map(|(n, detail)| DatasetError::Corrupt {
        path: path.to_string(),
        messages_read: n,
        detail: format!(
            "{detail}; {bad} of {} chunks damaged and skipped, the rest read",
            chunks.len()
        ),
    });
    Some(LogContents {
        path: path.to_string(),
        messages,
        damage,
    })
}

/// A description of the damage when an uncompressed chunk's CRC does not match its records,
/// checked before its records are parsed (a compressed chunk's damage shows when it is
/// decompressed). `index` lies inside `bytes`.
fn chunk_crc_mismatch(bytes: &[u8], index: &mcap::records::ChunkIndex) -> Option<String> {
    let start = usize::try_from(index.chunk_start_offset)
        .ok()?
        .checked_add(9)?; // opcode, length
    let end = usize::try_from(index.chunk_start_offset.checked_add(index.chunk_length)?).ok()?;
    let record = mcap::parse_record(mcap::records::op::CHUNK, bytes.get(start..end)?).ok()?;
    let mcap::records::Record::Chunk { header, data } = record else {
        return None;
    };
    let crc = crc32fast::hash(&data);
    (header.compression.is_empty()
        && header.uncompressed_crc != 0
        && crc != header.uncompressed_crc)
        .then(|| {
            format!(
                "the chunk at byte {} fails its CRC (saved {:08x}, computed {crc:08x})",
                index.chunk_start_offset, header.uncompressed_crc
            )
        })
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
