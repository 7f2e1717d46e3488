//! The picture of MVP missions on one map: the true terrain, and per planner its path from the
//! start corner to the goal with its spectrometer readings, so the planners' habits can be seen
//! side by side (where they read, how far they stray from the shortest way).

use std::path::Path;

use anyhow::Context as _;
use plotters::prelude::*;

use super::boxplot::{ensure_font, FONT};

/// One planner's mission.
#[derive(Debug, Clone, PartialEq)]
pub struct MvpPathPanel {
    /// A caption line (planner, gain, readings).
    pub caption: String,
    /// The cells stood on, the start first; a cell repeated in a row is a spectrometer reading.
    pub path: Vec<usize>,
}

/// Everything the picture shows.
#[derive(Debug, Clone, PartialEq)]
pub struct MvpPathsPicture {
    /// Cells along a side of the square map.
    pub grid: usize,
    /// True terrain class per cell, row-major (`y * grid + x`), classes 0 to 2.
    pub terrain: Vec<u8>,
    /// Names of the terrain classes.
    pub terrain_names: [String; 3],
    /// A title line.
    pub title: String,
    /// One panel per planner.
    pub panels: Vec<MvpPathPanel>,
}

const TERRAIN_COLOURS: [RGBColor; 3] = [
    RGBColor(226, 200, 142),
    RGBColor(170, 165, 180),
    RGBColor(140, 190, 215),
];
const CELL_PX: i32 = 20;
const MARGIN: i32 = 30;
const CAPTION_H: i32 = 24;
/// Height of a line of the legend under the panels.
const LEGEND_LINE_H: i32 = 17;
const COLUMNS: usize = 3;

/// Spectrometer readings per cell of a path: each step that stays in its cell.
fn readings_per_cell(path: &[usize], cells: usize) -> Vec<u32> {
    let mut readings = vec![0; cells];
    for w in path.windows(2) {
        if w[0] == w[1] && w[1] < cells {
            readings[w[1]] += 1;
        }
    }
    readings
}

/// Writes the picture to a PNG file: the panels in rows of three.
pub fn mvp_paths_png(path: &Path, picture: &MvpPathsPicture) -> anyhow::Result<()> {
    ensure_font()?;
    let g = picture.grid as i32;
    let side = g * CELL_PX;
    let columns = picture.panels.len().clamp(1, COLUMNS) as i32;
    let rows = picture.panels.len().div_ceil(COLUMNS).max(1) as i32;
    let width = (columns * (side + MARGIN) + MARGIN) as u32;
    let legend_font = (FONT, 13).into_font();
    let legend = super::wrap_text(
        &format!(
            "true terrain: {} (sand), {} (grey), {} (blue); black: path from the start (black \
             dot) to the goal (white dot); red: spectrometer readings, larger where a cell was \
             read again",
            picture.terrain_names[0], picture.terrain_names[1], picture.terrain_names[2]
        ),
        &legend_font,
        width.saturating_sub(2 * MARGIN as u32),
    );
    let legend_h = LEGEND_LINE_H * legend.len() as i32;
    let height = (40 + rows * (side + CAPTION_H + MARGIN) + legend_h + 12) as u32;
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
        let cells = picture.grid * picture.grid;
        for (k, panel) in picture.panels.iter().enumerate() {
            let left = MARGIN + (k % COLUMNS) as i32 * (side + MARGIN);
            let top = 40 + (k / COLUMNS) as i32 * (side + CAPTION_H + MARGIN) + CAPTION_H;
            // Cell (x, y) with y up, as the study's maps are drawn.
            let centre = |c: usize| {
                let (x, y) = ((c % picture.grid) as i32, (c / picture.grid) as i32);
                (
                    left + x * CELL_PX + CELL_PX / 2,
                    top + (g - 1 - y) * CELL_PX + CELL_PX / 2,
                )
            };
            root.draw_text(&panel.caption, &label.color(&BLACK), (left, top - 18))
                .with_context(drawing)?;
            for c in 0..cells {
                let colour = picture
                    .terrain
                    .get(c)
                    .map_or(RGBColor(235, 235, 235), |&t| {
                        TERRAIN_COLOURS[usize::from(t) % 3]
                    });
                let (cx, cy) = centre(c);
                let h = CELL_PX / 2;
                root.draw(&Rectangle::new(
                    [(cx - h, cy - h), (cx + h, cy + h)],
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
            for (c, &n) in readings_per_cell(&panel.path, cells).iter().enumerate() {
                if n > 0 {
                    let r = (3 + 2 * n as i32).min(CELL_PX / 2);
                    root.draw(&Circle::new(centre(c), r, RGBColor(200, 30, 40).filled()))
                        .with_context(drawing)?;
                }
            }
            if let Some(&first) = pts.first() {
                root.draw(&Circle::new(first, 5, BLACK.filled()))
                    .with_context(drawing)?;
            }
            if let Some(&last) = pts.last() {
                root.draw(&Circle::new(last, 5, WHITE.filled()))
                    .and_then(|_| root.draw(&Circle::new(last, 5, BLACK.stroke_width(2))))
                    .with_context(drawing)?;
            }
            root.draw(&Rectangle::new(
                [(left, top), (left + side, top + side)],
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
    fn a_repeated_cell_is_a_reading_and_a_move_is_not() {
        // 0 -> 1, read twice at 1, -> 5, read once at 5.
        let r = readings_per_cell(&[0, 1, 1, 1, 5, 5], 9);
        assert_eq!(r, vec![0, 2, 0, 0, 0, 1, 0, 0, 0]);
    }

    #[test]
    fn the_picture_has_a_panel_per_planner_in_rows_of_three() {
        let dir = std::env::temp_dir().join(format!("continuum-mvp-paths-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join("paths.png");
        let panel = |c: &str| MvpPathPanel {
            caption: c.into(),
            path: vec![0, 1, 1, 2, 5, 8],
        };
        let picture = MvpPathsPicture {
            grid: 3,
            terrain: vec![0, 0, 1, 1, 2, 2, 0, 1, 2],
            terrain_names: ["pavement".into(), "transition".into(), "wash".into()],
            title: "test".into(),
            panels: vec![panel("a"), panel("b"), panel("c"), panel("d")],
        };
        mvp_paths_png(&file, &picture).unwrap();
        let img = image::open(&file).unwrap().to_rgb8();
        let side = 3 * CELL_PX;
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
        // Cell 3 (x 0, y 1) of the first panel shows terrain 1; cell 1 holds a reading (red).
        let (left, top) = (MARGIN, 40 + CAPTION_H);
        let at = |x: i32, y: i32| img.get_pixel(x as u32, y as u32).0;
        let c3 = (left + 3, top + CELL_PX + 3);
        assert_eq!(at(c3.0, c3.1), [170, 165, 180]);
        let c1 = (
            left + CELL_PX + CELL_PX / 2,
            top + 2 * CELL_PX + CELL_PX / 2,
        );
        assert_eq!(at(c1.0, c1.1), [200, 30, 40]);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
