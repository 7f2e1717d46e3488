//! Frames in and out of OpenCV, and image files.

use std::path::Path;

use hal::{Frame, PixelEncoding};
use opencv::core::{Mat, Vec3b, Vector, CV_8U};
use opencv::prelude::*;

use crate::error::{CvContext as _, PerceptionError};

/// Checks that a frame's size and data agree (its fields are public, so `Frame::new`'s checks
/// may have been bypassed).
pub(crate) fn check_frame(frame: &Frame) -> Result<(), PerceptionError> {
    if frame.width == 0 || frame.height == 0 {
        return Err(PerceptionError::InvalidFrame {
            detail: format!("empty frame of {}x{} pixels", frame.width, frame.height),
        });
    }
    if frame.width > 1 << 15 || frame.height > 1 << 15 {
        return Err(PerceptionError::InvalidFrame {
            detail: format!(
                "{}x{} pixels is larger than 32768 on a side",
                frame.width, frame.height
            ),
        });
    }
    let expected = frame.width as usize * frame.height as usize * frame.encoding.channels();
    if frame.data.len() != expected {
        return Err(PerceptionError::InvalidFrame {
            detail: format!(
                "{} bytes for a {}x{} {} frame, expected {expected}",
                frame.data.len(),
                frame.width,
                frame.height,
                frame.encoding.ros_name()
            ),
        });
    }
    Ok(())
}

/// Checks that a frame is usable and has three colour channels.
pub(crate) fn check_colour_frame(frame: &Frame, what: &str) -> Result<(), PerceptionError> {
    check_frame(frame)?;
    if !matches!(frame.encoding.channels(), 1 | 3) {
        return Err(PerceptionError::WrongChannels {
            what: what.to_string(),
            found: frame.encoding.channels(),
            expected: "3 (a colour frame, rgb8 or bgr8) or 1 (mono8)".to_string(),
        });
    }
    Ok(())
}

/// A colour frame as an owned 8-bit BGR matrix.
pub(crate) fn bgr_mat(frame: &Frame) -> Result<Mat, PerceptionError> {
    check_colour_frame(frame, "frame")?;
    let rows = frame.height as i32;
    let cols = frame.width as i32;
    let mut out = Mat::default();
    if frame.encoding.channels() == 1 {
        // A monochrome camera: grey in all three channels (the colour features are then those
        // of a grey world, and the classifier decides on brightness and texture).
        let view = Mat::new_rows_cols_with_bytes::<u8>(rows, cols, &frame.data).cv("frame view")?;
        opencv::imgproc::cvt_color_def(&view, &mut out, opencv::imgproc::COLOR_GRAY2BGR)
            .cv("grey to colour")?;
        return Ok(out);
    }
    let view = Mat::new_rows_cols_with_bytes::<Vec3b>(rows, cols, &frame.data).cv("frame view")?;
    match frame.encoding {
        PixelEncoding::Bgr8 => view.copy_to(&mut out).cv("frame copy")?,
        _ => opencv::imgproc::cvt_color_def(&view, &mut out, opencv::imgproc::COLOR_RGB2BGR)
            .cv("frame colour order")?,
    }
    Ok(out)
}

/// An 8-bit matrix of 1 or 3 channels (BGR) as a frame.
pub(crate) fn mat_to_frame(mat: &Mat, stamp_s: f64) -> Result<Frame, PerceptionError> {
    let encoding = match mat.channels() {
        1 => PixelEncoding::Mono8,
        3 => PixelEncoding::Bgr8,
        n => {
            return Err(PerceptionError::WrongChannels {
                what: "image".to_string(),
                found: n as usize,
                expected: "1 (grey) or 3 (colour)".to_string(),
            })
        }
    };
    let data = if mat.is_continuous() {
        mat.data_bytes().cv("image data")?.to_vec()
    } else {
        let mut copy = Mat::default();
        mat.copy_to(&mut copy).cv("image copy")?;
        copy.data_bytes().cv("image data")?.to_vec()
    };
    Frame::new(
        stamp_s,
        mat.cols() as u32,
        mat.rows() as u32,
        encoding,
        data,
    )
    .map_err(|e| PerceptionError::InvalidFrame {
        detail: e.to_string(),
    })
}

/// The most pixels an image file may announce (64 megapixels, e.g. 8192 x 8192): larger ones are
/// refused from their header, before anything is decoded or allocated.
pub const MAX_IMAGE_PIXELS: u64 = 1 << 26;

/// The width and height a PNG or JPEG header announces (`None` for other formats or a header
/// too short to say).
fn announced_size(bytes: &[u8]) -> Option<(u64, u64)> {
    if bytes.starts_with(b"\x89PNG\r\n\x1a\n") && bytes.len() >= 24 && &bytes[12..16] == b"IHDR" {
        let be = |b: &[u8]| u64::from(u32::from_be_bytes([b[0], b[1], b[2], b[3]]));
        return Some((be(&bytes[16..20]), be(&bytes[20..24])));
    }
    if bytes.starts_with(&[0xFF, 0xD8]) {
        // Walk the markers to the first start-of-frame (SOF0..SOF15 but DHT, JPG and DAC).
        let mut i = 2usize;
        while i + 4 <= bytes.len() {
            if bytes[i] != 0xFF {
                return None;
            }
            let marker = bytes[i + 1];
            if marker == 0xFF {
                i += 1;
                continue;
            }
            let len = usize::from(u16::from_be_bytes([bytes[i + 2], bytes[i + 3]]));
            let is_sof = (0xC0..=0xCF).contains(&marker) && ![0xC4, 0xC8, 0xCC].contains(&marker);
            if is_sof && i + 9 <= bytes.len() {
                let h = u64::from(u16::from_be_bytes([bytes[i + 5], bytes[i + 6]]));
                let w = u64::from(u16::from_be_bytes([bytes[i + 7], bytes[i + 8]]));
                return Some((w, h));
            }
            if marker == 0xDA || len < 2 {
                return None;
            }
            i += 2 + len;
        }
    }
    None
}

/// Why a PNG or JPEG file is cut short, if it is: a PNG must end with its `IEND` chunk, a JPEG
/// with its end-of-image marker (a few bytes of padding after it are allowed).
fn truncation(bytes: &[u8]) -> Option<&'static str> {
    if bytes.starts_with(b"\x89PNG\r\n\x1a\n") {
        let tail = &bytes[bytes.len().saturating_sub(12)..];
        if tail.len() < 12 || &tail[4..8] != b"IEND" {
            return Some("the PNG file is truncated: it does not end with its IEND chunk");
        }
    } else if bytes.starts_with(&[0xFF, 0xD8]) {
        let tail = &bytes[bytes.len().saturating_sub(64)..];
        if !tail.windows(2).any(|w| w == [0xFF, 0xD9]) {
            return Some(
                "the JPEG file is truncated: it does not end with its end-of-image marker",
            );
        }
    }
    None
}

/// Reads an image file (PNG, JPEG, and the other formats OpenCV decodes) as a frame: `bgr8` for
/// colour images, `mono8` for grey ones. Images with an alpha channel, two channels or more than
/// eight bits per channel are refused; so are truncated PNG and JPEG files, and images whose
/// header announces more than [`MAX_IMAGE_PIXELS`], before decoding.
pub fn read_frame(path: &Path) -> Result<Frame, PerceptionError> {
    let bytes = std::fs::read(path).map_err(|error| PerceptionError::Io {
        path: path.to_path_buf(),
        error,
    })?;
    if bytes.is_empty() {
        return Err(PerceptionError::Decode {
            path: path.to_path_buf(),
            detail: "the file is empty".to_string(),
        });
    }
    if let Some((w, h)) = announced_size(&bytes) {
        if w == 0 || h == 0 || w.saturating_mul(h) > MAX_IMAGE_PIXELS || w > 1 << 15 || h > 1 << 15
        {
            return Err(PerceptionError::Decode {
                path: path.to_path_buf(),
                detail: format!(
                    "its header announces {w}x{h} pixels; at most {MAX_IMAGE_PIXELS} pixels and \
                     32768 on a side are read"
                ),
            });
        }
    }
    if let Some(detail) = truncation(&bytes) {
        return Err(PerceptionError::Decode {
            path: path.to_path_buf(),
            detail: detail.to_string(),
        });
    }
    let buf = Vector::<u8>::from_slice(&bytes);
    let mat =
        opencv::imgcodecs::imdecode(&buf, opencv::imgcodecs::IMREAD_UNCHANGED).map_err(|e| {
            PerceptionError::Decode {
                path: path.to_path_buf(),
                detail: format!("the decoder refused it: {}", e.message),
            }
        })?;
    if mat.empty() || mat.rows() <= 0 || mat.cols() <= 0 {
        return Err(PerceptionError::Decode {
            path: path.to_path_buf(),
            detail: "not a readable image (corrupt, truncated, zero-sized or of an unknown format)"
                .to_string(),
        });
    }
    if mat.depth() != CV_8U {
        return Err(PerceptionError::Decode {
            path: path.to_path_buf(),
            detail: "only 8 bits per channel are supported".to_string(),
        });
    }
    let channels = mat.channels() as usize;
    if channels != 1 && channels != 3 {
        return Err(PerceptionError::WrongChannels {
            what: path.display().to_string(),
            found: channels,
            expected: "1 (grey) or 3 (colour, no alpha)".to_string(),
        });
    }
    mat_to_frame(&mat, 0.0)
}

/// Writes a frame as a PNG file.
pub fn write_png(path: &Path, frame: &Frame) -> Result<(), PerceptionError> {
    check_frame(frame)?;
    let rows = frame.height as i32;
    let cols = frame.width as i32;
    let mut out = Vector::<u8>::new();
    let params = Vector::<i32>::new();
    match frame.encoding {
        PixelEncoding::Mono8 => {
            let view =
                Mat::new_rows_cols_with_bytes::<u8>(rows, cols, &frame.data).cv("frame view")?;
            opencv::imgcodecs::imencode(".png", &view, &mut out, &params).cv("PNG encoding")?;
        }
        _ => {
            let bgr = bgr_mat(frame)?;
            opencv::imgcodecs::imencode(".png", &bgr, &mut out, &params).cv("PNG encoding")?;
        }
    }
    std::fs::write(path, out.as_slice()).map_err(|error| PerceptionError::Io {
        path: path.to_path_buf(),
        error,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn png_round_trip_keeps_pixels_and_channel_order() {
        let dir = std::env::temp_dir().join(format!("perception-raster-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let data: Vec<u8> = (0..4 * 3 * 3).map(|i| (i * 7) as u8).collect();
        let rgb = Frame::new(0.0, 4, 3, PixelEncoding::Rgb8, data).unwrap();
        let path = dir.join("rgb.png");
        write_png(&path, &rgb).unwrap();
        let back = read_frame(&path).unwrap();
        assert_eq!(back.encoding, PixelEncoding::Bgr8);
        assert_eq!((back.width, back.height), (4, 3));
        for v in 0..3 {
            for u in 0..4 {
                assert_eq!(back.rgb(u, v), rgb.rgb(u, v));
            }
        }
        // Cut short, a PNG is refused by name; so is a header announcing a huge image.
        let whole = std::fs::read(&path).unwrap();
        let cut = dir.join("cut.png");
        std::fs::write(&cut, &whole[..whole.len() - 20]).unwrap();
        let e = read_frame(&cut).unwrap_err().to_string();
        assert!(e.contains("truncated") && e.contains("cut.png"), "{e}");
        let mut huge = whole.clone();
        huge[16..20].copy_from_slice(&60000u32.to_be_bytes());
        huge[20..24].copy_from_slice(&60000u32.to_be_bytes());
        let big = dir.join("big.png");
        std::fs::write(&big, &huge).unwrap();
        let e = read_frame(&big).unwrap_err().to_string();
        assert!(e.contains("60000x60000"), "{e}");
        let grey = Frame::new(0.0, 2, 2, PixelEncoding::Mono8, vec![0, 50, 100, 250]).unwrap();
        let path = dir.join("grey.png");
        write_png(&path, &grey).unwrap();
        assert_eq!(read_frame(&path).unwrap(), grey);
    }
}
