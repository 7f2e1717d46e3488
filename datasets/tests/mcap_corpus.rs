//! A bounded corpus run of the MCAP reader and recovery: a small real recording, damaged by
//! proptest (bytes flipped or overwritten, record lengths set to extremes, cuts, ranges repeated,
//! removed or inserted, up to three at once). Reading, decoding every message and replaying must
//! give `Ok` or a typed error and never panic; an `Ok` without damage must be exactly the
//! recording; a recovery that succeeds must be a whole file that the crate's strict reader opens.

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod support;

use std::sync::OnceLock;

use datasets::{read_log_bytes, recover_bytes, LogMessage, Replay, Topics};
use proptest::prelude::*;
use proptest::sample::Index;
use support::{no_camera_settings, records, tiny_recording};

fn corpus() -> &'static [u8] {
    static BYTES: OnceLock<Vec<u8>> = OnceLock::new();
    BYTES.get_or_init(|| tiny_recording("corpus.mcap", 6))
}

type Key = (String, u32, u64, Vec<u8>);

fn key(m: &LogMessage) -> Key {
    (m.topic.clone(), m.sequence, m.log_time_ns, m.data.clone())
}

fn original() -> &'static [Key] {
    static KEYS: OnceLock<Vec<Key>> = OnceLock::new();
    KEYS.get_or_init(|| {
        let log = read_log_bytes("corpus.mcap", corpus()).unwrap();
        assert!(log.damage.is_none());
        log.messages.iter().map(key).collect()
    })
}

#[derive(Debug, Clone)]
enum Mutation {
    Flip(Index, u8),
    Overwrite(Index, Vec<u8>),
    /// A top-level record's length field set to a value.
    Length(Index, u64),
    Cut(Index),
    Repeat(Index, Index),
    Remove(Index, Index),
    Insert(Index, Vec<u8>),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    let length = prop_oneof![
        Just(u64::MAX),
        Just(u64::MAX - 8),
        Just(1u64 << 63),
        Just(0u64),
        0u64..64,
        any::<u64>(),
    ];
    prop_oneof![
        (any::<Index>(), 1u8..=255).prop_map(|(i, m)| Mutation::Flip(i, m)),
        (any::<Index>(), prop::collection::vec(any::<u8>(), 1..16))
            .prop_map(|(i, b)| Mutation::Overwrite(i, b)),
        (any::<Index>(), length).prop_map(|(i, v)| Mutation::Length(i, v)),
        any::<Index>().prop_map(Mutation::Cut),
        (any::<Index>(), any::<Index>()).prop_map(|(a, b)| Mutation::Repeat(a, b)),
        (any::<Index>(), any::<Index>()).prop_map(|(a, b)| Mutation::Remove(a, b)),
        (any::<Index>(), prop::collection::vec(any::<u8>(), 1..64))
            .prop_map(|(i, b)| Mutation::Insert(i, b)),
    ]
}

/// A range of at most a quarter of the file starting at `a`.
fn range(bytes: &[u8], a: &Index, b: &Index) -> std::ops::Range<usize> {
    let start = a.index(bytes.len());
    let len = b.index(bytes.len() / 4 + 1);
    start..(start + len).min(bytes.len())
}

fn apply(bytes: &mut Vec<u8>, m: &Mutation) {
    if bytes.is_empty() {
        return;
    }
    match m {
        Mutation::Flip(i, mask) => {
            let at = i.index(bytes.len());
            bytes[at] ^= mask;
        }
        Mutation::Overwrite(i, new) => {
            let at = i.index(bytes.len());
            let end = (at + new.len()).min(bytes.len());
            bytes[at..end].copy_from_slice(&new[..end - at]);
        }
        Mutation::Length(i, value) => {
            // On the original's records: after earlier mutations the offset may be anywhere.
            let all = records(corpus());
            let at = all[i.index(all.len())].offset + 1;
            if at + 8 <= bytes.len() {
                bytes[at..at + 8].copy_from_slice(&value.to_le_bytes());
            }
        }
        Mutation::Cut(i) => bytes.truncate(i.index(bytes.len())),
        Mutation::Repeat(a, b) => {
            let r = range(bytes, a, b);
            let piece = bytes[r.clone()].to_vec();
            bytes.splice(r.end..r.end, piece);
        }
        Mutation::Remove(a, b) => {
            let r = range(bytes, a, b);
            bytes.drain(r);
        }
        Mutation::Insert(i, new) => {
            let at = i.index(bytes.len() + 1);
            bytes.splice(at..at, new.iter().copied());
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 2048,
        max_shrink_iters: 256,
        ..ProptestConfig::default()
    })]

    #[test]
    fn damaged_recordings_read_and_recover_without_panicking(
        mutations in prop::collection::vec(mutation(), 1..=3)
    ) {
        let mut bytes = corpus().to_vec();
        for m in &mutations {
            apply(&mut bytes, m);
        }
        match read_log_bytes("damaged.mcap", &bytes) {
            Ok(log) => {
                prop_assert!(!log.messages.is_empty());
                // Every message decoded, and the log replayed: errors, never a panic.
                for m in &log.messages {
                    let _ = m.decode();
                }
                let _ = Replay::from_contents(&log, &Topics::default(), &no_camera_settings());
                if log.damage.is_none() {
                    let keys: Vec<Key> = log.messages.iter().map(key).collect();
                    prop_assert_eq!(&keys[..], original(), "read as whole, but not the recording");
                }
            }
            Err(e) => prop_assert!(e.to_string().starts_with("damaged.mcap: "), "{}", e),
        }
        let mut out = std::io::Cursor::new(Vec::new());
        if let Ok(report) = recover_bytes("damaged.mcap", &bytes, &mut out) {
            let out = out.into_inner();
            let options = mcap::read::Options::ValidateChunkCrcs.into();
            let strict: Result<Vec<_>, _> =
                mcap::MessageStream::new_with_options(&out, options).unwrap().collect();
            prop_assert_eq!(strict.unwrap().len(), report.messages);
            let back = read_log_bytes("recovered.mcap", &out).unwrap();
            prop_assert!(back.damage.is_none(), "{:?}", back.damage);
            prop_assert_eq!(back.messages.len(), report.messages);
        }
    }
}

/// One message of each topic of the recording: frame, camera_info, pose, drive, lamp, grid.
fn one_per_topic() -> &'static [LogMessage] {
    static MESSAGES: OnceLock<Vec<LogMessage>> = OnceLock::new();
    MESSAGES.get_or_init(|| {
        let log = read_log_bytes("corpus.mcap", corpus()).unwrap();
        let mut seen = std::collections::BTreeMap::new();
        for m in log.messages {
            seen.entry(m.topic.clone()).or_insert(m);
        }
        seen.into_values().collect()
    })
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 1024,
        max_shrink_iters: 256,
        ..ProptestConfig::default()
    })]

    #[test]
    fn damaged_messages_decode_to_an_error_naming_them(
        which in any::<Index>(),
        mutations in prop::collection::vec(mutation(), 1..=3),
    ) {
        let all = one_per_topic();
        prop_assert!(all.len() >= 6, "{} topics", all.len());
        let mut m = all[which.index(all.len())].clone();
        for mutation in &mutations {
            // Lengths are record lengths: on a message they are just bytes overwritten.
            if !matches!(mutation, Mutation::Length(..)) {
                apply(&mut m.data, mutation);
            }
        }
        if let Err(e) = m.decode() {
            prop_assert!(e.to_string().contains(&m.topic), "{}", e);
        }
        if let Err(e) = m.frame() {
            prop_assert!(e.to_string().contains(&m.topic), "{}", e);
        }
    }
}
