//! The picture of a study's missions on one map: the true classes of the ground, and per planner
//! its path with its readings, so the planners' habits can be seen side by side (where they
//! read, how far they stray, what ground their camera covered). The MVP study draws its
//! terrain, paths from the start corner to the goal and spectrometer readings; the Mars study its
//! location types, ridges, paths and UV readings, with the ground the camera saw.

use std::path::Path;

use anyhow::Context as _;
use plotters::prelude::*;

use super::boxplot::{ensure_font, FONT};

/// One planner's mission.
#[derive(Debug, Clone, PartialEq)]
pub struct PathPanel {
    /// A caption line (planner, gain, readings).
    pub caption: String,
    /// The cells stood on, the start first.
    pub path: Vec<usize>,
    /// The cells read, once per reading (a cell read twice is drawn larger).
    pub readings: Vec<usize>,
    /// Per cell, whether the camera saw it: unseen ground is drawn faded. Empty: all drawn full.
    pub seen: Vec<bool>,
}

/// Everything the picture shows.
#[derive(Debug, Clone, PartialEq)]
pub struct PathsPicture {
    /// Cells along x.
    pub width: usize,
    /// Cells along y (drawn upwards).
    pub height: usize,
    /// True class per cell, row-major (`y * width + x`), classes 0 to 2.
    pub classes: Vec<u8>,
    /// Per cell, whether the robot cannot enter it (drawn dark). Empty: none blocked.
    pub blocked: Vec<bool>,
    /// A title line.
    pub title: String,
    /// What the colours and marks mean, wrapped under the panels.
    pub legend: String,
    /// One panel per planner.
    pub panels: Vec<PathPanel>,
}

/// The colours of the three classes, by name for legends: sand, grey, blue.
pub const CLASS_COLOUR_NAMES: [&str; 3] = ["sand", "grey", "blue"];
const CLASS_COLOURS: [RGBColor; 3] = [
    RGBColor(226, 200, 142),
    RGBColor(170, 165, 180),
    RGBColor(140, 190, 215),
];
const BLOCKED: RGBColor = RGBColor(60, 60, 60);
const READING: RGBColor = RGBColor(200, 30, 40);
const MARGIN: i32 = 30;
const CAPTION_H: i32 = 24;
/// Height of a line of the legend under the panels.
const LEGEND_LINE_H: i32 = 17;
const COLUMNS: usize = 3;
/// About how wide a panel is drawn, in pixels.
const PANEL_PX: usize = 400;

/// Pixels per cell: panels about [`PANEL_PX`] wide, cells 8 to 24 pixels.
fn cell_px(width: usize, height: usize) -> i32 {
    (PANEL_PX / width.max(height).max(1)).clamp(8, 24) as i32
}

/// The cells of a path where it stayed put: in the MVP study, a step that stays in its cell is
/// a spectrometer reading.
pub fn stays(path: &[usize]) -> Vec<usize> {
    path.windows(2)
        .filter(|w| w[0] == w[1])
        .map(|w| w[1])
        .collect()
}

/// A class colour faded three fifths of the way to white.
fn faded(c: RGBColor) -> RGBColor {
    let f = |v: u8| (u16::from(v) + (255 - u16::from(v)) * 3 / 5) as u8;
    RGBColor(f(c.0), f(c.1), f(c.2))
}

/// Writes the picture to a PNG file: the panels in rows of three.
pub fn paths_png(path: &Path, picture: &PathsPicture) -> anyhow::Result<()> {
    ensure_font()?;
    let (w, h) = (picture.width as i32, picture.height as i32);
    let cell = cell_px(picture.width, picture.height);
    let (side_x, side_y) = (w * cell, h * cell);
    let columns = picture.panels.len().clamp(1, COLUMNS) as i32;
    let rows = picture.panels.len().div_ceil(COLUMNS).max(1) as i32;
    let width = (columns * (side_x + MARGIN) + MARGIN) as u32;
    let legend_font = (FONT, 13).into_font();
    let legend = super::wrap_text(
        &picture.legend,
        &legend_font,
        width.saturating_sub(2 * MARGIN as u32),
    );
    let legend_h = LEGEND_LINE_H * legend.len() as i32;
    let height = (40 + rows * (side_y + CAPTION_H + MARGIN) + legend_h + 12) as u32;
    let cells = picture.width * picture.height;
    let drawing = || format!("drawing {}", path.display());
    super::draw_png(path, (width, height), |root| {
        root.fill(&WHITE).with_context(drawing)?;
        root.draw_text(
            &picture.title,
            &(FONT, 18).into_font().color(&BLACK),
            (MARGIN, 10),
        )
        .with_context(drawing)?;
        let label = (FONT, 14).into_font();
        for (k, panel) in picture.panels.iter().enumerate() {
            let left = MARGIN + (k % COLUMNS) as i32 * (side_x + MARGIN);
            let top = 40 + (k / COLUMNS) as i32 * (side_y + CAPTION_H + MARGIN) + CAPTION_H;
            // Cell (x, y) with y up, as the studies' maps are drawn.
            let centre = |c: usize| {
                let (x, y) = ((c % picture.width) as i32, (c / picture.width) as i32);
                (
                    left + x * cell + cell / 2,
                    top + (h - 1 - y) * cell + cell / 2,
                )
            };
            root.draw_text(&panel.caption, &label.color(&BLACK), (left, top - 18))
                .with_context(drawing)?;
            for c in 0..cells {
                let colour = if picture.blocked.get(c).copied().unwrap_or(false) {
                    BLOCKED
                } else {
                    let full = picture
                        .classes
                        .get(c)
                        .map_or(RGBColor(235, 235, 235), |&t| {
                            CLASS_COLOURS[usize::from(t) % 3]
                        });
                    if panel.seen.get(c).copied().unwrap_or(true) {
                        full
                    } else {
                        faded(full)
                    }
                };
                let (cx, cy) = centre(c);
                let (a, b) = (cell / 2, cell - cell / 2);
                root.draw(&Rectangle::new(
                    [(cx - a, cy - a), (cx + b, cy + b)],
                    colour.filled(),
                ))
                .with_context(drawing)?;
            }
            let pts: Vec<(i32, i32)> = panel
                .path
                .iter()
                .filter(|&&c| c < cells)
                .map(|&c| centre(c))
                .collect();
            root.draw(&PathElement::new(pts.clone(), BLACK.stroke_width(2)))
                .with_context(drawing)?;
            let mut reads = vec![0i32; cells];
            for &c in panel.readings.iter().filter(|&&c| c < cells) {
                reads[c] += 1;
            }
            for (c, &n) in reads.iter().enumerate() {
                if n > 0 {
                    let r = (cell / 6 + 1 + 2 * n).min(cell / 2).max(2);
                    root.draw(&Circle::new(centre(c), r, READING.filled()))
                        .with_context(drawing)?;
                }
            }
            let dot = (cell / 4).clamp(3, 5);
            if let Some(&first) = pts.first() {
                root.draw(&Circle::new(first, dot, BLACK.filled()))
                    .with_context(drawing)?;
            }
            if let Some(&last) = pts.last() {
                root.draw(&Circle::new(last, dot, WHITE.filled()))
                    .and_then(|_| root.draw(&Circle::new(last, dot, BLACK.stroke_width(2))))
                    .with_context(drawing)?;
            }
            root.draw(&Rectangle::new(
                [(left, top), (left + side_x, top + side_y)],
                BLACK.stroke_width(1),
            ))
            .with_context(drawing)?;
        }
        for (i, line) in legend.iter().enumerate() {
            root.draw_text(
                line,
                &legend_font.color(&BLACK),
                (
                    MARGIN,
                    height as i32 - legend_h - 6 + i as i32 * LEGEND_LINE_H,
                ),
            )
            .with_context(drawing)?;
        }
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_step_that_stays_is_a_reading_and_a_move_is_not() {
        // 0 -> 1, read twice at 1, -> 5, read once at 5.
        assert_eq!(stays(&[0, 1, 1, 1, 5, 5]), vec![1, 1, 5]);
    }

    #[test]
    fn the_picture_has_a_panel_per_planner_in_rows_of_three() {
        let dir = std::env::temp_dir().join(format!("continuum-paths-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join("paths.png");
        let panel = |c: &str| PathPanel {
            caption: c.into(),
            path: vec![0, 1, 2, 5, 8],
            readings: vec![1, 1],
            seen: Vec::new(),
        };
        let mut last = panel("d");
        // The last panel's camera saw only cell 3.
        last.seen = (0..9).map(|c| c == 3).collect();
        let picture = PathsPicture {
            width: 3,
            height: 3,
            classes: vec![0, 0, 1, 1, 2, 2, 0, 1, 2],
            blocked: (0..9).map(|c| c == 6).collect(),
            title: "test".into(),
            legend: "true terrain: pavement (sand), transition (grey), wash (blue); black: path \
                     from the start (black dot) to the goal (white dot); red: readings"
                .into(),
            panels: vec![panel("a"), panel("b"), panel("c"), last],
        };
        paths_png(&file, &picture).unwrap();
        let img = image::open(&file).unwrap().to_rgb8();
        let cell = cell_px(3, 3);
        assert_eq!(cell, 24, "a small map gets the largest cells");
        let side = 3 * cell;
        assert_eq!(img.width() as i32, 3 * (side + MARGIN) + MARGIN);
        // The legend is wrapped to the picture's width: several lines at this small size, and
        // nothing of it in the right margin.
        let panels_h = 40 + 2 * (side + CAPTION_H + MARGIN);
        let legend_h = img.height() as i32 - panels_h - 12;
        assert!(
            legend_h % LEGEND_LINE_H == 0 && legend_h / LEGEND_LINE_H >= 3,
            "legend {legend_h} px high"
        );
        let width = img.width();
        let legend_rows = panels_h as u32..img.height();
        let ink = |x: u32, y: u32| img.get_pixel(x, y).0.iter().any(|&v| v < 200);
        assert!(legend_rows.clone().any(|y| (0..width).any(|x| ink(x, y))));
        assert!(!legend_rows
            .clone()
            .any(|y| (width - MARGIN as u32 + 2..width).any(|x| ink(x, y))));
        let at = |x: i32, y: i32| img.get_pixel(x as u32, y as u32).0;
        // Panel k's cell (x, y), near its lower left corner.
        let corner = |k: usize, x: i32, y: i32| {
            let left = MARGIN + (k % COLUMNS) as i32 * (side + MARGIN);
            let top = 40 + (k / COLUMNS) as i32 * (side + CAPTION_H + MARGIN) + CAPTION_H;
            at(left + x * cell + 2, top + (2 - y) * cell + cell - 3)
        };
        // Cell 3 (x 0, y 1) shows class 1; cell 6 (x 0, y 2) is blocked.
        assert_eq!(corner(0, 0, 1), [170, 165, 180]);
        assert_eq!(corner(0, 0, 2), [60, 60, 60]);
        // Cell 1 (x 1, y 0) holds two readings: red at its centre.
        let left = MARGIN;
        let top = 40 + CAPTION_H;
        assert_eq!(
            at(left + cell + cell / 2, top + 2 * cell + cell / 2),
            [200, 30, 40]
        );
        // In the last panel the camera saw cell 3 only: cell 4 (class 2) is faded.
        assert_eq!(corner(3, 0, 1), [170, 165, 180]);
        assert_eq!(corner(3, 1, 1), [209, 229, 239]);
        assert_eq!(corner(0, 1, 1), [140, 190, 215]);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
