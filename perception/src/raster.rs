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
    if frame.encoding.channels() != 3 {
        return Err(PerceptionError::WrongChannels {
            what: what.to_string(),
            found: frame.encoding.channels(),
            expected: "3 (a colour frame, rgb8 or bgr8)".to_string(),
        });
    }
    Ok(())
}

/// A colour frame as an owned 8-bit BGR matrix.
pub(crate) fn bgr_mat(frame: &Frame) -> Result<Mat, PerceptionError> {
    check_colour_frame(frame, "frame")?;
    let rows = frame.height as i32;
    let cols = frame.width as i32;
    let view = Mat::new_rows_cols_with_bytes::<Vec3b>(rows, cols, &frame.data).cv("frame view")?;
    let mut out = Mat::default();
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

/// Reads an image file (PNG, JPEG, and the other formats OpenCV decodes) as a frame: `bgr8` for
/// colour images, `mono8` for grey ones. Images with an alpha channel, two channels or more than
/// eight bits per channel are refused.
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
    let buf = Vector::<u8>::from_slice(&bytes);
    let mat = opencv::imgcodecs::imdecode(&buf, opencv::imgcodecs::IMREAD_UNCHANGED)
        .cv("image decoding")?;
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
        let grey = Frame::new(0.0, 2, 2, PixelEncoding::Mono8, vec![0, 50, 100, 250]).unwrap();
        let path = dir.join("grey.png");
        write_png(&path, &grey).unwrap();
        assert_eq!(read_frame(&path).unwrap(), grey);
    }
}
