//! The one error type of the crate: every message-level error names the topic, the sequence
//! number and the log time of the message it is about.

/// What can go wrong reading or writing a log.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DatasetError {
    /// The file cannot be read or written.
    #[error("{path}: {detail}")]
    Io {
        /// The file.
        path: String,
        /// The operating system's message.
        detail: String,
    },
    /// The file is not MCAP, or breaks off / is damaged after some messages.
    #[error("{path}: {detail} (after {messages_read} readable messages)")]
    Corrupt {
        /// The file.
        path: String,
        /// Messages read before the damage.
        messages_read: usize,
        /// What the MCAP reader reports.
        detail: String,
    },
    /// The file's data section is no longer what was written, although no damaged record
    /// explains it: the data-end CRC fails, a chunk repeats an earlier one, or the chunks
    /// disagree with the summary's chunk index (chunks were repeated, removed or moved).
    #[error("{path}: {detail}")]
    Inconsistent {
        /// The file.
        path: String,
        /// What does not agree, with byte offsets.
        detail: String,
    },
    /// The log and what was given do not make a camera model.
    #[error("{path}: camera model: {detail}")]
    Camera {
        /// The file.
        path: String,
        /// What is missing or wrong.
        detail: String,
    },
    /// A message whose schema we cannot decode.
    #[error("message {sequence} on {topic} at log time {log_time_s:.6} s: unknown schema `{schema}` (encoding `{encoding}`)")]
    UnknownSchema {
        /// The topic.
        topic: String,
        /// The message's sequence number.
        sequence: u32,
        /// Its log time, seconds.
        log_time_s: f64,
        /// The schema name.
        schema: String,
        /// The message encoding.
        encoding: String,
    },
    /// A message of a known type whose content cannot be used.
    #[error("message {sequence} on {topic} at log time {log_time_s:.6} s: {detail}")]
    BadMessage {
        /// The topic.
        topic: String,
        /// The message's sequence number.
        sequence: u32,
        /// Its log time, seconds.
        log_time_s: f64,
        /// What is wrong.
        detail: String,
    },
    /// A field data set (manifest and images) that cannot be used.
    #[error("{path}{}: {detail}", line.map(|l| format!(":{l}")).unwrap_or_default())]
    Field {
        /// The file.
        path: String,
        /// The manifest line, counting the header as line 1.
        line: Option<usize>,
        /// What is wrong.
        detail: String,
    },
    /// Writing the log failed.
    #[error("recording {path}: {detail}")]
    Write {
        /// The file.
        path: String,
        /// What failed.
        detail: String,
    },
}
