//! Export of a log's frames as PNG files (with an index CSV) and its poses as a CSV.

use std::fmt::Write as _;
use std::path::Path;

use hal::{Frame, PixelEncoding, Stamped};

use crate::error::DatasetError;
use crate::reader::LogContents;
use crate::topics::Topics;

/// What an export wrote and what it could not use.
#[derive(Debug, Clone, PartialEq)]
pub struct ExportSummary {
    /// PNG frames written (`frame_NNNNN.png`, listed in `frames.csv`).
    pub frames: usize,
    /// Rows of `poses.csv` (`stamp_s,x_m,y_m,theta_rad`).
    pub poses: usize,
    /// Messages that could not be exported.
    pub problems: Vec<DatasetError>,
}

fn io(path: &Path, e: impl std::fmt::Display) -> DatasetError {
    DatasetError::Io {
        path: path.display().to_string(),
        detail: e.to_string(),
    }
}

/// Saves a frame as PNG (RGB for colour, grey for mono).
pub fn save_png(frame: &Frame, path: &Path) -> Result<(), DatasetError> {
    let (w, h) = (frame.width, frame.height);
    let saved = match frame.encoding {
        PixelEncoding::Mono8 => {
            image::GrayImage::from_raw(w, h, frame.data.clone()).map(|img| img.save(path))
        }
        PixelEncoding::Rgb8 => {
            image::RgbImage::from_raw(w, h, frame.data.clone()).map(|img| img.save(path))
        }
        PixelEncoding::Bgr8 => {
            let rgb = frame
                .data
                .chunks_exact(3)
                .flat_map(|p| [p[2], p[1], p[0]])
                .collect();
            image::RgbImage::from_raw(w, h, rgb).map(|img| img.save(path))
        }
    };
    match saved {
        Some(Ok(())) => Ok(()),
        Some(Err(e)) => Err(io(path, e)),
        None => Err(io(path, "frame size does not match its data")),
    }
}

/// Writes the frames and poses of `contents` into `out` (created if missing).
pub fn export(
    contents: &LogContents,
    topics: &Topics,
    out: &Path,
) -> Result<ExportSummary, DatasetError> {
    std::fs::create_dir_all(out).map_err(|e| io(out, e))?;
    let mut problems: Vec<DatasetError> = contents.damage.iter().cloned().collect();
    let mut frames_csv = String::from("file,stamp_s,sequence,width,height,encoding\n");
    let mut poses_csv = String::from("stamp_s,x_m,y_m,theta_rad\n");
    let (mut frames, mut poses) = (0, 0);
    for m in &contents.messages {
        if m.topic == topics.image {
            match m.frame() {
                Ok(f) => {
                    let name = format!("frame_{frames:05}.png");
                    save_png(&f, &out.join(&name))?;
                    let _ = writeln!(
                        frames_csv,
                        "{name},{:.9},{},{},{},{}",
                        f.stamp_s,
                        m.sequence,
                        f.width,
                        f.height,
                        f.encoding.ros_name()
                    );
                    frames += 1;
                }
                Err(e) => problems.push(e),
            }
        } else if m.topic == topics.pose {
            match m.pose() {
                Ok(Stamped {
                    value: p,
                    stamp_s: stamp,
                }) => {
                    let _ = writeln!(
                        poses_csv,
                        "{stamp:.9},{:.6},{:.6},{:.6}",
                        p.x_m, p.y_m, p.theta_rad
                    );
                    poses += 1;
                }
                Err(e) => problems.push(e),
            }
        }
    }
    for (name, text) in [("frames.csv", &frames_csv), ("poses.csv", &poses_csv)] {
        let path = out.join(name);
        std::fs::write(&path, text).map_err(|e| io(&path, e))?;
    }
    Ok(ExportSummary {
        frames,
        poses,
        problems,
    })
}
