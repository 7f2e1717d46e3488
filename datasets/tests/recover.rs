//! `datasets::recover`: a recording killed mid-run (no summary, no footer) or damaged comes back
//! as a whole MCAP file that the crate's strict readers open, holding the messages of every
//! whole chunk before the cut.

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod support;

use datasets::{read_log_bytes, recover, recover_bytes};
use support::{chunks, small_recording, temp_file};

type Key = (String, u32, u64, Vec<u8>);

/// Every message of a whole file through the crate's strict streaming reader (chunk CRCs
/// checked, end magic required), and its summary's message count.
fn strictly(bytes: &[u8]) -> (Vec<Key>, u64) {
    let options = mcap::read::Options::ValidateChunkCrcs.into();
    let messages = mcap::MessageStream::new_with_options(bytes, options)
        .unwrap()
        .map(|m| {
            let m = m.unwrap();
            (
                m.channel.topic.clone(),
                m.sequence,
                m.log_time,
                m.data.into_owned(),
            )
        })
        .collect();
    let summary = mcap::Summary::read(bytes).unwrap().expect("no summary");
    assert!(!summary.chunk_indexes.is_empty());
    (messages, summary.stats.unwrap().message_count)
}

/// The messages in each chunk of a whole file, through its summary's chunk index.
fn per_chunk(bytes: &[u8]) -> Vec<usize> {
    let summary = mcap::Summary::read(bytes).unwrap().unwrap();
    let mut index = summary.chunk_indexes.clone();
    index.sort_by_key(|c| c.chunk_start_offset);
    index
        .iter()
        .map(|c| summary.stream_chunk(bytes, c).unwrap().count())
        .collect()
}

fn recovered(bytes: &[u8]) -> (Vec<u8>, datasets::RecoveryReport) {
    let mut out = std::io::Cursor::new(Vec::new());
    let report = recover_bytes("in.mcap", bytes, &mut out).unwrap();
    (out.into_inner(), report)
}

#[test]
fn a_killed_recording_comes_back_whole_with_every_chunk_before_the_cut() {
    let bytes = small_recording("killed.mcap", 8);
    let (all, _) = strictly(&bytes);
    let counts = per_chunk(&bytes);
    let list = chunks(&bytes);
    assert!(list.len() >= 5, "{} chunks", list.len());
    let before = |k: usize| counts[..k].iter().sum::<usize>();
    let footer = bytes.len() - 8 - 29;
    let cuts = [
        ("mid-chunk", list[2].offset + list[2].len / 2, before(2)),
        ("after a chunk", list[3].offset + list[3].len, before(4)),
        ("just after the header", list[0].offset, 0),
        ("before the footer", footer, all.len()),
        (
            "inside the last chunk",
            list[list.len() - 1].offset + 30,
            before(list.len() - 1),
        ),
    ];
    for (what, cut, expected) in cuts {
        let input = &bytes[..cut];
        if expected == 0 {
            let mut out = std::io::Cursor::new(Vec::new());
            let err = recover_bytes("in.mcap", input, &mut out).unwrap_err();
            assert!(err.to_string().contains("no message"), "{what}: {err}");
            continue;
        }
        let (out, report) = recovered(input);
        let (messages, counted) = strictly(&out);
        assert_eq!(messages.len(), expected, "{what}");
        assert_eq!(report.messages, expected, "{what}");
        assert_eq!(counted as usize, expected, "{what}");
        assert_eq!(
            messages[..],
            all[..expected],
            "{what}: not the beginning of the log"
        );
        let text = report.to_string();
        if cut < footer {
            assert!(text.contains("stopped at byte"), "{what}: {text}");
        }
        // Our own reader finds nothing wrong with it either.
        let back = read_log_bytes("out.mcap", &out).unwrap();
        assert!(back.damage.is_none(), "{what}: {:?}", back.damage);
        assert_eq!(back.messages.len(), expected);
    }
}

#[test]
fn a_damaged_chunk_is_skipped_and_the_chunks_after_it_are_kept() {
    let mut bytes = small_recording("damaged.mcap", 6);
    let (all, _) = strictly(&bytes);
    let counts = per_chunk(&bytes);
    let c = chunks(&bytes)[2];
    for b in &mut bytes[c.offset + c.len / 2..c.offset + c.len / 2 + 32] {
        *b = !*b;
    }
    let (out, report) = recovered(&bytes);
    let (messages, _) = strictly(&out);
    assert_eq!(messages.len(), all.len() - counts[2]);
    assert_eq!(report.skipped.1, 1, "{report}");
    assert!(report.to_string().contains("fails its CRC"), "{report}");
    assert!(report.stopped.is_none(), "{report}");
    assert!(messages.iter().all(|m| all.contains(m)));
    assert_eq!(messages.last(), all.last());
}

#[test]
fn a_repeated_chunk_is_left_out() {
    let bytes = small_recording("repeated.mcap", 6);
    let (all, _) = strictly(&bytes);
    let c = chunks(&bytes)[1];
    let mut bad = bytes[..c.offset + c.len].to_vec();
    bad.extend_from_slice(&bytes[c.offset..]);
    assert!(read_log_bytes("repeated.mcap", &bad).is_err());
    let (out, report) = recovered(&bad);
    assert_eq!(report.repeated_chunks, 1);
    assert_eq!(strictly(&out).0, all);
}

#[test]
fn recovery_writes_a_new_file_and_never_overwrites_its_input() {
    let bytes = small_recording("input.mcap", 4);
    let cut = chunks(&bytes)[3].offset;
    let input = temp_file("killed-run.mcap");
    std::fs::write(&input, &bytes[..cut]).unwrap();
    let link = temp_file("killed-run-link.mcap");
    let _ = std::fs::remove_file(&link);
    std::fs::hard_link(&input, &link).unwrap();
    for target in [&input, &link] {
        let err = recover(&input, target).unwrap_err();
        assert!(err.to_string().contains("never overwrites"), "{err}");
    }
    assert_eq!(std::fs::read(&input).unwrap(), &bytes[..cut]);
    let output = temp_file("recovered.mcap");
    let report = recover(&input, &output).unwrap();
    assert!(report.messages > 0);
    assert_eq!(
        strictly(&std::fs::read(&output).unwrap()).0.len(),
        report.messages
    );
    assert!(!temp_file("recovered.mcap.partial").exists());
    // Not MCAP at all: an error naming the file, and nothing written.
    let junk = temp_file("junk.mcap");
    std::fs::write(&junk, b"definitely not a recording").unwrap();
    let nothing = temp_file("nothing.mcap");
    let err = recover(&junk, &nothing).unwrap_err();
    assert!(err.to_string().contains("junk.mcap"), "{err}");
    assert!(!nothing.exists() && !temp_file("nothing.mcap.partial").exists());
    for f in [input, link, output, junk] {
        std::fs::remove_file(f).unwrap();
    }
}
