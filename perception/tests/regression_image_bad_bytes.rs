//! The image loader against bad files, as an outside campaign fed it: headers announcing
//! 20000 x 20000 or 60000 x 60000 pixels (which aborted on the allocation or ended in OpenCV's
//! assertion text), truncated JPEG and PNG files (read as whole frames), and a bounded
//! proptest corpus of small real PNG and JPEG files damaged at random. Reading gives a frame or
//! a typed error, never a panic, and never a frame from a file cut short.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use hal::{Frame, PixelEncoding};
use opencv::core::Vector;
use perception::{read_frame, write_png, PerceptionError};
use proptest::prelude::*;
use proptest::sample::Index;

fn temp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("perception-images-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

/// A 48 x 32 colour frame with some structure for the encoders to work on.
fn pattern() -> Frame {
    let (w, h) = (48u32, 32u32);
    let data = (0..w * h)
        .flat_map(|i| {
            let (x, y) = (i % w, i / w);
            [(x * 5) as u8, (y * 7) as u8, ((x + y) * 3) as u8]
        })
        .collect();
    Frame::new(0.0, w, h, PixelEncoding::Rgb8, data).unwrap()
}

/// The small PNG and JPEG files of the corpus.
fn corpus() -> &'static [(&'static str, Vec<u8>)] {
    static FILES: OnceLock<Vec<(&'static str, Vec<u8>)>> = OnceLock::new();
    FILES.get_or_init(|| {
        let path = temp("pattern.png");
        write_png(&path, &pattern()).unwrap();
        let png = std::fs::read(&path).unwrap();
        let mat = opencv::imgcodecs::imdecode(
            &Vector::<u8>::from_slice(&png),
            opencv::imgcodecs::IMREAD_COLOR,
        )
        .unwrap();
        let mut jpeg = Vector::<u8>::new();
        opencv::imgcodecs::imencode(".jpg", &mat, &mut jpeg, &Vector::new()).unwrap();
        vec![("png", png), ("jpg", jpeg.as_slice().to_vec())]
    })
}

fn read(name: &str, bytes: &[u8]) -> Result<Frame, PerceptionError> {
    let path = temp(name);
    std::fs::write(&path, bytes).unwrap();
    read_frame(&path)
}

fn decode_error(result: Result<Frame, PerceptionError>) -> String {
    match result {
        Err(e @ PerceptionError::Decode { .. }) => e.to_string(),
        Err(other) => panic!("not a decode error: {other}"),
        Ok(f) => panic!("a {}x{} frame from a bad file", f.width, f.height),
    }
}

/// Offset of the first JPEG start-of-frame marker's height field.
fn jpeg_sof(bytes: &[u8]) -> usize {
    let i = bytes
        .windows(2)
        .position(|w| w[0] == 0xFF && w[1] == 0xC0)
        .unwrap();
    i + 5
}

#[test]
fn the_corpus_files_read_as_the_pattern() {
    for (ext, bytes) in corpus() {
        let frame = read(&format!("whole.{ext}"), bytes).unwrap();
        assert_eq!((frame.width, frame.height), (48, 32), "{ext}");
    }
}

#[test]
fn headers_announcing_huge_images_are_refused_before_decoding() {
    let (_, png) = &corpus()[0];
    let (_, jpeg) = &corpus()[1];
    for side in [20_000u32, 60_000] {
        let mut big = png.clone();
        big[16..20].copy_from_slice(&side.to_be_bytes());
        big[20..24].copy_from_slice(&side.to_be_bytes());
        let text = decode_error(read("huge.png", &big));
        assert!(text.contains("huge.png"), "{text}");
        assert!(
            text.contains(&format!("announces {side}x{side} pixels")),
            "{text}"
        );
        let mut big = jpeg.clone();
        let at = jpeg_sof(&big);
        let side16 = u16::try_from(side).unwrap().to_be_bytes();
        big[at..at + 2].copy_from_slice(&side16);
        big[at + 2..at + 4].copy_from_slice(&side16);
        let text = decode_error(read("huge.jpg", &big));
        assert!(
            text.contains(&format!("announces {side}x{side} pixels")),
            "{text}"
        );
    }
    let mut empty = png.clone();
    empty[16..20].copy_from_slice(&0u32.to_be_bytes());
    assert!(decode_error(read("zero.png", &empty)).contains("announces 0x32"));
}

#[test]
fn truncated_files_are_refused_at_every_cut() {
    for (ext, bytes) in corpus() {
        for cut in (1..bytes.len()).step_by(7).chain([bytes.len() - 1]) {
            let name = format!("cut.{ext}");
            let text = decode_error(read(&name, &bytes[..cut]));
            assert!(
                text.contains("truncated") || text.contains("announces"),
                "{cut}: {text}"
            );
        }
    }
}

#[derive(Debug, Clone)]
enum Mutation {
    Flip(Index, u8),
    Overwrite(Index, Vec<u8>),
    Cut(Index),
    Remove(Index, Index),
    Insert(Index, Vec<u8>),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        (any::<Index>(), 1u8..=255).prop_map(|(i, m)| Mutation::Flip(i, m)),
        (any::<Index>(), prop::collection::vec(any::<u8>(), 1..8))
            .prop_map(|(i, b)| Mutation::Overwrite(i, b)),
        any::<Index>().prop_map(Mutation::Cut),
        (any::<Index>(), any::<Index>()).prop_map(|(a, b)| Mutation::Remove(a, b)),
        (any::<Index>(), prop::collection::vec(any::<u8>(), 1..32))
            .prop_map(|(i, b)| Mutation::Insert(i, b)),
    ]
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
        Mutation::Cut(i) => bytes.truncate(i.index(bytes.len())),
        Mutation::Remove(a, b) => {
            let start = a.index(bytes.len());
            let end = (start + b.index(bytes.len() / 4 + 1)).min(bytes.len());
            bytes.drain(start..end);
        }
        Mutation::Insert(i, new) => {
            let at = i.index(bytes.len() + 1);
            bytes.splice(at..at, new.iter().copied());
        }
    }
}

/// `perception`'s limit on the pixels of an image file (`MAX_IMAGE_PIXELS`, not exported).
const MAX_PIXELS: u64 = 1 << 26;

fn frame_is_sound(frame: &Frame, path: &Path) -> Result<(), TestCaseError> {
    let pixels = u64::from(frame.width) * u64::from(frame.height);
    prop_assert!(pixels > 0 && pixels <= MAX_PIXELS, "{}", path.display());
    prop_assert_eq!(
        frame.data.len() as u64,
        pixels * frame.encoding.channels() as u64
    );
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 512,
        max_shrink_iters: 256,
        ..ProptestConfig::default()
    })]

    #[test]
    fn damaged_images_give_a_frame_or_a_typed_error(
        which in 0usize..2,
        mutations in prop::collection::vec(mutation(), 1..=3),
    ) {
        let (ext, original) = &corpus()[which];
        let mut bytes = original.clone();
        for m in &mutations {
            apply(&mut bytes, m);
        }
        // Cut and nothing else: no end marker is left (later mutations could bring one back).
        let only_cut = matches!(mutations[..], [Mutation::Cut(_)]) && bytes.len() < original.len();
        let path = temp(&format!("damaged.{ext}"));
        std::fs::write(&path, &bytes).unwrap();
        match read_frame(&path) {
            Ok(frame) => {
                prop_assert!(!only_cut, "read a frame from a file cut short");
                frame_is_sound(&frame, &path)?;
            }
            Err(PerceptionError::Decode { path: p, .. }) => prop_assert_eq!(p, path),
            Err(PerceptionError::WrongChannels { what, .. }) => {
                prop_assert_eq!(what, path.display().to_string());
            }
            Err(PerceptionError::OpenCv { .. }) => {}
            Err(other) => prop_assert!(false, "unexpected error: {}", other),
        }
    }
}
