//! Line plots with a logarithmic x axis, side by side: the planners' anytime curves (mean
//! information gain against milliseconds of planning per decision).

use std::path::Path;

use anyhow::{anyhow, Context};
use plotters::prelude::*;

use super::boxplot::{ensure_font, FONT, PALETTE};

/// One line of a panel: a name and its `(x, y)` points, x positive.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend text; the same name gets the same colour in every panel.
    pub name: String,
    /// Points in drawing order.
    pub points: Vec<(f64, f64)>,
}

/// One panel: a title and its series.
#[derive(Debug, Clone, PartialEq)]
pub struct Panel {
    /// Title above the panel.
    pub title: String,
    /// The lines.
    pub series: Vec<Series>,
}

/// Draws the panels side by side (x logarithmic) to a PNG of 600 x 450 pixels per panel.
///
/// # Errors
///
/// When a panel has no finite point with positive x, or drawing or writing fails; the error
/// names `path`.
pub fn log_x_lines_png(
    path: &Path,
    x_label: &str,
    y_label: &str,
    panels: &[Panel],
) -> anyhow::Result<()> {
    ensure_font()?;
    let mut names: Vec<&str> = Vec::new();
    for s in panels.iter().flat_map(|p| &p.series) {
        if !names.contains(&s.name.as_str()) {
            names.push(&s.name);
        }
    }
    let width = 600 * panels.len().max(1) as u32;
    super::draw_png(path, (width, 450), |root| {
        root.fill(&WHITE)
            .with_context(|| format!("drawing {}", path.display()))?;
        let areas = root.split_evenly((1, panels.len().max(1)));
        for (panel, area) in panels.iter().zip(&areas) {
            let finite = |&(x, y): &(f64, f64)| x.is_finite() && x > 0.0 && y.is_finite();
            let points: Vec<(f64, f64)> = panel
                .series
                .iter()
                .flat_map(|s| s.points.iter().copied().filter(finite))
                .collect();
            if points.is_empty() {
                return Err(anyhow!(
                    "line plot {}: panel `{}` has no point to draw",
                    path.display(),
                    panel.title
                ));
            }
            let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
            for &(x, y) in &points {
                x0 = x0.min(x);
                x1 = x1.max(x);
                y0 = y0.min(y);
                y1 = y1.max(y);
            }
            let pad = ((y1 - y0) * 0.1).max(1e-6);
            let mut chart = ChartBuilder::on(area)
                .caption(&panel.title, (FONT, 20))
                .margin(12)
                .x_label_area_size(40)
                .y_label_area_size(55)
                .build_cartesian_2d((x0 / 1.5..x1 * 1.5).log_scale(), (y0 - pad)..(y1 + pad))
                .with_context(|| format!("drawing {}", path.display()))?;
            chart
                .configure_mesh()
                .x_desc(x_label)
                .y_desc(y_label)
                .label_style((FONT, 13))
                .draw()
                .with_context(|| format!("drawing {}", path.display()))?;
            for s in &panel.series {
                let i = names.iter().position(|n| *n == s.name).unwrap_or(0);
                let colour = PALETTE[i % PALETTE.len()];
                let pts: Vec<(f64, f64)> = s.points.iter().copied().filter(finite).collect();
                chart
                    .draw_series(LineSeries::new(pts.clone(), colour.stroke_width(2)))
                    .with_context(|| format!("drawing {}", path.display()))?
                    .label(s.name.as_str())
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
                    });
                chart
                    .draw_series(pts.into_iter().map(|p| Circle::new(p, 4, colour.filled())))
                    .with_context(|| format!("drawing {}", path.display()))?;
            }
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::LowerRight)
                .background_style(WHITE.mix(0.8))
                .border_style(BLACK)
                .label_font((FONT, 14))
                .draw()
                .with_context(|| format!("drawing {}", path.display()))?;
        }
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn draws_two_panels_and_refuses_an_empty_one() {
        let dir = std::env::temp_dir().join(format!("continuum-lines-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("a.png");
        let panel = |title: &str, pts: Vec<(f64, f64)>| Panel {
            title: title.into(),
            series: vec![Series {
                name: "imcts".into(),
                points: pts,
            }],
        };
        log_x_lines_png(
            &path,
            "ms",
            "nats",
            &[
                panel("Mars", vec![(1.0, 10.0), (10.0, 20.0)]),
                panel("MVP", vec![(3.0, 5.0)]),
            ],
        )
        .unwrap();
        let img = image::open(&path).unwrap();
        assert_eq!((img.width(), img.height()), (1200, 450));
        let err =
            log_x_lines_png(&path, "ms", "nats", &[panel("empty", vec![(0.0, 1.0)])]).unwrap_err();
        assert!(err.to_string().contains("empty"), "{err}");
        std::fs::remove_dir_all(&dir).ok();
    }
}
