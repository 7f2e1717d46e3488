//! The superpixel stage: OpenCV's SLIC (the reference) or this crate's Rust SLIC kernel, on the
//! CIE Lab working image. Both return a dense label image with labels `0..count`.

mod opencv_slic;
mod rust_slic;

use crate::config::{SlicConfig, SuperpixelBackend};
use opencv::prelude::*;

use crate::error::{CvContext as _, PerceptionError};

/// A label per pixel of the working image, row-major, labels in `0..count`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Superpixels {
    /// Width, pixels.
    pub width: usize,
    /// Height, pixels.
    pub height: usize,
    /// `width * height` labels.
    pub labels: Vec<u32>,
    /// Number of superpixels.
    pub count: usize,
}

impl Superpixels {
    /// Renumbers labels densely from 0 in the order they first appear (row-major).
    pub(crate) fn from_sparse(width: usize, height: usize, mut labels: Vec<u32>) -> Self {
        let max = labels.iter().copied().max().unwrap_or(0) as usize;
        let mut map = vec![u32::MAX; max + 1];
        let mut count = 0u32;
        for l in &mut labels {
            let slot = &mut map[*l as usize];
            if *slot == u32::MAX {
                *slot = count;
                count += 1;
            }
            *l = *slot;
        }
        Self {
            width,
            height,
            labels,
            count: count as usize,
        }
    }

    /// A 0/255 mask of the pixels whose right or lower neighbour has another label.
    pub fn boundary_mask(&self) -> Vec<u8> {
        let (w, h) = (self.width, self.height);
        let mut out = vec![0u8; w * h];
        for y in 0..h {
            for x in 0..w {
                let i = y * w + x;
                let l = self.labels[i];
                let right = x + 1 < w && self.labels[i + 1] != l;
                let down = y + 1 < h && self.labels[i + w] != l;
                if right || down {
                    out[i] = 255;
                }
            }
        }
        out
    }
}

/// Computes superpixels of an 8-bit CIE Lab image (`lab`: 3 bytes per pixel, OpenCV's scaling).
pub fn compute(
    lab: &opencv::core::Mat,
    width: usize,
    height: usize,
    config: &SlicConfig,
) -> Result<Superpixels, PerceptionError> {
    match config.backend {
        SuperpixelBackend::OpenCv => opencv_slic::compute(lab, width, height, config),
        SuperpixelBackend::Rust => {
            let bytes = lab.data_bytes().cv("Lab image data")?;
            Ok(rust_slic::compute(bytes, width, height, config))
        }
    }
}
