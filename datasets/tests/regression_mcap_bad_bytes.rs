//! MCAP files damaged the ways an outside campaign damaged ours: a record length of 2^64 - 1
//! (which used to panic inside the mcap crate), and chunks duplicated, deleted or swapped (which
//! used to be read as if nothing had happened: 1,297 messages where 1,255 were recorded).

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod support;

use datasets::{read_log_bytes, DatasetError, LogMessage};
use mcap::records::op;
use support::{chunks, move_bytes, records, small_recording};

fn key(m: &LogMessage) -> (String, u32, u64) {
    (m.topic.clone(), m.sequence, m.log_time_ns)
}

/// The offset of the data end record's CRC field.
fn data_end_crc_at(bytes: &[u8]) -> usize {
    let end = records(bytes)
        .into_iter()
        .find(|r| r.opcode == op::DATA_END)
        .unwrap();
    end.offset + 9
}

#[test]
fn a_message_index_claiming_2_64_bytes_is_damage_not_a_panic() {
    let bytes = small_recording("huge-index.mcap", 6);
    let full = read_log_bytes("whole.mcap", &bytes).unwrap();
    assert!(full.damage.is_none());
    let index = records(&bytes)
        .into_iter()
        .find(|r| r.opcode == op::MESSAGE_INDEX)
        .unwrap();
    let mut bad = bytes.clone();
    bad[index.offset + 1..index.offset + 9].copy_from_slice(&u64::MAX.to_le_bytes());
    let part = read_log_bytes("huge-index.mcap", &bad).unwrap();
    let damage = part.damage.as_ref().expect("the bad length went unnoticed");
    let text = damage.to_string();
    assert!(text.contains("huge-index.mcap"), "{text}");
    assert!(text.contains(&format!("byte {}", index.offset)), "{text}");
    assert!(text.contains("18446744073709551615"), "{text}");
    // Only an index was damaged: the summary's chunk index finds every chunk after it.
    assert_eq!(part.messages.len(), full.messages.len());
    // The same length on every kind of record: never a panic.
    for r in records(&bytes) {
        let mut bad = bytes.clone();
        bad[r.offset + 1..r.offset + 9].copy_from_slice(&u64::MAX.to_le_bytes());
        let _ = read_log_bytes("any.mcap", &bad);
    }
}

#[test]
fn a_duplicated_chunk_is_an_error() {
    let bytes = small_recording("dup.mcap", 6);
    let c = chunks(&bytes)[2];
    let mut bad = bytes[..c.offset + c.len].to_vec();
    bad.extend_from_slice(&bytes[c.offset..]);
    let err = read_log_bytes("dup.mcap", &bad).unwrap_err();
    assert!(matches!(err, DatasetError::Inconsistent { .. }), "{err:?}");
    let text = err.to_string();
    assert!(text.contains("dup.mcap"), "{text}");
    assert!(
        text.contains(&format!("byte {}", c.offset + c.len)),
        "{text}"
    );
}

#[test]
fn a_deleted_chunk_is_an_error() {
    let bytes = small_recording("del.mcap", 6);
    let c = chunks(&bytes)[2];
    let mut bad = bytes[..c.offset].to_vec();
    bad.extend_from_slice(&bytes[c.offset + c.len..]);
    let err = read_log_bytes("del.mcap", &bad).unwrap_err();
    assert!(matches!(err, DatasetError::Inconsistent { .. }), "{err:?}");
    assert!(err.to_string().contains("del.mcap"), "{err}");
}

#[test]
fn swapped_chunks_are_an_error() {
    let bytes = small_recording("swap.mcap", 6);
    let all = chunks(&bytes);
    let (a, b) = (all[1], all[2]);
    let bad = move_bytes(&bytes, b.offset..b.offset + b.len, a.offset);
    assert_eq!(bad.len(), bytes.len());
    let err = read_log_bytes("swap.mcap", &bad).unwrap_err();
    assert!(matches!(err, DatasetError::Inconsistent { .. }), "{err:?}");
}

#[test]
fn without_a_data_crc_the_summary_chunk_index_catches_moved_chunks() {
    let mut bytes = small_recording("nocrc.mcap", 6);
    let at = data_end_crc_at(&bytes);
    bytes[at..at + 4].copy_from_slice(&[0; 4]); // 0: no CRC written
    assert!(read_log_bytes("nocrc.mcap", &bytes)
        .unwrap()
        .damage
        .is_none());
    let c = chunks(&bytes)[2];
    let mut dup = bytes[..c.offset + c.len].to_vec();
    dup.extend_from_slice(&bytes[c.offset..]);
    let err = read_log_bytes("nocrc.mcap", &dup).unwrap_err();
    assert!(matches!(err, DatasetError::Inconsistent { .. }), "{err:?}");
    let mut del = bytes[..c.offset].to_vec();
    del.extend_from_slice(&bytes[c.offset + c.len..]);
    let err = read_log_bytes("nocrc.mcap", &del).unwrap_err();
    assert!(matches!(err, DatasetError::Inconsistent { .. }), "{err:?}");
    assert!(err.to_string().contains("summary"), "{err}");
}

#[test]
fn a_repeated_chunk_in_a_recording_cut_short_is_an_error() {
    let bytes = small_recording("cutdup.mcap", 6);
    let all = chunks(&bytes);
    let c = all[2];
    // Killed after the fourth chunk (no data end, no summary), with the third written twice.
    let mut bad = bytes[..c.offset + c.len].to_vec();
    bad.extend_from_slice(&bytes[c.offset..all[3].offset + all[3].len]);
    let err = read_log_bytes("cutdup.mcap", &bad).unwrap_err();
    assert!(err.to_string().contains("repeats"), "{err}");
    // Without the repeat the same cut reads, with the cut reported.
    let cut = &bytes[..all[3].offset + all[3].len];
    let part = read_log_bytes("cut.mcap", cut).unwrap();
    assert!(part.damage.is_some());
    let whole = read_log_bytes("whole.mcap", &bytes).unwrap();
    let n = part.messages.len();
    assert!(n > 0 && n < whole.messages.len());
    let keys: Vec<_> = part.messages.iter().map(key).collect();
    let first: Vec<_> = whole.messages[..n].iter().map(key).collect();
    assert_eq!(keys, first);
}

#[test]
fn a_hundred_thousand_broken_records_are_counted_in_one_error() {
    // Empty schema records (too short to parse) from the magic to the end: each is damage read
    // past, the end is a cut; the error counts them all without describing each.
    let mut bytes = mcap::MAGIC.to_vec();
    for _ in 0..100_000 {
        bytes.push(op::SCHEMA);
        bytes.extend_from_slice(&0u64.to_le_bytes());
    }
    let err = read_log_bytes("broken.mcap", &bytes).unwrap_err();
    let text = err.to_string();
    assert!(
        text.starts_with("broken.mcap: the schema record at byte 8: "),
        "{text}"
    );
    assert!(text.contains("; 100000 more damaged places"), "{text}");
}
