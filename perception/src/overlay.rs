//! A picture of a segmentation that a person can check at a glance.

use hal::{Frame, PixelEncoding};
use opencv::core::{Mat, Point, Rect, Scalar, Vec3b};
use opencv::imgproc;
use opencv::prelude::*;

use crate::error::{CvContext as _, PerceptionError};
use crate::raster::{bgr_mat, mat_to_frame};
use crate::segmenter::Segmentation;

/// Rock tints, BGR: distinct and unlike sand or shadow blue.
const PALETTE: [[u8; 3]; 6] = [
    [60, 220, 60],
    [220, 60, 220],
    [40, 200, 255],
    [255, 255, 60],
    [60, 60, 255],
    [255, 160, 60],
];
const SHADOW: [u8; 3] = [255, 70, 0];
const BOUNDARY: [u8; 3] = [0, 255, 255];

fn blend(px: &mut [u8], colour: [u8; 3], alpha: f32) {
    for (p, c) in px.iter_mut().zip(colour) {
        *p = (f32::from(*p) * (1.0 - alpha) + f32::from(c) * alpha).round() as u8;
    }
}

/// The frame with superpixel boundaries (thin yellow), shadows (blue), each rock tinted and
/// outlined in its own colour with its number (its index in `segmentation.rocks`, from 1) at
/// its centroid, and a legend.
pub fn render_overlay(
    frame: &Frame,
    segmentation: &Segmentation,
) -> Result<Frame, PerceptionError> {
    let mut mat = bgr_mat(frame)?;
    if (frame.width, frame.height) != (segmentation.width, segmentation.height) {
        return Err(PerceptionError::SizeMismatch {
            what: "the frame (against its segmentation)".to_string(),
            expected_w: segmentation.width,
            expected_h: segmentation.height,
            found_w: frame.width,
            found_h: frame.height,
        });
    }
    let (w, h) = (frame.width as usize, frame.height as usize);
    let boundaries = segmentation.boundary_mask();
    let shadows = segmentation.shadow_mask();
    let labels = &segmentation.rock_labels;
    {
        let data = mat.data_bytes_mut().cv("overlay")?;
        for y in 0..h {
            for x in 0..w {
                let i = y * w + x;
                let px = &mut data[i * 3..i * 3 + 3];
                let l = labels[i];
                if l > 0 {
                    let colour = PALETTE[(usize::from(l) - 1) % PALETTE.len()];
                    let edge = [
                        (x > 0).then(|| i - 1),
                        (x + 1 < w).then(|| i + 1),
                        (y > 0).then(|| i - w),
                        (y + 1 < h).then(|| i + w),
                    ]
                    .into_iter()
                    .any(|j| j.is_none_or(|j| labels[j] != l));
                    if edge {
                        px.copy_from_slice(&colour);
                    } else {
                        blend(px, colour, 0.35);
                    }
                } else if shadows[i] != 0 {
                    blend(px, SHADOW, 0.45);
                }
                if boundaries[i] != 0 && l == 0 {
                    blend(px, BOUNDARY, 0.45);
                }
            }
        }
    }
    let font = imgproc::FONT_HERSHEY_SIMPLEX;
    for (k, rock) in segmentation.rocks.iter().enumerate() {
        let c = Point::new(rock.centroid_px.0 as i32, rock.centroid_px.1 as i32);
        let arm = 5;
        for (a, b) in [
            (Point::new(c.x - arm, c.y), Point::new(c.x + arm, c.y)),
            (Point::new(c.x, c.y - arm), Point::new(c.x, c.y + arm)),
        ] {
            imgproc::line(&mut mat, a, b, Scalar::all(0.0), 3, imgproc::LINE_8, 0).cv("overlay")?;
            imgproc::line(&mut mat, a, b, Scalar::all(255.0), 1, imgproc::LINE_8, 0)
                .cv("overlay")?;
        }
        let text = format!("{}", k + 1);
        let at = Point::new(c.x + 6, c.y - 6);
        imgproc::put_text(
            &mut mat,
            &text,
            at,
            font,
            0.55,
            Scalar::all(0.0),
            3,
            imgproc::LINE_AA,
            false,
        )
        .cv("overlay")?;
        imgproc::put_text(
            &mut mat,
            &text,
            at,
            font,
            0.55,
            Scalar::all(255.0),
            1,
            imgproc::LINE_AA,
            false,
        )
        .cv("overlay")?;
    }
    legend(&mut mat, segmentation.rocks.len())?;
    mat_to_frame(&mat, frame.stamp_s)
}

fn legend(mat: &mut Mat, rocks: usize) -> Result<(), PerceptionError> {
    if mat.cols() < 200 || mat.rows() < 70 {
        return Ok(());
    }
    let font = imgproc::FONT_HERSHEY_SIMPLEX;
    imgproc::rectangle(
        mat,
        Rect::new(4, 4, 180, 58),
        Scalar::all(0.0),
        imgproc::FILLED,
        imgproc::LINE_8,
        0,
    )
    .cv("overlay legend")?;
    let rows: [(String, [u8; 3]); 3] = [
        (format!("rocks: {rocks}"), PALETTE[0]),
        ("shadow".to_string(), SHADOW),
        ("superpixel edge".to_string(), BOUNDARY),
    ];
    for (i, (text, colour)) in rows.iter().enumerate() {
        let y = 10 + 16 * i as i32;
        let c = Vec3b::from(*colour);
        let scalar = Scalar::new(f64::from(c[0]), f64::from(c[1]), f64::from(c[2]), 0.0);
        imgproc::rectangle(
            mat,
            Rect::new(10, y, 12, 12),
            scalar,
            imgproc::FILLED,
            imgproc::LINE_8,
            0,
        )
        .cv("overlay legend")?;
        imgproc::put_text(
            mat,
            text,
            Point::new(28, y + 11),
            font,
            0.45,
            Scalar::all(255.0),
            1,
            imgproc::LINE_AA,
            false,
        )
        .cv("overlay legend")?;
    }
    Ok(())
}

/// A mask (0 or non-zero per pixel) as a grey frame, for writing with [`crate::write_png`].
pub fn mask_frame(width: u32, height: u32, mask: &[u8]) -> Result<Frame, PerceptionError> {
    Frame::new(0.0, width, height, PixelEncoding::Mono8, mask.to_vec()).map_err(|e| {
        PerceptionError::InvalidFrame {
            detail: e.to_string(),
        }
    })
}

/// One row of a contact sheet: a frame, its true rock mask and the detected one (one byte per
/// frame pixel, non-zero for rock), and a caption.
#[derive(Debug, Clone, Copy)]
pub struct SheetRow<'a> {
    /// The frame.
    pub frame: &'a Frame,
    /// The true rock mask.
    pub truth: &'a [u8],
    /// The detected rock mask.
    pub detected: &'a [u8],
    /// Written on the row's first tile.
    pub caption: &'a str,
}

const HIT: [u8; 3] = [60, 220, 60];
const FALSE: [u8; 3] = [60, 60, 255];
const MISSED: [u8; 3] = [0, 150, 255];

fn caption(mat: &mut Mat, text: &str, at: Point, scale: f64) -> Result<(), PerceptionError> {
    let font = imgproc::FONT_HERSHEY_SIMPLEX;
    for (colour, thickness) in [(0.0, 3), (255.0, 1)] {
        imgproc::put_text(
            mat,
            text,
            at,
            font,
            scale,
            Scalar::all(colour),
            thickness,
            imgproc::LINE_AA,
            false,
        )
        .cv("contact sheet")?;
    }
    Ok(())
}

/// A contact sheet: per row, the frame | its true rocks (white) | the detection scored against
/// the truth (green: rock found, red: false rock, orange: rock missed), each tile `tile_width`
/// pixels wide, under a header naming the columns.
pub fn contact_sheet(rows: &[SheetRow<'_>], tile_width: u32) -> Result<Frame, PerceptionError> {
    let tile_w = tile_width.clamp(64, 2048) as i32;
    let mut tiles: Vec<[Mat; 3]> = Vec::with_capacity(rows.len());
    for row in rows {
        let (w, h) = (row.frame.width as usize, row.frame.height as usize);
        if row.truth.len() != w * h || row.detected.len() != w * h {
            return Err(PerceptionError::SizeMismatch {
                what: format!("the masks of contact-sheet row `{}`", row.caption),
                expected_w: row.frame.width,
                expected_h: row.frame.height,
                found_w: row.truth.len() as u32,
                found_h: 1,
            });
        }
        let image = bgr_mat(row.frame)?;
        let mut truth = image.clone();
        let mut scored = image.clone();
        {
            let t = truth.data_bytes_mut().cv("contact sheet")?;
            let d = scored.data_bytes_mut().cv("contact sheet")?;
            for i in 0..w * h {
                let (is_rock, found) = (row.truth[i] != 0, row.detected[i] != 0);
                let px = &mut t[i * 3..i * 3 + 3];
                if is_rock {
                    blend(px, [255, 255, 255], 0.75);
                } else {
                    blend(px, [0, 0, 0], 0.6);
                }
                let px = &mut d[i * 3..i * 3 + 3];
                match (is_rock, found) {
                    (true, true) => blend(px, HIT, 0.55),
                    (false, true) => blend(px, FALSE, 0.6),
                    (true, false) => blend(px, MISSED, 0.6),
                    (false, false) => blend(px, [0, 0, 0], 0.3),
                }
            }
        }
        let tile_h = ((h as f64 * f64::from(tile_w) / w.max(1) as f64).round() as i32).max(1);
        let mut out: [Mat; 3] = [Mat::default(), Mat::default(), Mat::default()];
        for (src, dst) in [&image, &truth, &scored].into_iter().zip(out.iter_mut()) {
            imgproc::resize(
                src,
                dst,
                opencv::core::Size::new(tile_w, tile_h),
                0.0,
                0.0,
                imgproc::INTER_AREA,
            )
            .cv("contact sheet")?;
        }
        caption(&mut out[0], row.caption, Point::new(6, 18), 0.45)?;
        tiles.push(out);
    }
    let header = 26;
    let height: i32 = header + tiles.iter().map(|t| t[0].rows() + 4).sum::<i32>();
    let width = 3 * tile_w + 8;
    let mut sheet = Mat::new_rows_cols_with_default(
        height.max(header + 1),
        width,
        opencv::core::CV_8UC3,
        Scalar::all(40.0),
    )
    .cv("contact sheet")?;
    for (i, title) in [
        "frame",
        "true rocks",
        "found (green) / false (red) / missed (orange)",
    ]
    .iter()
    .enumerate()
    {
        caption(
            &mut sheet,
            title,
            Point::new(i as i32 * (tile_w + 4) + 4, 18),
            0.42,
        )?;
    }
    let mut y = header;
    for row in &tiles {
        for (i, tile) in row.iter().enumerate() {
            let rect = Rect::new(i as i32 * (tile_w + 4), y, tile.cols(), tile.rows());
            let mut roi = Mat::roi_mut(&mut sheet, rect).cv("contact sheet")?;
            tile.copy_to(&mut roi).cv("contact sheet")?;
        }
        y += row[0].rows() + 4;
    }
    mat_to_frame(&sheet, 0.0)
}
