//! The picture of a closed-loop mission, like the paper's example-path figure: the lab's true
//! location types and the final belief (most likely type, paler where less confident), obstacles
//! in red, the path, and every sensor footprint coloured by sensor (blue camera, yellow UV, green
//! where both were used from the same pose).

use std::path::Path;

use anyhow::Context as _;
use plotters::prelude::*;

use super::boxplot::{ensure_font, FONT};

/// Everything the mission picture shows, in world metres.
#[derive(Debug, Clone, PartialEq)]
pub struct MissionPicture {
    /// Arena size (x, y), metres.
    pub arena_m: (f64, f64),
    /// Location cell size, metres; cells are laid from the origin.
    pub cell_m: f64,
    /// Cells along x.
    pub grid_width: usize,
    /// True location type index per cell (row-major from y = 0), if known.
    pub truth: Vec<Option<usize>>,
    /// Final belief over the location types per cell.
    pub belief: Vec<[f64; 3]>,
    /// Names of the location types.
    pub type_names: [String; 3],
    /// Occupied cells of the a-priori map as squares (x, y, side), metres.
    pub obstacles: Vec<(f64, f64, f64)>,
    /// The poses of the path, in order.
    pub path: Vec<(f64, f64)>,
    /// Sensor footprints: the four corners and whether the UV lamp was used.
    pub footprints: Vec<([(f64, f64); 4], bool)>,
    /// Registered rocks, world metres.
    pub rocks: Vec<(f64, f64)>,
    /// A title line.
    pub title: String,
}

const TYPE_COLOURS: [RGBColor; 3] = [
    RGBColor(226, 200, 142),
    RGBColor(140, 130, 150),
    RGBColor(120, 170, 200),
];
const PX_PER_M: f64 = 60.0;
const MARGIN: i32 = 40;
const LEGEND_H: i32 = 40;

fn blend(c: RGBColor, confidence: f64) -> RGBColor {
    let k = confidence.clamp(0.0, 1.0);
    let mix = |v: u8| (255.0 - (255.0 - f64::from(v)) * k).round() as u8;
    RGBColor(mix(c.0), mix(c.1), mix(c.2))
}

/// Writes the mission picture to a PNG file.
pub fn mission_map_png(path: &Path, picture: &MissionPicture) -> anyhow::Result<()> {
    ensure_font()?;
    let panel_w = (picture.arena_m.0 * PX_PER_M).round() as i32;
    let panel_h = (picture.arena_m.1 * PX_PER_M).round() as i32;
    let width = (panel_w + 2 * MARGIN) as u32;
    let height = (2 * panel_h + 3 * MARGIN + LEGEND_H + 30) as u32;
    let root = BitMapBackend::new(path, (width, height)).into_drawing_area();
    root.fill(&WHITE)
        .with_context(|| format!("drawing {}", path.display()))?;
    let title = (FONT, 18).into_font();
    root.draw_text(&picture.title, &title.color(&BLACK), (MARGIN, 8))
        .with_context(|| format!("drawing {}", path.display()))?;
    let label = (FONT, 15).into_font();
    let panels = [
        (MARGIN + 30, "ground truth: location types"),
        (
            2 * MARGIN + 30 + panel_h,
            "final belief: most likely type, paler = less confident",
        ),
    ];
    for (panel, (top, caption)) in panels.iter().enumerate() {
        let to_px = |x: f64, y: f64| {
            (
                MARGIN + (x * PX_PER_M).round() as i32,
                top + panel_h - (y * PX_PER_M).round() as i32,
            )
        };
        root.draw_text(caption, &label.color(&BLACK), (MARGIN, top - 20))
            .with_context(|| format!("drawing {}", path.display()))?;
        let rows = picture.belief.len() / picture.grid_width.max(1);
        for row in 0..rows {
            for col in 0..picture.grid_width {
                let i = row * picture.grid_width + col;
                let colour = if panel == 0 {
                    match picture.truth.get(i).copied().flatten() {
                        Some(t) => TYPE_COLOURS[t % 3],
                        None => RGBColor(235, 235, 235),
                    }
                } else {
                    let p = picture.belief[i];
                    let (best, pb) =
                        p.iter().enumerate().fold(
                            (0, 0.0),
                            |acc, (k, &v)| if v > acc.1 { (k, v) } else { acc },
                        );
                    blend(
                        TYPE_COLOURS[best],
                        (pb - 1.0 / 3.0) / (2.0 / 3.0) * 0.85 + 0.15,
                    )
                };
                let (x0, y0) = (col as f64 * picture.cell_m, row as f64 * picture.cell_m);
                let x1 = (x0 + picture.cell_m).min(picture.arena_m.0);
                let y1 = (y0 + picture.cell_m).min(picture.arena_m.1);
                root.draw(&Rectangle::new(
                    [to_px(x0, y1), to_px(x1, y0)],
                    colour.filled(),
                ))
                .with_context(|| format!("drawing {}", path.display()))?;
            }
        }
        for &(x, y, s) in &picture.obstacles {
            root.draw(&Rectangle::new(
                [to_px(x, y + s), to_px(x + s, y)],
                RED.filled(),
            ))
            .with_context(|| format!("drawing {}", path.display()))?;
        }
        // Footprints: green where a camera and a UV footprint coincide.
        for (k, (corners, uv)) in picture.footprints.iter().enumerate() {
            let both = picture.footprints.iter().enumerate().any(|(j, (c, u))| {
                j != k && u != uv && (c[0].0 - corners[0].0).hypot(c[0].1 - corners[0].1) < 1e-3
            });
            let colour = if both {
                RGBColor(40, 170, 60)
            } else if *uv {
                RGBColor(245, 200, 0)
            } else {
                RGBColor(30, 90, 220)
            };
            let mut pts: Vec<(i32, i32)> = corners.iter().map(|&(x, y)| to_px(x, y)).collect();
            pts.push(pts[0]);
            root.draw(&PathElement::new(pts, colour.stroke_width(2)))
                .with_context(|| format!("drawing {}", path.display()))?;
        }
        for &(x, y) in &picture.rocks {
            root.draw(&Circle::new(to_px(x, y), 3, RGBColor(230, 0, 200).filled()))
                .with_context(|| format!("drawing {}", path.display()))?;
        }
        let pts: Vec<(i32, i32)> = picture.path.iter().map(|&(x, y)| to_px(x, y)).collect();
        root.draw(&PathElement::new(pts.clone(), BLACK.stroke_width(2)))
            .with_context(|| format!("drawing {}", path.display()))?;
        if let Some(&first) = pts.first() {
            root.draw(&Circle::new(first, 5, BLACK.filled()))
                .with_context(|| format!("drawing {}", path.display()))?;
        }
        if let Some(&last) = pts.last() {
            root.draw(&Circle::new(last, 5, WHITE.filled()))
                .and_then(|_| root.draw(&Circle::new(last, 5, BLACK.stroke_width(2))))
                .with_context(|| format!("drawing {}", path.display()))?;
        }
        root.draw(&Rectangle::new(
            [to_px(0.0, picture.arena_m.1), to_px(picture.arena_m.0, 0.0)],
            BLACK.stroke_width(1),
        ))
        .with_context(|| format!("drawing {}", path.display()))?;
    }
    // Legend.
    let y = 2 * panel_h + 3 * MARGIN + 30;
    let mut x = MARGIN;
    let items: Vec<(RGBColor, String)> = TYPE_COLOURS
        .iter()
        .zip(&picture.type_names)
        .map(|(colour, name)| (*colour, name.clone()))
        .chain([
            (RED, "obstacle".to_string()),
            (RGBColor(30, 90, 220), "camera".to_string()),
            (RGBColor(245, 200, 0), "UV".to_string()),
            (RGBColor(40, 170, 60), "both".to_string()),
            (RGBColor(230, 0, 200), "registered rock".to_string()),
            (BLACK, "path (start filled)".to_string()),
        ])
        .collect();
    for (colour, name) in items {
        root.draw(&Rectangle::new([(x, y), (x + 16, y + 16)], colour.filled()))
            .with_context(|| format!("drawing {}", path.display()))?;
        root.draw_text(&name, &label.color(&BLACK), (x + 22, y))
            .with_context(|| format!("drawing {}", path.display()))?;
        x += 30 + 9 * name.len() as i32;
    }
    root.present()
        .with_context(|| format!("writing {}", path.display()))?;
    Ok(())
}
