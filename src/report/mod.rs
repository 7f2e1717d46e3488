//! Figures and tables for the experiment reports: box plots of per-trial scores, as in the
//! paper's Fig. 6, line plots of the planners' anytime curves, the mission map and the belief over time, and the
//! MVP planners' paths.

pub mod boxplot;
pub mod lines;
pub mod mission_map;
pub mod mvp_paths;

pub use boxplot::{box_plot_png, BoxGroup};
pub use lines::{log_x_lines_png, Panel, Series};
pub use mission_map::{
    mission_map_png, planners_png, timeline_gif, timeline_png, BeliefSnapshot, MissionPicture,
    PlannerRun, Track,
};
pub use mvp_paths::{mvp_paths_png, MvpPathPanel, MvpPathsPicture};

use std::path::Path;

use anyhow::Context as _;
use plotters::coord::Shift;
use plotters::prelude::{BitMapBackend, DrawingArea, IntoDrawingArea};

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
