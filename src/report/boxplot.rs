//! Grouped box-and-whisker plots of per-trial scores, like the paper's Fig. 6: one group per
//! sensing budget on the x axis, one coloured box per policy inside each group.
//!
//! Boxes follow Tukey's convention (as matplotlib draws them): the box spans the lower to the
//! upper quartile (linear interpolation), the line inside is the median, each whisker reaches the
//! most extreme value within 1.5 IQR of its quartile, and values beyond are drawn as circles.
//! plotters' own `Boxplot` element draws its whiskers at the 1.5 IQR fences themselves, which
//! can reach past every observation, so only its `Quartiles` are used here.

use std::path::Path;
use std::sync::OnceLock;

use anyhow::{anyhow, Context};
use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint};
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::register_font;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// Size of the PNG, in pixels.
const SIZE_PX: (u32, u32) = (1000, 600);
/// Family name under which the embedded font is registered; plotters' `FontFamily::SansSerif`.
pub(crate) const FONT: &str = "sans-serif";
/// DejaVu Sans, shipped with its licence in `assets/fonts/LICENSE-DejaVu.txt`, so plots look the
/// same on every machine and need no system fonts.
const DEJAVU_SANS: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");

/// Tableau 10: distinct and colour-blind friendly; series beyond ten reuse colours in order.
pub(crate) const PALETTE: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

/// Fraction of a group's unit width taken by its boxes; the rest separates groups.
const GROUP_SPAN: f64 = 0.8;
/// Fraction of a series slot taken by its box; the rest separates boxes within a group.
const BOX_FILL: f64 = 0.7;

/// One group of boxes on the x axis (e.g. one sensing budget), with one box per series (policy).
#[derive(Debug, Clone, PartialEq)]
pub struct BoxGroup {
    /// Label under the group on the x axis, e.g. "50".
    pub label: String,
    /// (series name, values) pairs; the same name in several groups gets the same colour.
    pub series: Vec<(String, Vec<f64>)>,
}

/// Draws grouped box plots (quartiles, median, whiskers at 1.5 IQR) to a PNG file.
///
/// Non-finite values are ignored, and series or groups left without values are skipped. The
/// image is 1000 x 600 pixels; the legend sits to the right of the plot so it never covers a box.
///
/// # Errors
///
/// When no group has any finite value, or drawing or writing the file fails; the error names
/// `path`.
pub fn box_plot_png(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    groups: &[BoxGroup],
) -> anyhow::Result<()> {
    let layout = Layout::of(groups).ok_or_else(|| {
        anyhow!(
            "box plot {}: no finite values in any group or series",
            path.display()
        )
    })?;
    super::draw_png(path, SIZE_PX, |root| {
        draw(root, title, x_label, y_label, &layout)
            .with_context(|| format!("drawing box plot {}", path.display()))
    })
}

/// Registers the embedded font with plotters, once per process.
pub(crate) fn ensure_font() -> anyhow::Result<()> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let registered =
        *REGISTERED.get_or_init(|| register_font(FONT, FontStyle::Normal, DEJAVU_SANS).is_ok());
    if registered {
        Ok(())
    } else {
        Err(anyhow!("the embedded DejaVu Sans font could not be parsed"))
    }
}

/// The numbers behind one Tukey box.
#[derive(Debug, Clone, PartialEq)]
struct TukeyBox {
    /// Smallest value at or above `q1 - 1.5 IQR`.
    whisker_low: f64,
    q1: f64,
    median: f64,
    q3: f64,
    /// Largest value at or below `q3 + 1.5 IQR`.
    whisker_high: f64,
    /// Values beyond the whiskers, ascending.
    outliers: Vec<f64>,
}

impl TukeyBox {
    /// The box of the finite values in `values`, or `None` when there are none.
    fn of(values: &[f64]) -> Option<Self> {
        let mut sorted: Vec<f64> = values.iter().copied().filter(|v| v.is_finite()).collect();
        if sorted.is_empty() {
            return None;
        }
        sorted.sort_by(f64::total_cmp);
        // Quartiles stores f32; its linear interpolation matches numpy's and matplotlib's
        // default, and f32 is far finer than a pixel.
        let [_, q1, median, q3, _] = Quartiles::new(&sorted).values().map(f64::from);
        let reach = 1.5 * (q3 - q1);
        let (low_fence, high_fence) = (q1 - reach, q3 + reach);
        let inside = || {
            sorted
                .iter()
                .copied()
                .filter(|v| (low_fence..=high_fence).contains(v))
        };
        let whisker_low = inside().next().unwrap_or(q1).min(q1);
        let whisker_high = inside().next_back().unwrap_or(q3).max(q3);
        let outliers = sorted
            .iter()
            .copied()
            .filter(|v| !(low_fence..=high_fence).contains(v))
            .collect();
        Some(Self {
            whisker_low,
            q1,
            median,
            q3,
            whisker_high,
            outliers,
        })
    }

    /// Lowest and highest point drawn for this box.
    fn extent(&self) -> (f64, f64) {
        let low = self
            .outliers
            .first()
            .map_or(self.whisker_low, |o| o.min(self.whisker_low));
        let high = self
            .outliers
            .last()
            .map_or(self.whisker_high, |o| o.max(self.whisker_high));
        (low, high)
    }
}

/// The groups with data, their boxes in series slots, and the axis ranges.
#[derive(Debug)]
struct Layout {
    /// Names of the series with any data, in order of first appearance; index = slot = colour.
    series: Vec<String>,
    /// (label, boxes as (series index, box)) for each group with any data.
    groups: Vec<(String, Vec<(usize, TukeyBox)>)>,
    /// y axis range, the data range padded by 5% each side.
    y_range: (f64, f64),
}

impl Layout {
    /// Lays out `groups`, or `None` when no group has a finite value.
    fn of(groups: &[BoxGroup]) -> Option<Self> {
        let mut series: Vec<String> = Vec::new();
        let mut placed = Vec::new();
        for group in groups {
            // Values of a series named twice in one group are pooled into one box.
            let mut by_slot: Vec<(usize, Vec<f64>)> = Vec::new();
            for (name, values) in &group.series {
                if !values.iter().any(|v| v.is_finite()) {
                    continue;
                }
                let slot = match series.iter().position(|s| s == name) {
                    Some(slot) => slot,
                    None => {
                        series.push(name.clone());
                        series.len() - 1
                    }
                };
                match by_slot.iter_mut().find(|(s, _)| *s == slot) {
                    Some((_, pooled)) => pooled.extend_from_slice(values),
                    None => by_slot.push((slot, values.clone())),
                }
            }
            let boxes: Vec<(usize, TukeyBox)> = by_slot
                .iter()
                .filter_map(|(slot, values)| TukeyBox::of(values).map(|b| (*slot, b)))
                .collect();
            if !boxes.is_empty() {
                placed.push((group.label.clone(), boxes));
            }
        }
        let (low, high) = placed
            .iter()
            .flat_map(|(_, boxes)| boxes.iter().map(|(_, b)| b.extent()))
            .reduce(|(l0, h0), (l1, h1)| (l0.min(l1), h0.max(h1)))?;
        let span = high - low;
        let pad = if span > 0.0 {
            0.05 * span
        } else if low != 0.0 {
            0.05 * low.abs()
        } else {
            1.0
        };
        Some(Self {
            series,
            groups: placed,
            y_range: (low - pad, high + pad),
        })
    }

    /// x coordinate of the centre of `slot` in group `group` (groups sit at 0, 1, 2, ...).
    fn slot_centre(&self, group: usize, slot: usize) -> f64 {
        let slot_width = GROUP_SPAN / self.series.len() as f64;
        group as f64 - GROUP_SPAN / 2.0 + (slot as f64 + 0.5) * slot_width
    }

    /// Half the width of one box, in x units.
    fn box_half_width(&self) -> f64 {
        0.5 * BOX_FILL * GROUP_SPAN / self.series.len() as f64
    }
}

/// The x axis: continuous, so boxes sit between group centres, with one tick per group centre
/// (0, 1, 2, ...). plotters' key-point combinators drop the f64 label formatting the mesh needs.
struct GroupAxis {
    inner: RangedCoordf64,
    n_groups: usize,
}

impl Ranged for GroupAxis {
    type FormatOption = DefaultFormatting;
    type ValueType = f64;

    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        self.inner.map(value, limit)
    }

    fn key_points<Hint: KeyPointHint>(&self, _hint: Hint) -> Vec<f64> {
        (0..self.n_groups).map(|g| g as f64).collect()
    }

    fn range(&self) -> std::ops::Range<f64> {
        self.inner.range()
    }
}

/// Colour of series `slot`.
fn colour(slot: usize) -> RGBColor {
    PALETTE[slot % PALETTE.len()]
}

/// Draws the plot of `layout` on `root`, whatever the backend.
fn draw<DB>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    x_label: &str,
    y_label: &str,
    layout: &Layout,
) -> anyhow::Result<()>
where
    DB: DrawingBackend,
    DB::ErrorType: 'static,
{
    ensure_font()?;
    root.fill(&WHITE)?;
    // The margin keeps the title clear of the image's top edge.
    let titled = root.margin(12, 0, 0, 0).titled(title, (FONT, 26))?;

    let legend_font =
        TextStyle::from((FONT, 18).into_font()).pos(Pos::new(HPos::Left, VPos::Center));
    let mut widest_name = 0;
    for name in &layout.series {
        widest_name = widest_name.max(titled.estimate_text_size(name, &legend_font)?.0);
    }
    let (width, _) = titled.dim_in_pixel();
    // Swatch, gap, name and margins; at most a third of the image for very long names.
    let legend_width = (widest_name + 64).clamp(110, width / 3);
    let (plot_area, legend_area) = titled.split_horizontally(width - legend_width);

    let n_groups = layout.groups.len();
    let (y_low, y_high) = layout.y_range;
    let mut chart = ChartBuilder::on(&plot_area)
        .margin(10)
        .x_label_area_size(60)
        .y_label_area_size(80)
        .build_cartesian_2d(
            GroupAxis {
                inner: (-0.5..n_groups as f64 - 0.5).into(),
                n_groups,
            },
            y_low..y_high,
        )?;
    let group_label = |x: &f64| {
        let g = x.round();
        if (x - g).abs() < 1e-9 && g >= 0.0 {
            layout
                .groups
                .get(g as usize)
                .map(|(label, _)| label.clone())
                .unwrap_or_default()
        } else {
            String::new()
        }
    };
    chart
        .configure_mesh()
        .disable_x_mesh()
        .light_line_style(TRANSPARENT)
        .x_desc(x_label)
        .y_desc(y_label)
        .x_label_formatter(&group_label)
        .label_style((FONT, 18))
        .axis_desc_style((FONT, 20))
        .draw()?;

    let half = layout.box_half_width();
    for (g, (_, boxes)) in layout.groups.iter().enumerate() {
        for (slot, b) in boxes {
            let c = colour(*slot);
            let x = layout.slot_centre(g, *slot);
            let (left, right) = (x - half, x + half);
            let cap = half / 2.0;
            let line = c.stroke_width(2);
            let area = chart.plotting_area();
            area.draw(&Rectangle::new(
                [(left, b.q1), (right, b.q3)],
                c.mix(0.3).filled(),
            ))?;
            area.draw(&Rectangle::new([(left, b.q1), (right, b.q3)], line))?;
            area.draw(&PathElement::new(
                vec![(x, b.q3), (x, b.whisker_high)],
                line,
            ))?;
            area.draw(&PathElement::new(vec![(x, b.q1), (x, b.whisker_low)], line))?;
            for end in [b.whisker_low, b.whisker_high] {
                area.draw(&PathElement::new(
                    vec![(x - cap, end), (x + cap, end)],
                    line,
                ))?;
            }
            area.draw(&PathElement::new(
                vec![(left, b.median), (right, b.median)],
                BLACK.stroke_width(3),
            ))?;
            for &o in &b.outliers {
                area.draw(&Circle::new((x, o), 4, c.stroke_width(2)))?;
            }
        }
    }

    // Legend entries line up with the top of the plotting area.
    let row_height = 28;
    for (slot, name) in layout.series.iter().enumerate() {
        let top = 16 + row_height * slot as i32;
        legend_area.draw(&Rectangle::new(
            [(8, top), (30, top + 18)],
            colour(slot).mix(0.3).filled(),
        ))?;
        legend_area.draw(&Rectangle::new(
            [(8, top), (30, top + 18)],
            colour(slot).stroke_width(2),
        ))?;
        legend_area.draw(&Text::new(
            name.as_str(),
            (38, top + 9),
            legend_font.clone(),
        ))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A fresh directory under the system temp dir for one test.
    fn temp_dir(test: &str) -> std::path::PathBuf {
        let dir =
            std::env::temp_dir().join(format!("continuum-boxplot-{test}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    /// Width and height from a PNG's IHDR chunk, after checking the signature.
    fn png_size(bytes: &[u8]) -> (u32, u32) {
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "PNG signature");
        assert_eq!(&bytes[12..16], b"IHDR", "first chunk is IHDR");
        let be =
            |i: usize| u32::from_be_bytes([bytes[i], bytes[i + 1], bytes[i + 2], bytes[i + 3]]);
        (be(16), be(20))
    }

    /// Renders into an RGB buffer so tests can look at pixels.
    fn render_rgb(groups: &[BoxGroup]) -> Vec<u8> {
        let (w, h) = SIZE_PX;
        let mut buffer = vec![0u8; (w * h * 3) as usize];
        {
            let root = BitMapBackend::with_buffer(&mut buffer, SIZE_PX).into_drawing_area();
            let layout = Layout::of(groups).unwrap();
            draw(&root, "title", "budget", "score", &layout).unwrap();
            root.present().unwrap();
        }
        buffer
    }

    fn count_colour(rgb: &[u8], c: RGBColor) -> usize {
        rgb.chunks_exact(3)
            .filter(|p| p[0] == c.0 && p[1] == c.1 && p[2] == c.2)
            .count()
    }

    /// Three budgets x four policies, deterministic and spread out, with an outlier.
    fn sample_groups() -> Vec<BoxGroup> {
        let budgets = [50.0, 75.0, 100.0];
        let policies = [("R", 0.4), ("F", 0.55), ("G", 0.7), ("M", 0.9)];
        budgets
            .iter()
            .map(|&budget| BoxGroup {
                label: format!("{budget}"),
                series: policies
                    .iter()
                    .map(|&(name, skill)| {
                        let values = (0..30)
                            .map(|i| {
                                let jitter = ((i * 37) % 17) as f64 / 17.0 - 0.5;
                                budget * skill * (1.0 + 0.3 * jitter)
                            })
                            .chain(std::iter::once(budget * skill * 1.8))
                            .collect();
                        (name.to_string(), values)
                    })
                    .collect(),
            })
            .collect()
    }

    #[test]
    fn tukey_box_matches_numpy_percentiles_and_1_5_iqr_whiskers() {
        // numpy: np.percentile(range(1,10) + [100], [25, 50, 75]) == [3.25, 5.5, 7.75];
        // IQR 4.5, fences -3.5 and 14.5, so the whiskers end at 1 and 9 and 100 is an outlier.
        let mut values: Vec<f64> = (1..=9).map(f64::from).collect();
        values.push(100.0);
        values.push(f64::NAN);
        let b = TukeyBox::of(&values).unwrap();
        assert_eq!(
            b,
            TukeyBox {
                whisker_low: 1.0,
                q1: 3.25,
                median: 5.5,
                q3: 7.75,
                whisker_high: 9.0,
                outliers: vec![100.0],
            }
        );
        assert_eq!(b.extent(), (1.0, 100.0));
        assert_eq!(TukeyBox::of(&[f64::NAN, f64::INFINITY]), None);
    }

    #[test]
    fn layout_skips_empty_series_and_groups_and_pads_y_range() {
        let groups = vec![
            BoxGroup {
                label: "empty".into(),
                series: vec![("R".into(), vec![]), ("F".into(), vec![f64::NAN])],
            },
            BoxGroup {
                label: "50".into(),
                series: vec![("G".into(), vec![0.0, 10.0]), ("R".into(), vec![])],
            },
            BoxGroup {
                label: "75".into(),
                series: vec![("M".into(), vec![2.0]), ("G".into(), vec![5.0])],
            },
            BoxGroup {
                label: "no series".into(),
                series: vec![],
            },
        ];
        let layout = Layout::of(&groups).unwrap();
        assert_eq!(layout.series, vec!["G".to_string(), "M".to_string()]);
        let labels: Vec<&str> = layout.groups.iter().map(|(l, _)| l.as_str()).collect();
        assert_eq!(labels, vec!["50", "75"]);
        let slots: Vec<usize> = layout.groups[1].1.iter().map(|(s, _)| *s).collect();
        assert_eq!(slots, vec![1, 0]);
        assert_eq!(layout.y_range, (-0.5, 10.5));
        // Two series: slots centred at -0.2 and +0.2 around each group.
        assert!((layout.slot_centre(1, 0) - 0.8).abs() < 1e-12);
        assert!((layout.slot_centre(1, 1) - 1.2).abs() < 1e-12);
    }

    #[test]
    fn layout_of_a_single_value_has_a_non_empty_y_range() {
        let one = |v: f64| {
            vec![BoxGroup {
                label: "x".into(),
                series: vec![("R".into(), vec![v])],
            }]
        };
        assert_eq!(Layout::of(&one(0.0)).unwrap().y_range, (-1.0, 1.0));
        assert_eq!(Layout::of(&one(-4.0)).unwrap().y_range, (-4.2, -3.8));
    }

    #[test]
    fn box_plot_png_writes_a_png_of_the_requested_size() {
        let dir = temp_dir("size");
        let path = dir.join("fig6.png");
        box_plot_png(
            &path,
            "Information gain",
            "sensing budget",
            "information gain (bits)",
            &sample_groups(),
        )
        .unwrap();
        let bytes = std::fs::read(&path).unwrap();
        assert_eq!(png_size(&bytes), SIZE_PX);

        // A blank white image of the same size is about 10 kB, the sample plot about 39 kB; the
        // pixel-level check of what is drawn is `each_series_is_drawn_in_its_own_colour`.
        let blank_path = dir.join("blank.png");
        crate::report::draw_png(&blank_path, SIZE_PX, |root| Ok(root.fill(&WHITE)?)).unwrap();
        let blank = std::fs::metadata(&blank_path).unwrap().len();
        assert!(
            bytes.len() as u64 > 2 * blank,
            "plot {} bytes vs blank {} bytes",
            bytes.len(),
            blank
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn each_series_is_drawn_in_its_own_colour() {
        let rgb = render_rgb(&sample_groups());
        for slot in 0..4 {
            let pixels = count_colour(&rgb, colour(slot));
            // Three boxes of at least ~20 px outline each side, plus whiskers and legend swatch.
            assert!(pixels > 300, "series {slot}: {pixels} pixels of its colour");
        }
        // A fifth palette colour is not used by four series.
        assert_eq!(count_colour(&rgb, colour(4)), 0);
        // Mostly background: the plot is not a solid fill.
        let white = count_colour(&rgb, WHITE);
        assert!(white > rgb.len() / 3 / 2, "{white} white pixels");
    }

    #[test]
    fn series_without_data_gets_no_colour_and_no_legend_entry() {
        let groups = vec![BoxGroup {
            label: "50".into(),
            series: vec![("R".into(), vec![]), ("F".into(), vec![1.0, 2.0, 3.0, 4.0])],
        }];
        let rgb = render_rgb(&groups);
        // F takes the first colour because R, with no values, is skipped entirely.
        assert!(count_colour(&rgb, colour(0)) > 300);
        assert_eq!(count_colour(&rgb, colour(1)), 0);
    }

    #[test]
    fn all_empty_input_is_an_error_naming_the_path() {
        let dir = temp_dir("empty");
        let path = dir.join("nothing.png");
        let groups = [
            BoxGroup {
                label: "50".into(),
                series: vec![("R".into(), vec![]), ("F".into(), vec![f64::NAN])],
            },
            BoxGroup {
                label: "75".into(),
                series: vec![],
            },
        ];
        for input in [&groups[..], &groups[..0]] {
            let err = box_plot_png(&path, "t", "x", "y", input).unwrap_err();
            let message = format!("{err:#}");
            assert!(message.contains("no finite values"), "{message}");
            assert!(message.contains("nothing.png"), "{message}");
        }
        assert!(!path.exists());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn unwritable_path_is_an_error_naming_the_path() {
        let path = std::env::temp_dir()
            .join(format!("continuum-boxplot-missing-{}", std::process::id()))
            .join("no-such-dir")
            .join("fig.png");
        let err = box_plot_png(&path, "t", "x", "y", &sample_groups()).unwrap_err();
        let message = format!("{err:#}");
        assert!(message.contains("fig.png"), "{message}");
    }

    /// Renders the sample figure to /tmp/boxplot_sample.png for a human to look at:
    /// `cargo test -p continuum report -- --ignored`.
    #[test]
    #[ignore = "writes a sample figure to /tmp for visual inspection"]
    fn render_sample_for_inspection() {
        box_plot_png(
            Path::new("/tmp/boxplot_sample.png"),
            "Information gain by sensing budget",
            "sensing budget",
            "information gain (bits)",
            &sample_groups(),
        )
        .unwrap();
    }
}
