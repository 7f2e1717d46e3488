//! Recovery of a recording that was killed (no summary, no footer) or damaged: every message
//! that can be read intact (from top-level records and whole chunks, found by the same bounded
//! walk as reading) is written again with its schema and channel, and the file's attachments
//! and metadata, into a whole MCAP file (chunks, indexes, summary, footer) by `mcap::Writer`,
//! which the seeking readers open. Chunks that repeat an earlier one byte for byte are left out.

use std::collections::BTreeSet;
use std::fmt;
use std::fs::File;
use std::io::{BufWriter, Seek, Write};
use std::path::{Path, PathBuf};

use crate::error::DatasetError;
use crate::scan::{scan, After};

/// What a recovery kept and where it stopped.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RecoveryReport {
    /// Messages written.
    pub messages: usize,
    /// Channels written.
    pub channels: usize,
    /// Schemas written.
    pub schemas: usize,
    /// Chunks of the input read whole.
    pub chunks: usize,
    /// Attachments and metadata records written.
    pub attachments_and_metadata: usize,
    /// Where reading stopped before the end of the data section, and why.
    pub stopped: Option<String>,
    /// Damaged places read past (the first few), and how many there were.
    pub skipped: (Vec<String>, usize),
    /// Chunks left out because they repeat an earlier one.
    pub repeated_chunks: usize,
    /// What did not agree in the input although nothing in it was damaged (the data-end CRC,
    /// the summary's chunk index): why the file needed recovering.
    pub inconsistencies: Vec<String>,
}

impl fmt::Display for RecoveryReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "kept {} messages on {} channels ({} whole chunks read)",
            self.messages, self.channels, self.chunks
        )?;
        match &self.stopped {
            Some(why) => write!(f, "; stopped at {why}")?,
            None => write!(f, "; read to the end of the data")?,
        }
        let (skipped, n) = &self.skipped;
        if let Some(first) = skipped.first() {
            write!(f, "; skipped {n} damaged places (first: {first})")?;
        }
        if self.repeated_chunks > 0 {
            write!(
                f,
                "; left out {} chunks repeating earlier ones",
                self.repeated_chunks
            )?;
        }
        if let Some(first) = self.inconsistencies.first() {
            write!(f, "; the input was inconsistent: {first}")?;
        }
        Ok(())
    }
}

/// Recovers `input` into a new file `output` (written beside it under a temporary name, then
/// renamed). `output` may not be `input`.
pub fn recover(input: &Path, output: &Path) -> Result<RecoveryReport, DatasetError> {
    if same_file(input, output) {
        return Err(DatasetError::Io {
            path: output.display().to_string(),
            detail: format!(
                "is the input {}: recovery writes a new file and never overwrites what it recovers",
                input.display()
            ),
        });
    }
    let bytes = std::fs::read(input).map_err(|e| DatasetError::Io {
        path: input.display().to_string(),
        detail: e.to_string(),
    })?;
    let write_err = |path: &Path, e: &dyn fmt::Display| DatasetError::Write {
        path: path.display().to_string(),
        detail: e.to_string(),
    };
    let partial = partial_path(output);
    let file = File::create(&partial).map_err(|e| write_err(&partial, &e))?;
    let result =
        recover_bytes(&input.display().to_string(), &bytes, BufWriter::new(file)).map_err(|e| {
            match e {
                DatasetError::Write { detail, .. } => write_err(output, &detail),
                other => other,
            }
        });
    let renamed = result.and_then(|report| {
        std::fs::rename(&partial, output)
            .map(|()| report)
            .map_err(|e| write_err(output, &e))
    });
    if renamed.is_err() {
        let _ = std::fs::remove_file(&partial);
    }
    renamed
}

/// Recovers the MCAP file `bytes` (named `name` in errors) into `out`. An error when the input
/// is not MCAP or holds no readable message, or when writing fails.
pub fn recover_bytes<W: Write + Seek>(
    name: &str,
    bytes: &[u8],
    out: W,
) -> Result<RecoveryReport, DatasetError> {
    let scan = scan(bytes).map_err(|detail| DatasetError::Corrupt {
        path: name.to_string(),
        messages_read: 0,
        detail,
    })?;
    let stop = scan.damage.iter().find(|d| d.after == After::Stopped);
    if scan.messages.is_empty() {
        let detail = match stop.or(scan.damage.first()) {
            Some(d) => format!("no message can be read: {}", d.detail),
            None => "no message to recover".to_string(),
        };
        return Err(DatasetError::Corrupt {
            path: name.to_string(),
            messages_read: 0,
            detail,
        });
    }
    // The output has no name here: `recover` puts the file's on these errors.
    let unnamed = format!("the recovery of {name}");
    let write = |e: mcap::McapError| DatasetError::Write {
        path: unnamed.clone(),
        detail: e.to_string(),
    };
    let mut writer = mcap::WriteOptions::new()
        .profile(scan.profile.as_str())
        .library(concat!("continuum-datasets ", env!("CARGO_PKG_VERSION")))
        .compression(None)
        .create(out)
        .map_err(write)?;
    let mut schemas = 0;
    let mut inconsistencies = scan.inconsistencies.clone();
    for (&id, (header, data)) in &scan.schemas {
        writer
            .add_schema_with_id(id, &header.name, &header.encoding, data)
            .map_err(write)?;
        schemas += 1;
    }
    let mut channels = BTreeSet::new();
    for (&id, c) in &scan.channels {
        let added =
            writer.add_channel_with_id(id, c.schema_id, &c.topic, &c.message_encoding, &c.metadata);
        match added {
            Ok(_) => {
                channels.insert(id);
            }
            // Only a channel from the summary can name a schema nobody defines.
            Err(e) => inconsistencies.push(format!("channel {id} ({}) left out: {e}", c.topic)),
        }
    }
    let mut messages = 0;
    for m in &scan.messages {
        if channels.contains(&m.header.channel_id) {
            writer
                .write_to_known_channel(&m.header, m.data)
                .map_err(write)?;
            messages += 1;
        }
    }
    for a in &scan.attachments {
        writer.attach(a).map_err(write)?;
    }
    for m in &scan.metadata {
        writer.write_metadata(m).map_err(write)?;
    }
    writer.finish().map_err(write)?;
    writer
        .into_inner()
        .flush()
        .map_err(|e| DatasetError::Write {
            path: unnamed.clone(),
            detail: e.to_string(),
        })?;
    let skipped: Vec<String> = scan
        .damage
        .iter()
        .filter(|d| matches!(d.after, After::ReadOn(_)))
        .take(3)
        .map(|d| d.detail.clone())
        .collect();
    Ok(RecoveryReport {
        messages,
        channels: channels.len(),
        schemas,
        chunks: scan.chunks,
        attachments_and_metadata: scan.attachments.len() + scan.metadata.len(),
        stopped: stop.map(|d| format!("byte {}: {}", d.offset, d.detail)),
        skipped: (skipped, scan.skipped_places),
        repeated_chunks: scan.repeated_chunks.len(),
        inconsistencies,
    })
}

/// Where the output is written before it is complete.
fn partial_path(output: &Path) -> PathBuf {
    let mut name = output.file_name().unwrap_or_default().to_os_string();
    name.push(".partial");
    output.with_file_name(name)
}

/// Whether two paths name one file (through links too); false when either does not exist.
fn same_file(a: &Path, b: &Path) -> bool {
    let (Ok(ma), Ok(mb)) = (std::fs::metadata(a), std::fs::metadata(b)) else {
        return false;
    };
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt as _;
        ma.dev() == mb.dev() && ma.ino() == mb.ino()
    }
    #[cfg(not(unix))]
    {
        let _ = (ma, mb);
        matches!(
            (std::fs::canonicalize(a), std::fs::canonicalize(b)),
            (Ok(x), Ok(y)) if x == y
        )
    }
}
