//! The end of an MCAP file, read without trusting it: the footer and the summary section it
//! points to (schemas, channels, the chunk index, statistics), every offset and length checked
//! against the file before it is used.

use std::collections::BTreeMap;

use mcap::records::{self, op, Record};

use crate::records::{parse, RecordWalk};

/// Opcode, length field and the footer's 20 bytes.
const FOOTER_RECORD: usize = 9 + 20;

/// The footer: where the summary starts (0: none) and the summary's CRC.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct FooterAt {
    /// Byte offset of the footer record.
    pub offset: u64,
    /// The footer.
    pub footer: records::Footer,
}

/// What a file's summary section holds.
#[derive(Debug, Clone, Default)]
pub(crate) struct SummaryView {
    /// Schemas by id: header and data.
    pub schemas: BTreeMap<u16, (records::SchemaHeader, Vec<u8>)>,
    /// Channels by id.
    pub channels: BTreeMap<u16, records::Channel>,
    /// The chunk index, in file order.
    pub chunk_indexes: Vec<records::ChunkIndex>,
    /// The statistics record, if any.
    pub statistics: Option<records::Statistics>,
}

/// The footer, when the file ends with one and the closing magic.
pub(crate) fn footer(bytes: &[u8]) -> Option<FooterAt> {
    let magic = mcap::MAGIC.len();
    let offset = bytes.len().checked_sub(magic + FOOTER_RECORD)?;
    if offset < magic || !bytes.ends_with(mcap::MAGIC) {
        return None;
    }
    let record = bytes.get(offset..offset + FOOTER_RECORD)?;
    if record[0] != op::FOOTER || record[1..9] != 20u64.to_le_bytes() {
        return None;
    }
    match parse(op::FOOTER, &record[9..]) {
        Ok(Record::Footer(footer)) => Some(FooterAt {
            offset: offset as u64,
            footer,
        }),
        _ => None,
    }
}

/// The summary section the footer points to: `Ok(None)` when the footer says there is none,
/// an error (what is wrong with it) when it cannot be used.
pub(crate) fn read_summary(bytes: &[u8], at: FooterAt) -> Result<Option<SummaryView>, String> {
    let start = at.footer.summary_start;
    if start == 0 {
        return Ok(None);
    }
    let end = at.offset;
    if start < mcap::MAGIC.len() as u64 || start > end {
        return Err(format!(
            "the footer puts the summary at byte {start}, outside the file's records (which end at byte {end})"
        ));
    }
    let (start, end) = (start as usize, end as usize);
    if at.footer.summary_crc != 0 {
        // From the summary's first byte through the footer's summary offset field.
        let computed = crc32fast::hash(&bytes[start..end + 9 + 16]);
        if computed != at.footer.summary_crc {
            return Err(format!(
                "the summary fails its CRC (saved {:08x}, computed {computed:08x})",
                at.footer.summary_crc
            ));
        }
    }
    let mut view = SummaryView::default();
    for item in RecordWalk::new(&bytes[..end], start) {
        let (offset, opcode, body) = item.map_err(|d| format!("in the summary: {d}"))?;
        let bad = |e: String| format!("in the summary, the record at byte {offset}: {e}");
        match opcode {
            op::SCHEMA | op::CHANNEL | op::CHUNK_INDEX | op::STATISTICS => {}
            _ => continue,
        }
        match parse(opcode, body).map_err(bad)? {
            Record::Schema { header, data } => {
                view.schemas.insert(header.id, (header, data.into_owned()));
            }
            Record::Channel(channel) => {
                view.channels.insert(channel.id, channel);
            }
            Record::ChunkIndex(index) => view.chunk_indexes.push(index),
            Record::Statistics(statistics) => view.statistics = Some(statistics),
            _ => {}
        }
    }
    view.chunk_indexes.sort_by_key(|c| c.chunk_start_offset);
    Ok(Some(view))
}
