//! The picture of a closed-loop mission, like the paper's example-path figure: the lab's true
//! location types and the final belief (most likely type, paler where less confident), obstacles
//! in red, the path, and every sensor footprint coloured by sensor (blue camera, yellow UV, green
//! where both were used from the same pose). [`timeline_png`] draws the belief at three moments
//! of the mission the same way.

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
    /// The mission's path, footprints and registered rocks.
    pub track: Track,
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

/// What one panel of a mission picture shows.
#[derive(Debug, Clone, Copy)]
enum Cells<'a> {
    /// The true location types.
    Truth,
    /// A belief: the most likely type, paler where less confident.
    Belief(&'a [[f64; 3]]),
}

/// One panel: its caption, its cells, and how many of the mission's actions it draws (path,
/// footprints) and whether it marks the registered rocks.
#[derive(Debug, Clone)]
struct Panel<'a> {
    caption: String,
    cells: Cells<'a>,
    actions: usize,
    rocks: bool,
    /// The path, footprints and rocks the panel draws (the first `actions` of them).
    track: &'a Track,
}

/// One mission's track: the poses of its path in order, its sensor footprints (the four
/// corners and whether the UV lamp was used) and the rocks it registered, world metres.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Track {
    /// The poses of the path, the start first.
    pub path: Vec<(f64, f64)>,
    /// Sensor footprints, one per action.
    pub footprints: Vec<([(f64, f64); 4], bool)>,
    /// Registered rocks.
    pub rocks: Vec<(f64, f64)>,
}

/// One planner's run of a trial, for [`planners_png`]: a caption, its final belief and its
/// track.
#[derive(Debug, Clone, PartialEq)]
pub struct PlannerRun {
    /// The panel's caption.
    pub caption: String,
    /// The final belief over the location types per cell.
    pub belief: Vec<[f64; 3]>,
    /// Where it went and what it looked at.
    pub track: Track,
}

/// Writes one trial as several planners ran it: the true types, then each planner's final belief
/// with its own path, footprints and registered rocks. `picture` gives the lab (arena, cells,
/// truth, obstacles, names, title); its own track is not drawn.
pub fn planners_png(
    path: &Path,
    picture: &MissionPicture,
    runs: &[PlannerRun],
) -> anyhow::Result<()> {
    let none = Track::default();
    let mut panels = vec![Panel {
        caption: "ground truth: location types".into(),
        cells: Cells::Truth,
        actions: 0,
        rocks: false,
        track: &none,
    }];
    for run in runs {
        panels.push(Panel {
            caption: run.caption.clone(),
            cells: Cells::Belief(&run.belief),
            actions: run.track.footprints.len(),
            rocks: true,
            track: &run.track,
        });
    }
    draw(path, picture, &panels)
}

/// A belief part-way through a mission, for [`timeline_png`].
#[derive(Debug, Clone, PartialEq)]
pub struct BeliefSnapshot {
    /// Actions taken when it was kept.
    pub actions: usize,
    /// The belief over the location types per cell.
    pub belief: Vec<[f64; 3]>,
    /// Information gained so far, nats.
    pub info_gain: f64,
    /// Recognition score so far.
    pub recognition: f64,
}

/// Writes the mission picture to a PNG file: the true types and the final belief.
pub fn mission_map_png(path: &Path, picture: &MissionPicture) -> anyhow::Result<()> {
    let actions = picture.track.footprints.len();
    draw(
        path,
        picture,
        &[
            Panel {
                caption: "ground truth: location types".into(),
                cells: Cells::Truth,
                actions,
                rocks: true,
                track: &picture.track,
            },
            Panel {
                caption: "final belief: most likely type, paler = less confident".into(),
                cells: Cells::Belief(&picture.belief),
                actions,
                rocks: true,
                track: &picture.track,
            },
        ],
    )
}

/// Writes the belief over time to a PNG file: the true types, then the belief after the first
/// action, after the middle one and at the end, each with the path and footprints up to it.
/// `snapshots` holds the belief after every action, in order.
pub fn timeline_png(
    path: &Path,
    picture: &MissionPicture,
    snapshots: &[BeliefSnapshot],
) -> anyhow::Result<()> {
    let mut panels = vec![Panel {
        caption: "ground truth: location types".into(),
        cells: Cells::Truth,
        actions: picture.track.footprints.len(),
        rocks: false,
        track: &picture.track,
    }];
    let n = snapshots.len();
    let mut picks: Vec<usize> = [0, n.saturating_sub(1) / 2, n.saturating_sub(1)]
        .into_iter()
        .filter(|_| n > 0)
        .collect();
    picks.dedup();
    for &k in &picks {
        let s = &snapshots[k];
        let total = picture.track.footprints.len();
        let when = if k + 1 == n {
            format!("at the end, after {} actions", s.actions)
        } else {
            format!("after {} of {total} actions", s.actions)
        };
        panels.push(Panel {
            caption: format!(
                "belief {when}: {:.1} nats, recognition {:.3}",
                s.info_gain, s.recognition
            ),
            cells: Cells::Belief(&s.belief),
            actions: s.actions.min(picture.track.footprints.len()),
            rocks: k + 1 == n,
            track: &picture.track,
        });
    }
    draw(path, picture, &panels)
}

/// The size in pixels of a picture of `panels` panels.
fn picture_size(picture: &MissionPicture, panels: usize) -> (u32, u32) {
    let panel_w = (picture.arena_m.0 * PX_PER_M).round() as i32;
    let panel_h = (picture.arena_m.1 * PX_PER_M).round() as i32;
    let count = panels as i32;
    let width = (panel_w + 2 * MARGIN) as u32;
    let height = (count * panel_h + (count + 1) * MARGIN + LEGEND_H + 30) as u32;
    (width, height)
}

/// Frames of [`timeline_gif`] at the most: a longer mission shows evenly spaced moments (its
/// first and last always among them), so the file and the time to write it stay bounded.
pub const MAX_GIF_FRAMES: usize = 120;

/// Writes the mission as an animated GIF: one frame for the belief before the first action and
/// one after each action (at most [`MAX_GIF_FRAMES`], evenly spaced), each the true types with
/// the path so far above the belief, the last frame held longer. `snapshots` holds the belief
/// after every action, in order.
pub fn timeline_gif(
    path: &Path,
    picture: &MissionPicture,
    snapshots: &[BeliefSnapshot],
) -> anyhow::Result<()> {
    use image::codecs::gif::{GifEncoder, Repeat};
    ensure_font()?;
    let what = path.display().to_string();
    let size = picture_size(picture, 2);
    let uniform = vec![[1.0 / 3.0; 3]; picture.belief.len()];
    let total = picture.track.footprints.len();
    let start = BeliefSnapshot {
        actions: 0,
        belief: uniform,
        info_gain: 0.0,
        recognition: f64::NAN,
    };
    let all: Vec<&BeliefSnapshot> = std::iter::once(&start).chain(snapshots).collect();
    let frames: Vec<&BeliefSnapshot> = if all.len() <= MAX_GIF_FRAMES {
        all
    } else {
        let last = all.len() - 1;
        (0..MAX_GIF_FRAMES)
            .map(|k| all[k * last / (MAX_GIF_FRAMES - 1)])
            .collect()
    };
    let file = std::fs::File::create(path).with_context(|| format!("creating {what}"))?;
    let mut encoder = GifEncoder::new_with_speed(std::io::BufWriter::new(file), 30);
    // One drawing buffer for every frame: each frame is drawn over the whole of it.
    let mut rgb = vec![0u8; size.0 as usize * size.1 as usize * 3];
    encoder
        .set_repeat(Repeat::Infinite)
        .with_context(|| format!("writing {what}"))?;
    for (k, s) in frames.iter().enumerate() {
        let caption = if s.actions == 0 {
            "belief before the first action: nothing known".to_string()
        } else {
            format!(
                "belief after {} of {total} actions: {:.1} nats, recognition {:.3}",
                s.actions, s.info_gain, s.recognition
            )
        };
        let panels = [
            Panel {
                caption: "ground truth: location types, the path so far".into(),
                cells: Cells::Truth,
                actions: s.actions.min(total),
                rocks: false,
                track: &picture.track,
            },
            Panel {
                caption,
                cells: Cells::Belief(&s.belief),
                actions: s.actions.min(total),
                rocks: k + 1 == frames.len(),
                track: &picture.track,
            },
        ];
        {
            let root = BitMapBackend::with_buffer(&mut rgb, size).into_drawing_area();
            draw_on(&root, &what, picture, &panels)?;
            root.present().with_context(|| format!("drawing {what}"))?;
        }
        let rgba: Vec<u8> = rgb
            .chunks_exact(3)
            .flat_map(|p| [p[0], p[1], p[2], 255])
            .collect();
        let image = image::RgbaImage::from_raw(size.0, size.1, rgba)
            .with_context(|| format!("drawing {what}"))?;
        let hold_ms = if k + 1 == frames.len() { 3000 } else { 700 };
        let frame =
            image::Frame::from_parts(image, 0, 0, image::Delay::from_numer_denom_ms(hold_ms, 1));
        encoder
            .encode_frame(frame)
            .with_context(|| format!("writing {what}"))?;
    }
    Ok(())
}

fn draw(path: &Path, picture: &MissionPicture, panels: &[Panel<'_>]) -> anyhow::Result<()> {
    ensure_font()?;
    let size = picture_size(picture, panels.len());
    let what = path.display().to_string();
    super::draw_png(path, size, |root| draw_on(root, &what, picture, panels))
}

/// Draws the panels on `root` (of [`picture_size`]); `what` names the picture in errors.
fn draw_on<DB: DrawingBackend>(
    root: &DrawingArea<DB, plotters::coord::Shift>,
    what: &str,
    picture: &MissionPicture,
    panels: &[Panel<'_>],
) -> anyhow::Result<()>
where
    DB::ErrorType: 'static,
{
    let panel_h = (picture.arena_m.1 * PX_PER_M).round() as i32;
    let count = panels.len() as i32;
    root.fill(&WHITE)
        .with_context(|| format!("drawing {what}"))?;
    let title = (FONT, 18).into_font();
    root.draw_text(&picture.title, &title.color(&BLACK), (MARGIN, 8))
        .with_context(|| format!("drawing {what}"))?;
    let label = (FONT, 15).into_font();
    for (index, panel) in panels.iter().enumerate() {
        let top = (index as i32 + 1) * MARGIN + 30 + index as i32 * panel_h;
        let to_px = |x: f64, y: f64| {
            (
                MARGIN + (x * PX_PER_M).round() as i32,
                top + panel_h - (y * PX_PER_M).round() as i32,
            )
        };
        root.draw_text(&panel.caption, &label.color(&BLACK), (MARGIN, top - 20))
            .with_context(|| format!("drawing {what}"))?;
        let rows = picture.belief.len() / picture.grid_width.max(1);
        for row in 0..rows {
            for col in 0..picture.grid_width {
                let i = row * picture.grid_width + col;
                let colour = match panel.cells {
                    Cells::Truth => match picture.truth.get(i).copied().flatten() {
                        Some(t) => TYPE_COLOURS[t % 3],
                        None => RGBColor(235, 235, 235),
                    },
                    Cells::Belief(belief) => {
                        let p = belief.get(i).copied().unwrap_or([1.0 / 3.0; 3]);
                        let (best, pb) = p.iter().enumerate().fold((0, 0.0), |acc, (k, &v)| {
                            if v > acc.1 {
                                (k, v)
                            } else {
                                acc
                            }
                        });
                        blend(
                            TYPE_COLOURS[best],
                            (pb - 1.0 / 3.0) / (2.0 / 3.0) * 0.85 + 0.15,
                        )
                    }
                };
                let (x0, y0) = (col as f64 * picture.cell_m, row as f64 * picture.cell_m);
                let x1 = (x0 + picture.cell_m).min(picture.arena_m.0);
                let y1 = (y0 + picture.cell_m).min(picture.arena_m.1);
                root.draw(&Rectangle::new(
                    [to_px(x0, y1), to_px(x1, y0)],
                    colour.filled(),
                ))
                .with_context(|| format!("drawing {what}"))?;
            }
        }
        for &(x, y, s) in &picture.obstacles {
            root.draw(&Rectangle::new(
                [to_px(x, y + s), to_px(x + s, y)],
                RED.filled(),
            ))
            .with_context(|| format!("drawing {what}"))?;
        }
        // Footprints: green where a camera and a UV footprint coincide.
        let track = panel.track;
        let footprints = &track.footprints[..panel.actions.min(track.footprints.len())];
        for (k, (corners, uv)) in footprints.iter().enumerate() {
            let both = footprints.iter().enumerate().any(|(j, (c, u))| {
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
                .with_context(|| format!("drawing {what}"))?;
        }
        if panel.rocks {
            for &(x, y) in &track.rocks {
                root.draw(&Circle::new(to_px(x, y), 3, RGBColor(230, 0, 200).filled()))
                    .with_context(|| format!("drawing {what}"))?;
            }
        }
        let poses = &track.path[..(panel.actions + 1).min(track.path.len())];
        let pts: Vec<(i32, i32)> = poses.iter().map(|&(x, y)| to_px(x, y)).collect();
        root.draw(&PathElement::new(pts.clone(), BLACK.stroke_width(2)))
            .with_context(|| format!("drawing {what}"))?;
        if let Some(&first) = pts.first() {
            root.draw(&Circle::new(first, 5, BLACK.filled()))
                .with_context(|| format!("drawing {what}"))?;
        }
        if let Some(&last) = pts.last() {
            root.draw(&Circle::new(last, 5, WHITE.filled()))
                .and_then(|_| root.draw(&Circle::new(last, 5, BLACK.stroke_width(2))))
                .with_context(|| format!("drawing {what}"))?;
        }
        root.draw(&Rectangle::new(
            [to_px(0.0, picture.arena_m.1), to_px(picture.arena_m.0, 0.0)],
            BLACK.stroke_width(1),
        ))
        .with_context(|| format!("drawing {what}"))?;
    }
    // Legend.
    let y = count * panel_h + (count + 1) * MARGIN + 30;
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
            .with_context(|| format!("drawing {what}"))?;
        root.draw_text(&name, &label.color(&BLACK), (x + 22, y))
            .with_context(|| format!("drawing {what}"))?;
        x += 30 + 9 * name.len() as i32;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 4 m x 2 m lab of 1 m cells, the left half riverbed and the right half desert, crossed
    /// by a mission of `actions` camera actions.
    fn picture(actions: usize) -> MissionPicture {
        let path: Vec<(f64, f64)> = (0..=actions).map(|i| (0.5 + i as f64 * 0.5, 1.0)).collect();
        let footprints = path[1..]
            .iter()
            .map(|&(x, y)| {
                (
                    [(x, y), (x + 0.2, y), (x + 0.2, y + 0.2), (x, y + 0.2)],
                    false,
                )
            })
            .collect();
        MissionPicture {
            arena_m: (4.0, 2.0),
            cell_m: 1.0,
            grid_width: 4,
            truth: (0..8)
                .map(|i| Some(if i % 4 < 2 { 2 } else { 0 }))
                .collect(),
            belief: vec![[0.8, 0.1, 0.1]; 8],
            type_names: ["desert".into(), "volcanic".into(), "riverbed".into()],
            obstacles: vec![(3.0, 0.0, 0.5)],
            track: Track {
                path,
                footprints,
                rocks: vec![(1.0, 1.0)],
            },
            title: "test".into(),
        }
    }

    fn snapshot(actions: usize, confidence: f64) -> BeliefSnapshot {
        let rest = (1.0 - confidence) / 2.0;
        BeliefSnapshot {
            actions,
            belief: vec![[confidence, rest, rest]; 8],
            info_gain: actions as f64,
            recognition: 0.4,
        }
    }

    #[test]
    fn each_planner_is_drawn_with_its_own_path() {
        let dir = std::env::temp_dir().join(format!("continuum-planners-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("paths.png");
        // One planner crosses the lab along y = 1.0 m, the other along y = 0.5 m.
        let run = |y: f64, name: &str| PlannerRun {
            caption: name.into(),
            belief: vec![[0.8, 0.1, 0.1]; 8],
            track: Track {
                path: vec![(0.5, y), (2.5, y)],
                footprints: vec![([(2.5, y), (2.7, y), (2.7, y + 0.2), (2.5, y + 0.2)], true)],
                rocks: Vec::new(),
            },
        };
        let lab = picture(5);
        planners_png(&path, &lab, &[run(1.0, "a"), run(0.5, "b")]).unwrap();
        let image = image::open(&path).unwrap().to_rgb8();
        assert_eq!(image.dimensions(), picture_size(&lab, 3));
        let panel_h = (2.0 * PX_PER_M) as u32;
        let top = |i: u32| (i + 1) * MARGIN as u32 + 30 + i * panel_h;
        let px = |panel: u32, x: f64, y: f64| {
            let (u, v) = (
                MARGIN as u32 + (x * PX_PER_M) as u32,
                top(panel) + panel_h - (y * PX_PER_M) as u32,
            );
            image.get_pixel(u, v).0
        };
        let black = |p: [u8; 3]| p.iter().all(|&v| v < 60);
        // Halfway along each path: black on its own panel, not on the other's nor the truth's.
        assert!(black(px(1, 1.5, 1.0)) && !black(px(2, 1.5, 1.0)));
        assert!(black(px(2, 1.5, 0.5)) && !black(px(1, 1.5, 0.5)));
        assert!(!black(px(0, 1.5, 1.0)) && !black(px(0, 1.5, 0.5)));
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn the_gif_shows_the_belief_before_the_first_action_and_after_each() {
        use image::AnimationDecoder as _;
        let dir = std::env::temp_dir().join(format!("continuum-gif-{}", std::process::id()));
        // A long mission keeps its first and last moments and evenly spaced ones between.
        let long = dir.join("long.gif");
        std::fs::create_dir_all(&dir).unwrap();
        let many: Vec<BeliefSnapshot> = (1..=300).map(|k| snapshot(k, 0.4)).collect();
        timeline_gif(&long, &picture(5), &many).unwrap();
        let file = std::io::BufReader::new(std::fs::File::open(&long).unwrap());
        let count = image::codecs::gif::GifDecoder::new(file)
            .unwrap()
            .into_frames()
            .count();
        assert_eq!(count, MAX_GIF_FRAMES);
        let path = dir.join("timeline.gif");
        let snapshots: Vec<BeliefSnapshot> = (1..=5)
            .map(|k| snapshot(k, 0.35 + 0.1 * k as f64))
            .collect();
        timeline_gif(&path, &picture(5), &snapshots).unwrap();
        let file = std::io::BufReader::new(std::fs::File::open(&path).unwrap());
        let frames = image::codecs::gif::GifDecoder::new(file)
            .unwrap()
            .into_frames()
            .collect_frames()
            .unwrap();
        assert_eq!(frames.len(), 6, "the prior and one frame per action");
        let (w, h) = picture_size(&picture(5), 2);
        let panel_h = (2.0 * PX_PER_M) as u32;
        let top = (2 * MARGIN) as u32 + 30 + panel_h;
        let (x, y) = (MARGIN as u32 + (3.5 * PX_PER_M) as u32, top + panel_h / 4);
        let mut paleness = Vec::new();
        for frame in &frames {
            let image = frame.buffer();
            assert_eq!(image.dimensions(), (w, h));
            let p = image.get_pixel(x, y).0;
            paleness.push(p[..3].iter().map(|&v| u32::from(v)).sum::<u32>());
        }
        // The desert cell darkens as the belief grows more confident, frame after frame.
        assert!(
            paleness.windows(2).all(|p| p[0] > p[1]),
            "paleness per frame {paleness:?}"
        );
        // And it is drawn in the desert colour (the palette is quantised, so within a few levels).
        let last = frames[5].buffer().get_pixel(x, y).0;
        let k = (0.85 - 1.0 / 3.0) / (2.0 / 3.0) * 0.85 + 0.15;
        let expected = blend(TYPE_COLOURS[0], k);
        for (got, want) in last[..3].iter().zip([expected.0, expected.1, expected.2]) {
            assert!(got.abs_diff(want) <= 12, "{last:?} against {expected:?}");
        }
        let delay = |i: usize| frames[i].delay().numer_denom_ms();
        assert!(
            delay(5).0 * delay(0).1 > delay(0).0 * delay(5).1,
            "the end is held longer"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn the_timeline_shows_the_truth_and_three_moments_of_the_belief() {
        let dir = std::env::temp_dir().join(format!("continuum-timeline-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let (report, timeline) = (dir.join("report.png"), dir.join("timeline.png"));
        mission_map_png(&report, &picture(5)).unwrap();
        let snapshots: Vec<BeliefSnapshot> = (1..=5)
            .map(|k| snapshot(k, 0.35 + 0.1 * k as f64))
            .collect();
        timeline_png(&timeline, &picture(5), &snapshots).unwrap();
        let report = image::open(&report).unwrap().to_rgb8();
        let timeline = image::open(&timeline).unwrap().to_rgb8();
        assert_eq!(report.width(), timeline.width());
        let panel_h = (2.0 * PX_PER_M) as u32;
        // Two more panels than the report: after the first action, the middle one and the end.
        assert_eq!(
            timeline.height() - report.height(),
            2 * (panel_h + MARGIN as u32)
        );
        // The belief grows more confident: the same desert cell is paler in the first belief
        // panel than in the last.
        let top = |i: u32| (i + 1) * MARGIN as u32 + 30 + i * panel_h;
        let (x, dy) = (MARGIN as u32 + (3.5 * PX_PER_M) as u32, panel_h / 4);
        let first = timeline.get_pixel(x, top(1) + dy).0;
        let last = timeline.get_pixel(x, top(3) + dy).0;
        let paleness = |p: [u8; 3]| p.iter().map(|&v| u32::from(v)).sum::<u32>();
        assert!(paleness(first) > paleness(last), "{first:?} {last:?}");
        // The panels are the first, middle and last snapshots: confidences 0.45, 0.65, 0.85.
        for (panel, confidence) in [(1, 0.45), (2, 0.65), (3, 0.85)] {
            let k = (confidence - 1.0 / 3.0) / (2.0 / 3.0) * 0.85 + 0.15;
            let expected = blend(TYPE_COLOURS[0], k);
            let got = timeline.get_pixel(x, top(panel) + dy).0;
            assert_eq!(got, [expected.0, expected.1, expected.2], "panel {panel}");
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_mission_that_took_no_action_draws_only_the_truth() {
        let dir = std::env::temp_dir().join(format!("continuum-timeline0-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("timeline.png");
        timeline_png(&path, &picture(0), &[]).unwrap();
        let img = image::open(&path).unwrap();
        let panel_h = (2.0 * PX_PER_M) as u32;
        assert_eq!(
            img.height(),
            panel_h + 2 * MARGIN as u32 + LEGEND_H as u32 + 30
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
