//! The arm camera's model for a log, from what the caller gives, the log's `camera_info` topic
//! and the image channel's metadata.
//!
//! `hal::CameraModel` is a camera looking straight down: the image size, the ground sampling
//! distance (metres of ground per pixel) and where the footprint's centre is in the body frame.
//! Each comes from the first source that has it:
//! - image size: the frames themselves;
//! - ground sampling: the value given; else the camera's height above the ground given, over the
//!   focal length of a calibrated `camera_info` (`sensor_msgs/msg/CameraInfo`, `k[0]` after
//!   binning); else the image channel's metadata (our recordings store it there); else an error;
//! - footprint centre: the value given; else the image channel's metadata; else the given
//!   default (a mounting is not part of CameraInfo).
//!
//! The principal point and distortion of a calibrated camera are not used: the model puts the
//! optical axis at the image centre, so images should be rectified.

use std::collections::BTreeMap;

use hal::CameraModel;

use crate::error::DatasetError;
use crate::msgs::{CameraInfoMsg, RosMsg};
use crate::reader::LogContents;
use crate::recorder::{META_CX, META_CY, META_GSD};
use crate::topics::Topics;

/// Focal lengths further apart than this are refused: the model has one ground sampling.
const SQUARE_PIXEL_TOLERANCE: f64 = 0.01;

/// What the caller knows about the arm camera; each value given takes precedence over the log.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CameraSettings {
    /// Ground sampling distance, metres per pixel.
    pub ground_sampling_m: Option<f64>,
    /// The camera's height above the ground, metres: with a calibrated `camera_info`, the
    /// ground sampling is this over the focal length.
    pub height_above_ground_m: Option<f64>,
    /// The footprint centre in the body frame (forward, left), metres.
    pub centre_m: Option<(f64, f64)>,
    /// The footprint centre when neither `centre_m` nor the log gives one.
    pub default_centre_m: (f64, f64),
}

/// Where a part of the camera model came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CameraSource {
    /// The caller gave it.
    Given,
    /// The caller's camera height over the focal length of the log's `camera_info`.
    CameraInfo,
    /// The image channel's metadata (our recordings).
    ChannelMetadata,
    /// The caller's default.
    Default,
}

impl CameraSource {
    /// A short name for reports.
    pub fn name(self) -> &'static str {
        match self {
            CameraSource::Given => "given",
            CameraSource::CameraInfo => "camera_info",
            CameraSource::ChannelMetadata => "channel metadata",
            CameraSource::Default => "default",
        }
    }
}

/// Where the ground sampling and the footprint centre of a replay's camera model came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CameraOrigin {
    /// Of the ground sampling.
    pub ground_sampling: CameraSource,
    /// Of the footprint centre.
    pub centre: CameraSource,
}

/// The first `camera_info` of the log that decodes, with the problems of those that did not.
fn first_camera_info(
    contents: &LogContents,
    topics: &Topics,
    problems: &mut Vec<DatasetError>,
) -> Option<CameraInfoMsg> {
    let topic = topics.camera_info();
    for m in contents.messages.iter().filter(|m| m.topic == topic) {
        match m.decode() {
            Ok(RosMsg::CameraInfo(info)) => return Some(*info),
            Ok(other) => problems.push(m.error(format!(
                "expected sensor_msgs/msg/CameraInfo, found {}",
                other.type_name()
            ))),
            Err(e) => problems.push(e),
        }
    }
    None
}

/// The camera model of a log whose frames are `size` (width, height) pixels, the image channel
/// carrying `metadata` (see the module docs).
pub(crate) fn camera_model(
    contents: &LogContents,
    topics: &Topics,
    settings: &CameraSettings,
    size: (u32, u32),
    metadata: &BTreeMap<String, String>,
    problems: &mut Vec<DatasetError>,
) -> Result<(CameraModel, CameraOrigin), DatasetError> {
    let fail = |detail: String| DatasetError::Camera {
        path: contents.path.clone(),
        detail,
    };
    let num = |k: &str| metadata.get(k).and_then(|v| v.parse::<f64>().ok());
    let info = first_camera_info(contents, topics, problems);
    let topic = topics.camera_info();
    let focal = |info: &CameraInfoMsg| -> Result<f64, String> {
        let (fx, fy) = info.focal_px().ok_or_else(|| {
            format!("{topic} is uncalibrated (k[0] = 0): it gives no focal length")
        })?;
        if (fx - fy).abs() > SQUARE_PIXEL_TOLERANCE * fx.max(fy) {
            return Err(format!(
                "{topic} has focal lengths fx = {fx} and fy = {fy} px: the camera model needs square pixels"
            ));
        }
        let expected = info.image_size();
        if expected != size {
            return Err(format!(
                "{topic} describes {}x{} images, but the frames are {}x{}",
                expected.0, expected.1, size.0, size.1
            ));
        }
        Ok((fx + fy) / 2.0)
    };
    let (ground_sampling_m, gsd_from) = match (
        settings.ground_sampling_m,
        settings.height_above_ground_m,
    ) {
        (Some(g), _) => (g, CameraSource::Given),
        (None, Some(h)) => {
            let info = info.as_ref().ok_or_else(|| {
                fail(format!(
                    "a camera height above the ground was given, but the log has no camera_info on {topic}"
                ))
            })?;
            (h / focal(info).map_err(fail)?, CameraSource::CameraInfo)
        }
        (None, None) => match num(META_GSD) {
            Some(g) => (g, CameraSource::ChannelMetadata),
            None => {
                let calibrated = info.as_ref().is_some_and(|i| i.focal_px().is_some());
                let why = if calibrated {
                    format!("{topic} gives the focal length, but the camera's height above the ground is not known")
                } else {
                    format!(
                        "the image topic {} stores no ground sampling and {topic} has no calibrated camera_info",
                        topics.image
                    )
                };
                return Err(fail(format!("no ground sampling distance: {why}")));
            }
        },
    };
    if !(ground_sampling_m.is_finite() && ground_sampling_m > 0.0) {
        return Err(fail(format!(
            "a ground sampling distance of {ground_sampling_m} m per pixel"
        )));
    }
    let ((centre_x_m, centre_y_m), centre_from) =
        match (settings.centre_m, num(META_CX), num(META_CY)) {
            (Some(c), _, _) => (c, CameraSource::Given),
            (None, Some(x), Some(y)) => ((x, y), CameraSource::ChannelMetadata),
            _ => (settings.default_centre_m, CameraSource::Default),
        };
    if !(centre_x_m.is_finite() && centre_y_m.is_finite()) {
        return Err(fail(format!(
            "a footprint centre of ({centre_x_m}, {centre_y_m}) m"
        )));
    }
    let model = CameraModel {
        width: size.0,
        height: size.1,
        ground_sampling_m,
        centre_x_m,
        centre_y_m,
    };
    let origin = CameraOrigin {
        ground_sampling: gsd_from,
        centre: centre_from,
    };
    Ok((model, origin))
}
