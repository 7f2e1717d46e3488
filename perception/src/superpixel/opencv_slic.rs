//! OpenCV's `ximgproc::SuperpixelSLIC`.

use opencv::core::Mat;
use opencv::prelude::*;
use opencv::ximgproc;

use super::Superpixels;
use crate::config::{SlicAlgorithm, SlicConfig};
use crate::error::{CvContext as _, PerceptionError};

/// Smallest superpixel kept by OpenCV's connectivity step, percent of the nominal size.
const MIN_ELEMENT_PERCENT: i32 = 25;

pub(super) fn compute(
    lab: &Mat,
    width: usize,
    height: usize,
    config: &SlicConfig,
) -> Result<Superpixels, PerceptionError> {
    let algorithm = match config.algorithm {
        SlicAlgorithm::Slic => ximgproc::SLIC,
        SlicAlgorithm::Slico => ximgproc::SLICO,
        SlicAlgorithm::Mslic => ximgproc::MSLIC,
    };
    let mut slic = ximgproc::create_superpixel_slic(
        lab,
        algorithm,
        config.region_size_px as i32,
        config.ruler,
    )
    .cv("SLIC set-up")?;
    slic.iterate(config.iterations as i32)
        .cv("SLIC iterations")?;
    slic.enforce_label_connectivity(MIN_ELEMENT_PERCENT)
        .cv("SLIC connectivity")?;
    let mut labels = Mat::default();
    slic.get_labels(&mut labels).cv("SLIC labels")?;
    let raw = labels.data_typed::<i32>().cv("SLIC labels")?;
    if raw.len() != width * height {
        return Err(PerceptionError::OpenCv {
            context: "SLIC labels",
            message: format!("{} labels for {width}x{height} pixels", raw.len()),
        });
    }
    let labels: Vec<u32> = raw.iter().map(|&l| l.max(0) as u32).collect();
    Ok(Superpixels::from_sparse(width, height, labels))
}
