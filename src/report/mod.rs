//! Figures and tables for the experiment reports: box plots of per-trial scores, as in the
//! paper's Fig. 6, line plots of the planners' anytime curves, the mission map and the belief over time, and the
//! planners' paths in the Mars and MVP studies.

pub mod boxplot;
pub mod lines;
pub mod mission_map;
pub mod paths;

pub use boxplot::{box_plot_png, BoxGroup};
pub use lines::{log_x_lines_png, Panel, Series};
pub use mission_map::{
    mission_map_png, planners_png, timeline_gif, timeline_png, BeliefSnapshot, MissionPicture,
    PlannerRun, Track,
};
pub use paths::{paths_png, stays, PathPanel, PathsPicture, CLASS_COLOUR_NAMES};

use std::path::Path;

use anyhow::Context as _;
use plotters::coord::Shift;
use plotters::prelude::{BitMapBackend, DrawingArea, IntoDrawingArea};
use plotters::style::FontDesc;

/// Breaks `text` at spaces into lines no wider than `max_px` in `font` (a word wider than that
/// stands on a line of its own). The font must be registered ([`boxplot::ensure_font`]).
pub(crate) fn wrap_text(text: &str, font: &FontDesc<'_>, max_px: u32) -> Vec<String> {
    let width = |s: &str| font.box_size(s).map_or(u32::MAX, |(w, _)| w);
    let mut lines: Vec<String> = Vec::new();
    let mut line = String::new();
    for word in text.split_whitespace() {
        let candidate = if line.is_empty() {
            word.to_string()
        } else {
            format!("{line} {word}")
        };
        if line.is_empty() || width(&candidate) <= max_px {
            line = candidate;
        } else {
            lines.push(std::mem::replace(&mut line, word.to_string()));
        }
    }
    if !line.is_empty() {
        lines.push(line);
    }
    lines
}

/// Draws a picture of `size` pixels (width, height) with plotters' bitmap backend, then writes it
/// to `path` as PNG with the `image` crate (plotters' own PNG encoder would build a second,
/// older `image`). Nothing is written when drawing fails; errors name `path`.
pub(crate) fn draw_png(
    path: &Path,
    size: (u32, u32),
    draw: impl FnOnce(&DrawingArea<BitMapBackend<'_>, Shift>) -> anyhow::Result<()>,
) -> anyhow::Result<()> {
    let mut rgb = vec![255u8; size.0 as usize * size.1 as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, size).into_drawing_area();
        draw(&root)?;
        root.present()
            .with_context(|| format!("drawing {}", path.display()))?;
    }
    image::save_buffer_with_format(
        path,
        &rgb,
        size.0,
        size.1,
        image::ExtendedColorType::Rgb8,
        image::ImageFormat::Png,
    )
    .with_context(|| format!("writing PNG {}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrapped_text_keeps_every_word_in_order_and_each_line_fits() {
        boxplot::ensure_font().unwrap();
        let font = FontDesc::from((boxplot::FONT, 13.0));
        let text = "true terrain: pavement (sand), transition (grey), wash (blue); black: path \
                    from the start (black dot) to the goal (white dot); red: spectrometer readings";
        let whole = font.box_size(text).unwrap().0;
        let lines = wrap_text(text, &font, whole / 2);
        assert!(lines.len() >= 2, "{lines:?}");
        for line in &lines {
            assert!(font.box_size(line).unwrap().0 <= whole / 2, "{line}");
        }
        assert_eq!(
            lines.join(" "),
            text.split_whitespace().collect::<Vec<_>>().join(" ")
        );
        // Wide enough: one line. A word wider than the limit: a line of its own.
        assert_eq!(wrap_text(text, &font, whole + 1).len(), 1);
        assert_eq!(
            wrap_text("a verylongword b", &font, 1),
            ["a", "verylongword", "b"]
        );
        assert!(wrap_text("   ", &font, 100).is_empty());
    }

    #[test]
    fn a_failed_drawing_writes_nothing_and_an_unwritable_path_is_named() {
        let dir = std::env::temp_dir().join(format!("continuum-draw-png-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("failed.png");
        let err = draw_png(&path, (40, 30), |_| Err(anyhow::anyhow!("no data"))).unwrap_err();
        assert_eq!(err.to_string(), "no data");
        assert!(!path.exists(), "a picture whose drawing failed was written");

        let missing = dir.join("no-such-folder").join("plot.png");
        let err = draw_png(&missing, (40, 30), |_| Ok(())).unwrap_err();
        assert!(
            format!("{err:#}").contains(&missing.display().to_string()),
            "{err:#}"
        );

        let written = dir.join("white.png");
        draw_png(&written, (40, 30), |_| Ok(())).unwrap();
        let image = image::open(&written).unwrap().to_rgb8();
        assert_eq!(image.dimensions(), (40, 30));
        assert!(image.pixels().all(|p| p.0 == [255, 255, 255]));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
