//! A bounded walk over an MCAP file held in memory, shared by reading and recovery. Every
//! length is checked against the bytes that are there before anything is sliced or parsed, so
//! no input makes it panic, allocate more than the file holds or loop. The `mcap` crate parses
//! single records from bounded slices only; its streaming readers trust length fields (a message
//! index claiming 2^64 - 1 bytes panicked inside them) and are not used.
//!
//! Messages come from top-level message records and from whole chunks whose records all parse
//! (and whose CRC holds, when one was written); chunks compressed with any algorithm are not
//! read (the crate is built without decompressors). Two kinds of trouble are told apart:
//! - damage that can be located (a record cut short or running past the end, a chunk failing
//!   its CRC): it is skipped and listed; when its length field is what broke, the walk resumes
//!   at the next chunk the summary's chunk index lists, else it stops there;
//! - inconsistency: the data section is no longer what was written although no damage explains
//!   it (the data-end CRC fails, a chunk repeats an earlier one byte for byte, or, without a
//!   data-end CRC, the chunks disagree with the summary's chunk index): chunks were repeated,
//!   removed or moved.

use std::collections::{BTreeMap, HashMap};
use std::ops::Range;

use mcap::records::{self, op, MessageHeader, Record};

use crate::records::{opcode_name, parse, Cursor, RecordWalk, RECORD_HEAD};
use crate::summary::{footer, read_summary, FooterAt, SummaryView};

/// Channel id, sequence, log and publish times: the fixed start of a message record.
const MESSAGE_HEAD: usize = 2 + 4 + 8 + 8;

/// Damaged places read past that are described; the rest are only counted.
const MAX_SKIPPED_LISTED: usize = 100;

/// One message, its data borrowed from the file.
#[derive(Debug, Clone, Copy)]
pub(crate) struct ScannedMessage<'a> {
    /// Channel, sequence and times.
    pub header: MessageHeader,
    /// The serialised message.
    pub data: &'a [u8],
}

/// A place where the file is damaged.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct Damage {
    /// Byte offset of the damaged record.
    pub offset: u64,
    /// Messages read before it.
    pub messages_before: usize,
    /// What is wrong.
    pub detail: String,
    /// What reading did next.
    pub after: After,
}

/// What reading did after a damaged place.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum After {
    /// Went on at this byte.
    ReadOn(u64),
    /// Stopped: nothing after it was read.
    Stopped,
    /// Nothing: the damage is past the data section (in the summary or the footer).
    PastData,
}

/// Everything readable in a file, and what is wrong with it.
#[derive(Debug, Default)]
pub(crate) struct Scan<'a> {
    /// The header's profile (`ros2`), empty without a readable header.
    pub profile: String,
    /// Schemas by id (those of the data section, then those only the summary has).
    pub schemas: BTreeMap<u16, (records::SchemaHeader, Vec<u8>)>,
    /// Channels by id, likewise.
    pub channels: BTreeMap<u16, records::Channel>,
    /// Messages in file order.
    pub messages: Vec<ScannedMessage<'a>>,
    /// Attachments in file order.
    pub attachments: Vec<mcap::Attachment<'a>>,
    /// Metadata records in file order.
    pub metadata: Vec<records::Metadata>,
    /// Chunks read whole.
    pub chunks: usize,
    /// Chunks left out because they repeat an earlier one byte for byte: (offset, the
    /// earlier one's offset).
    pub repeated_chunks: Vec<(u64, u64)>,
    /// Damage, in file order: where reading stopped and what is wrong past the data section,
    /// and the first [`MAX_SKIPPED_LISTED`] places read past.
    pub damage: Vec<Damage>,
    /// Damaged places read past, listed or not.
    pub skipped_places: usize,
    /// Ways in which the data section is not what was written although no damage explains it.
    pub inconsistencies: Vec<String>,
}

/// A chunk read whole: where it is and what its header says, to hold against the index.
#[derive(Debug, Clone, Copy)]
struct ChunkSeen {
    offset: u64,
    length: u64,
    start_time: u64,
    end_time: u64,
}

/// Schemas and channels defined by one run of records (a chunk's, before it is accepted).
#[derive(Debug, Default)]
struct Definitions {
    schemas: BTreeMap<u16, (records::SchemaHeader, Vec<u8>)>,
    channels: BTreeMap<u16, records::Channel>,
}

/// Reads `bytes` (see the module docs). An error when they are not MCAP at all.
pub(crate) fn scan(bytes: &[u8]) -> Result<Scan<'_>, String> {
    let magic = mcap::MAGIC;
    if bytes.len() < magic.len() || !bytes.starts_with(magic) {
        return Err(format!(
            "not an MCAP file ({} bytes that do not start with the MCAP magic)",
            bytes.len()
        ));
    }
    let footer = footer(bytes);
    let (summary, summary_problem) = match footer.map(|f| read_summary(bytes, f)) {
        Some(Ok(summary)) => (summary, None),
        Some(Err(problem)) => (None, Some(problem)),
        None => (None, None),
    };
    let mut scanner = Scanner {
        bytes,
        summary: summary.as_ref(),
        out: Scan::default(),
        defined: Definitions::default(),
        seen: Vec::new(),
        damaged: Vec::new(),
        fingerprints: HashMap::new(),
        data_end: None,
    };
    scanner.walk();
    scanner.check(footer, summary_problem);
    Ok(scanner.finish())
}

/// What a record means for the walk.
enum Flow {
    Go,
    End,
}

struct Scanner<'a, 's> {
    bytes: &'a [u8],
    summary: Option<&'s SummaryView>,
    out: Scan<'a>,
    defined: Definitions,
    seen: Vec<ChunkSeen>,
    damaged: Vec<Range<u64>>,
    /// Chunks read so far by (CRC of their records, length, start time, end time): their offset.
    fingerprints: HashMap<(u32, usize, u64, u64), u64>,
    /// The data end record: its offset, its length and the CRC it holds.
    data_end: Option<(usize, usize, u32)>,
}

impl<'a> Scanner<'a, '_> {
    fn damage(&mut self, place: Range<u64>, detail: String, after: After) {
        let skipped = matches!(after, After::ReadOn(_));
        if skipped {
            self.out.skipped_places += 1;
        }
        if !skipped || self.out.skipped_places <= MAX_SKIPPED_LISTED {
            self.out.damage.push(Damage {
                offset: place.start,
                messages_before: self.out.messages.len(),
                detail,
                after,
            });
        }
        if after == After::PastData {
            return;
        }
        // The walk only moves forward: the places stay sorted, and touching ones are merged.
        match self.damaged.last_mut() {
            Some(last) if last.end == place.start => last.end = place.end,
            _ => self.damaged.push(place),
        }
    }

    /// Whether a byte of the data section lies in a damaged place.
    fn in_damage(&self, offset: u64) -> bool {
        let i = self.damaged.partition_point(|r| r.start <= offset);
        i > 0 && self.damaged[i - 1].contains(&offset)
    }

    /// The next chunk the summary lists after a broken record (its index is sorted by offset).
    fn resume_after(&self, offset: usize) -> Option<usize> {
        let index = &self.summary?.chunk_indexes;
        let i = index.partition_point(|c| c.chunk_start_offset <= offset as u64);
        let next = usize::try_from(index.get(i)?.chunk_start_offset).ok()?;
        (next < self.bytes.len()).then_some(next)
    }

    fn walk(&mut self) {
        let mut start = mcap::MAGIC.len();
        loop {
            let mut records = RecordWalk::new(self.bytes, start);
            let mut resume = None;
            for item in records.by_ref() {
                match item {
                    Ok((offset, opcode, body)) => {
                        if let Flow::End = self.record(offset, opcode, body) {
                            return;
                        }
                    }
                    Err(broken) => {
                        resume = self.resume_after(broken.offset);
                        let end = resume.unwrap_or(self.bytes.len());
                        let after = resume.map_or(After::Stopped, |r| After::ReadOn(r as u64));
                        self.damage(broken.offset as u64..end as u64, broken.detail, after);
                        break;
                    }
                }
            }
            match resume {
                Some(next) => start = next,
                None => {
                    let end = records.position();
                    if end == self.bytes.len() {
                        self.damage(
                            end as u64..end as u64 + 1,
                            format!("the file ends at byte {end} before its data end record: it was cut short"),
                            After::Stopped,
                        );
                    }
                    return;
                }
            }
        }
    }

    fn record(&mut self, offset: usize, opcode: u8, body: &'a [u8]) -> Flow {
        let place = offset as u64..(offset + RECORD_HEAD + body.len()) as u64;
        let next = After::ReadOn(place.end);
        let result = match opcode {
            op::CHUNK => {
                self.chunk(offset, body);
                Ok(())
            }
            op::MESSAGE => self.message(body),
            op::DATA_END => {
                let crc = Cursor::new(body).u32().unwrap_or(0);
                self.data_end = Some((offset, RECORD_HEAD + body.len(), crc));
                return Flow::End;
            }
            op::FOOTER => {
                self.damage(
                    place,
                    format!("the footer at byte {offset} comes before any data end record"),
                    After::Stopped,
                );
                return Flow::End;
            }
            op::HEADER | op::SCHEMA | op::CHANNEL | op::ATTACHMENT | op::METADATA => {
                match parse(opcode, body) {
                    Ok(record) => self.top_level(record),
                    Err(e) => Err(e),
                }
            }
            // Indexes are rebuilt by whoever writes the file again; unknown records are
            // skipped, as the specification asks.
            _ => Ok(()),
        };
        if let Err(e) = result {
            self.damage(
                place,
                format!("the {} record at byte {offset}: {e}", opcode_name(opcode)),
                next,
            );
        }
        Flow::Go
    }

    fn top_level(&mut self, record: Record<'a>) -> Result<(), String> {
        match record {
            Record::Header(h) => self.out.profile = h.profile,
            Record::Schema { header, data } => {
                let mut defs = Definitions::default();
                self.add_schema(&mut defs, header, data.into_owned())?;
                self.defined.schemas.extend(defs.schemas);
            }
            Record::Channel(channel) => {
                let mut defs = Definitions::default();
                self.add_channel(&mut defs, channel)?;
                self.defined.channels.extend(defs.channels);
            }
            Record::Attachment { header, data, .. } => {
                self.out.attachments.push(mcap::Attachment {
                    log_time: header.log_time,
                    create_time: header.create_time,
                    name: header.name,
                    media_type: header.media_type,
                    data,
                });
            }
            Record::Metadata(m) => self.out.metadata.push(m),
            _ => {}
        }
        Ok(())
    }

    fn message(&mut self, body: &'a [u8]) -> Result<(), String> {
        let m = message(body)?;
        self.known_channel(&Definitions::default(), m.header.channel_id)?;
        self.out.messages.push(m);
        Ok(())
    }

    fn known_schema(&self, pending: &Definitions, id: u16) -> bool {
        id == 0
            || pending.schemas.contains_key(&id)
            || self.defined.schemas.contains_key(&id)
            || self.summary.is_some_and(|s| s.schemas.contains_key(&id))
    }

    fn known_channel(&self, pending: &Definitions, id: u16) -> Result<(), String> {
        let known = pending.channels.contains_key(&id)
            || self.defined.channels.contains_key(&id)
            || self.summary.is_some_and(|s| s.channels.contains_key(&id));
        if known {
            Ok(())
        } else {
            Err(format!(
                "a message on channel {id}, which no channel record defines"
            ))
        }
    }

    fn add_schema(
        &self,
        defs: &mut Definitions,
        header: records::SchemaHeader,
        data: Vec<u8>,
    ) -> Result<(), String> {
        if header.id == 0 {
            return Err("schema id 0 is reserved".to_string());
        }
        let earlier = defs
            .schemas
            .get(&header.id)
            .or_else(|| self.defined.schemas.get(&header.id));
        match earlier {
            Some((h, d)) if *h != header || *d != data => {
                Err(format!("schema {} is defined again differently", header.id))
            }
            Some(_) => Ok(()),
            None => {
                defs.schemas.insert(header.id, (header, data));
                Ok(())
            }
        }
    }

    fn add_channel(&self, defs: &mut Definitions, channel: records::Channel) -> Result<(), String> {
        if !self.known_schema(defs, channel.schema_id) {
            return Err(format!(
                "channel {} ({}) refers to schema {}, which no schema record defines",
                channel.id, channel.topic, channel.schema_id
            ));
        }
        let earlier = defs
            .channels
            .get(&channel.id)
            .or_else(|| self.defined.channels.get(&channel.id));
        match earlier {
            Some(e) if *e != channel => Err(format!(
                "channel {} is defined again differently",
                channel.id
            )),
            Some(_) => Ok(()),
            None => {
                defs.channels.insert(channel.id, channel);
                Ok(())
            }
        }
    }

    /// A chunk record at `offset`: read whole, or listed as damage, or, when it repeats an
    /// earlier chunk, left out.
    fn chunk(&mut self, offset: usize, body: &'a [u8]) {
        let place = offset as u64..(offset + RECORD_HEAD + body.len()) as u64;
        match self.chunk_contents(offset, body) {
            Ok(None) => {}
            Ok(Some((seen, defs, messages))) => {
                self.defined.schemas.extend(defs.schemas);
                self.defined.channels.extend(defs.channels);
                self.out.messages.extend(messages);
                self.out.chunks += 1;
                self.seen.push(seen);
            }
            Err(e) => {
                let next = After::ReadOn(place.end);
                self.damage(place, format!("the chunk at byte {offset} {e}"), next);
            }
        }
    }

    #[allow(clippy::type_complexity)]
    fn chunk_contents(
        &mut self,
        offset: usize,
        body: &'a [u8],
    ) -> Result<Option<(ChunkSeen, Definitions, Vec<ScannedMessage<'a>>)>, String> {
        let mut c = Cursor::new(body);
        let cut = || "has a header cut short".to_string();
        let start_time = c.u64().ok_or_else(cut)?;
        let end_time = c.u64().ok_or_else(cut)?;
        let uncompressed_size = c.u64().ok_or_else(cut)?;
        let saved_crc = c.u32().ok_or_else(cut)?;
        let compression = c.prefixed().ok_or_else(cut)?;
        let compressed_size = c.u64().ok_or_else(cut)?;
        if !compression.is_empty() {
            return Err(format!(
                "is compressed with `{}`: only uncompressed chunks are read",
                String::from_utf8_lossy(compression)
            ));
        }
        let room = c.rest().len();
        let data = usize::try_from(compressed_size)
            .ok()
            .and_then(|n| c.take(n))
            .ok_or_else(|| {
                format!("claims {compressed_size} bytes of records, but holds {room}")
            })?;
        if uncompressed_size != data.len() as u64 {
            return Err(format!(
                "claims {uncompressed_size} bytes of records uncompressed, but holds {}",
                data.len()
            ));
        }
        let crc = crc32fast::hash(data);
        if saved_crc != 0 && crc != saved_crc {
            return Err(format!(
                "fails its CRC (saved {saved_crc:08x}, computed {crc:08x})"
            ));
        }
        let key = (crc, data.len(), start_time, end_time);
        if let Some(&earlier) = self.fingerprints.get(&key) {
            let same = |o: u64| {
                let o = o as usize;
                self.bytes.get(o..o + RECORD_HEAD + body.len())
            };
            if same(earlier) == same(offset as u64) {
                self.out.repeated_chunks.push((offset as u64, earlier));
                return Ok(None);
            }
        }
        self.fingerprints.insert(key, offset as u64);
        let mut defs = Definitions::default();
        let mut messages = Vec::new();
        for item in RecordWalk::new(data, 0) {
            let (at, opcode, record) =
                item.map_err(|b| format!("(its records): {b} (counted from its first record)"))?;
            let bad = |e: String| {
                format!(
                    "(its records): the {} record at byte {at} (counted from its first record): {e}",
                    opcode_name(opcode)
                )
            };
            match opcode {
                op::MESSAGE => {
                    let m = message(record).map_err(bad)?;
                    self.known_channel(&defs, m.header.channel_id)
                        .map_err(bad)?;
                    messages.push(m);
                }
                op::SCHEMA => match parse(opcode, record).map_err(bad)? {
                    Record::Schema { header, data } => {
                        self.add_schema(&mut defs, header, data.into_owned())
                            .map_err(bad)?;
                    }
                    _ => return Err(bad("not a schema".to_string())),
                },
                op::CHANNEL => match parse(opcode, record).map_err(bad)? {
                    Record::Channel(channel) => {
                        self.add_channel(&mut defs, channel).map_err(bad)?
                    }
                    _ => return Err(bad("not a channel".to_string())),
                },
                _ => {}
            }
        }
        let seen = ChunkSeen {
            offset: offset as u64,
            length: (RECORD_HEAD + body.len()) as u64,
            start_time,
            end_time,
        };
        Ok(Some((seen, defs, messages)))
    }

    /// The data-end CRC, the footer and the summary held against what the walk found.
    fn check(&mut self, footer: Option<FooterAt>, summary_problem: Option<String>) {
        for &(offset, earlier) in &self.out.repeated_chunks {
            self.out.inconsistencies.push(format!(
                "the chunk at byte {offset} repeats the chunk at byte {earlier} byte for byte"
            ));
        }
        let Some((end_at, end_len, saved)) = self.data_end else {
            return; // cut short or stopped by damage: already listed
        };
        let damaged = !self.out.damage.is_empty();
        let computed = crc32fast::hash(&self.bytes[..end_at]);
        let crc_holds = saved != 0 && computed == saved;
        if saved != 0 && !crc_holds && !damaged {
            self.out.inconsistencies.push(format!(
                "the data section fails its CRC (saved {saved:08x}, computed {computed:08x}) although every chunk in it is intact: records were changed, repeated, removed or moved after it was written"
            ));
        }
        let summary_start = (end_at + end_len) as u64;
        let Some(footer) = footer else {
            let end = summary_start..self.bytes.len() as u64 + 1;
            self.damage(
                end,
                format!("the file is cut short after its data section (byte {summary_start}): no footer"),
                After::PastData,
            );
            return;
        };
        if let Some(problem) = summary_problem {
            let place = footer.footer.summary_start..footer.offset;
            self.damage(
                place,
                format!("the summary is not used: {problem}"),
                After::PastData,
            );
        }
        let mut disagreements = Vec::new();
        let start = footer.footer.summary_start;
        if start != 0 && start != summary_start {
            disagreements.push(format!(
                "the footer puts the summary at byte {start}, but the data section ends at byte {summary_start}"
            ));
        }
        if let Some(summary) = self.summary {
            disagreements.extend(self.index_disagreements(summary));
            if let Some(stats) = &summary.statistics {
                let read = self.out.messages.len() as u64;
                if !damaged && self.out.repeated_chunks.is_empty() && stats.message_count != read {
                    disagreements.push(format!(
                        "the summary counts {} messages, the data section holds {read}",
                        stats.message_count
                    ));
                }
            }
        }
        if disagreements.is_empty() {
            return;
        }
        if crc_holds {
            // The data section is as written: the summary is what is wrong.
            let place = start..footer.offset;
            let detail = format!(
                "the summary disagrees with the data section, whose CRC holds, and is not used: {}",
                join(&disagreements)
            );
            self.damage(place, detail, After::PastData);
        } else {
            self.out.inconsistencies.push(join(&disagreements));
        }
    }

    /// Chunks read whole that the chunk index does not list as they are, and listed chunks
    /// that are not there (outside damaged places).
    fn index_disagreements(&self, summary: &SummaryView) -> Vec<String> {
        let index = &summary.chunk_indexes;
        if index.is_empty() {
            return Vec::new();
        }
        let listed: BTreeMap<u64, &records::ChunkIndex> =
            index.iter().map(|i| (i.chunk_start_offset, i)).collect();
        let read: BTreeMap<u64, &ChunkSeen> = self.seen.iter().map(|s| (s.offset, s)).collect();
        let mut out = Vec::new();
        for seen in &self.seen {
            match listed.get(&seen.offset) {
                None => out.push(format!(
                    "the chunk at byte {} is not in the summary's chunk index",
                    seen.offset
                )),
                Some(i)
                    if (i.chunk_length, i.message_start_time, i.message_end_time)
                        != (seen.length, seen.start_time, seen.end_time) =>
                {
                    out.push(format!(
                        "the chunk at byte {} is not the one the summary's chunk index lists there",
                        seen.offset
                    ));
                }
                Some(_) => {}
            }
        }
        for &o in listed.keys() {
            if !read.contains_key(&o) && !self.in_damage(o) {
                out.push(format!(
                    "the summary's chunk index lists a chunk at byte {o} that is not there"
                ));
            }
        }
        out
    }

    fn finish(mut self) -> Scan<'a> {
        self.out.schemas = self.defined.schemas;
        self.out.channels = self.defined.channels;
        if let Some(summary) = self.summary {
            for (id, schema) in &summary.schemas {
                self.out
                    .schemas
                    .entry(*id)
                    .or_insert_with(|| schema.clone());
            }
            for (id, channel) in &summary.channels {
                self.out
                    .channels
                    .entry(*id)
                    .or_insert_with(|| channel.clone());
            }
        }
        self.out
    }
}

/// A message record's body.
fn message(body: &[u8]) -> Result<ScannedMessage<'_>, String> {
    let mut c = Cursor::new(body);
    let header = (|| {
        Some(MessageHeader {
            channel_id: c.u16()?,
            sequence: c.u32()?,
            log_time: c.u64()?,
            publish_time: c.u64()?,
        })
    })()
    .ok_or_else(|| {
        format!(
            "{} bytes, fewer than a message header's {MESSAGE_HEAD}",
            body.len()
        )
    })?;
    Ok(ScannedMessage {
        header,
        data: c.rest(),
    })
}

/// The first few of a list of problems, and how many more there are.
fn join(items: &[String]) -> String {
    let shown = items.iter().take(3).cloned().collect::<Vec<_>>().join("; ");
    match items.len() {
        n if n > 3 => format!("{shown}; and {} more", n - 3),
        _ => shown,
    }
}
