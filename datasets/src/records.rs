//! MCAP records one at a time, with every length checked against the bytes that are there: a
//! walk over a run of records, a cursor over one record's fields, and the `mcap` crate's
//! record parser applied to bounded slices only.

use mcap::records::{op, Record};

/// Opcode and length field.
pub(crate) const RECORD_HEAD: usize = 9;

/// The name of a record type, for messages.
pub(crate) fn opcode_name(opcode: u8) -> String {
    match opcode {
        op::HEADER => "header".to_string(),
        op::FOOTER => "footer".to_string(),
        op::SCHEMA => "schema".to_string(),
        op::CHANNEL => "channel".to_string(),
        op::MESSAGE => "message".to_string(),
        op::CHUNK => "chunk".to_string(),
        op::MESSAGE_INDEX => "message index".to_string(),
        op::CHUNK_INDEX => "chunk index".to_string(),
        op::ATTACHMENT => "attachment".to_string(),
        op::ATTACHMENT_INDEX => "attachment index".to_string(),
        op::STATISTICS => "statistics".to_string(),
        op::METADATA => "metadata".to_string(),
        op::METADATA_INDEX => "metadata index".to_string(),
        op::SUMMARY_OFFSET => "summary offset".to_string(),
        op::DATA_END => "data end".to_string(),
        other => format!("opcode 0x{other:02x}"),
    }
}

/// A record that does not fit in what is left: where it starts and what is wrong.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct Broken {
    /// Offset of the record (in the walked bytes).
    pub offset: usize,
    /// What is wrong.
    pub detail: String,
}

impl std::fmt::Display for Broken {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.detail)
    }
}

/// The records of `bytes` from an offset to the end: `(offset, opcode, body)`, ending after
/// the first record whose length runs past the end.
pub(crate) struct RecordWalk<'a> {
    bytes: &'a [u8],
    pos: usize,
    done: bool,
}

impl<'a> RecordWalk<'a> {
    /// Walks `bytes` from `start`.
    pub(crate) fn new(bytes: &'a [u8], start: usize) -> Self {
        Self {
            bytes,
            pos: start,
            done: start > bytes.len(),
        }
    }

    /// Where the next record starts.
    pub(crate) fn position(&self) -> usize {
        self.pos
    }
}

impl<'a> Iterator for RecordWalk<'a> {
    type Item = Result<(usize, u8, &'a [u8]), Broken>;

    fn next(&mut self) -> Option<Self::Item> {
        if self.done || self.pos == self.bytes.len() {
            return None;
        }
        let offset = self.pos;
        let left = self.bytes.len() - offset;
        let mut head = Cursor::new(&self.bytes[offset..]);
        let (Some(opcode), Some(len)) = (head.u8(), head.u64()) else {
            self.done = true;
            return Some(Err(Broken {
                offset,
                detail: format!(
                    "the record at byte {offset} is cut short: {left} of its {RECORD_HEAD} bytes of opcode and length"
                ),
            }));
        };
        let room = left - RECORD_HEAD;
        let Some(body) = usize::try_from(len)
            .ok()
            .filter(|&n| n <= room)
            .map(|n| &self.bytes[offset + RECORD_HEAD..offset + RECORD_HEAD + n])
        else {
            self.done = true;
            return Some(Err(Broken {
                offset,
                detail: format!(
                    "the {} record at byte {offset} claims {len} bytes, but {room} remain",
                    opcode_name(opcode)
                ),
            }));
        };
        self.pos = offset + RECORD_HEAD + body.len();
        Some(Ok((offset, opcode, body)))
    }
}

/// Little-endian fields of one record, each read checked against its end.
pub(crate) struct Cursor<'a> {
    bytes: &'a [u8],
    pos: usize,
}

impl<'a> Cursor<'a> {
    /// A cursor at the start of `bytes`.
    pub(crate) fn new(bytes: &'a [u8]) -> Self {
        Self { bytes, pos: 0 }
    }

    /// The next `n` bytes.
    pub(crate) fn take(&mut self, n: usize) -> Option<&'a [u8]> {
        let end = self.pos.checked_add(n).filter(|&e| e <= self.bytes.len())?;
        let s = &self.bytes[self.pos..end];
        self.pos = end;
        Some(s)
    }

    fn array<const N: usize>(&mut self) -> Option<[u8; N]> {
        self.take(N)?.try_into().ok()
    }

    /// A `u8`.
    pub(crate) fn u8(&mut self) -> Option<u8> {
        self.array::<1>().map(|a| a[0])
    }

    /// A `u16`.
    pub(crate) fn u16(&mut self) -> Option<u16> {
        self.array().map(u16::from_le_bytes)
    }

    /// A `u32`.
    pub(crate) fn u32(&mut self) -> Option<u32> {
        self.array().map(u32::from_le_bytes)
    }

    /// A `u64`.
    pub(crate) fn u64(&mut self) -> Option<u64> {
        self.array().map(u64::from_le_bytes)
    }

    /// A string or byte array with a `u32` length prefix.
    pub(crate) fn prefixed(&mut self) -> Option<&'a [u8]> {
        let n = self.u32()?;
        self.take(usize::try_from(n).ok()?)
    }

    /// A byte array with a `u64` length prefix.
    pub(crate) fn prefixed_u64(&mut self) -> Option<&'a [u8]> {
        let n = self.u64()?;
        self.take(usize::try_from(n).ok()?)
    }

    /// What is left.
    pub(crate) fn rest(&self) -> &'a [u8] {
        &self.bytes[self.pos..]
    }
}

/// Whether an attachment record's fields fit its body: the crate's attachment parser slices
/// its body before checking the lengths in it.
fn attachment_fits(body: &[u8]) -> bool {
    let mut c = Cursor::new(body);
    c.u64().is_some()
        && c.u64().is_some()
        && c.prefixed().is_some()
        && c.prefixed().is_some()
        && c.prefixed_u64().is_some()
        && c.u32().is_some()
}

/// One record's body parsed by the `mcap` crate. The body is a bounded slice and attachments
/// are checked first, so the crate has nothing to overrun; should it still panic, the panic is
/// caught and becomes an error about this record rather than the end of the program.
pub(crate) fn parse(opcode: u8, body: &[u8]) -> Result<Record<'_>, String> {
    if opcode == op::ATTACHMENT && !attachment_fits(body) {
        return Err("its fields run past its end".to_string());
    }
    match std::panic::catch_unwind(|| mcap::parse_record(opcode, body)) {
        Ok(Ok(record)) => Ok(record),
        Ok(Err(e)) => Err(e.to_string()),
        Err(_) => Err("the MCAP record parser failed on it".to_string()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_walk_stops_at_a_record_longer_than_what_is_left() {
        let mut bytes = vec![op::SCHEMA];
        bytes.extend_from_slice(&2u64.to_le_bytes());
        bytes.extend_from_slice(&[7, 7]);
        bytes.push(op::MESSAGE_INDEX);
        bytes.extend_from_slice(&u64::MAX.to_le_bytes());
        bytes.extend_from_slice(&[0; 6]);
        let mut walk = RecordWalk::new(&bytes, 0);
        assert_eq!(walk.next(), Some(Ok((0, op::SCHEMA, &[7u8, 7][..]))));
        let broken = walk.next().unwrap().unwrap_err();
        assert_eq!(broken.offset, 11);
        assert_eq!(
            broken.detail,
            "the message index record at byte 11 claims 18446744073709551615 bytes, but 6 remain"
        );
        assert_eq!(walk.next(), None);
        let cut = RecordWalk::new(&bytes[..15], 11)
            .next()
            .unwrap()
            .unwrap_err();
        assert!(cut.detail.contains("cut short: 4 of its 9 bytes"), "{cut}");
    }

    #[test]
    fn an_attachment_whose_lengths_overrun_is_an_error() {
        // Times, empty name and media type, then a data length with nothing after it.
        let mut body = vec![0u8; 16];
        body.extend_from_slice(&[0; 8]);
        body.extend_from_slice(&5u64.to_le_bytes());
        assert!(parse(op::ATTACHMENT, &body).is_err());
        body.extend_from_slice(&[1, 2, 3, 4, 5, 0, 0, 0, 0]);
        assert!(matches!(
            parse(op::ATTACHMENT, &body),
            Ok(Record::Attachment { .. })
        ));
    }
}
