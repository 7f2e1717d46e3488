//! Field data sets of (ground image, neutron-spectrometer count) pairs for the MVP field-data
//! experiment (paper Sec. VII-E), and a generator of a labelled synthetic set in the same layout.
//!
//! # Layout
//!
//! ```text
//! DIR/
//!   manifest.csv   header `image,nss_count,terrain`, one row per pair:
//!                  image      a path relative to DIR (PNG, JPEG, ...)
//!                  nss_count  the spectrometer's count at that spot, a finite number
//!                  terrain    pavement, transition or wash (or 0, 1, 2) for a labelled pair;
//!                             empty when unknown
//!   ...            the images
//! ```
//!
//! Each image is summarised by the median and the inter-quartile range of its Rec. 601 luma,
//! both in [0, 1]: robust to shadows and saturated patches covering less than a quarter of the
//! view, which is what the example-based terrain classifier of `studies::mvp` compares.

use std::path::{Path, PathBuf};

use image::{Rgb, RgbImage};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use studies::mvp::FieldSample;

use crate::error::DatasetError;

/// Terrain class names, in the MVP network's order.
pub const TERRAIN_NAMES: [&str; 3] = ["pavement", "transition", "wash"];

/// One row of a manifest.
#[derive(Debug, Clone, PartialEq)]
pub struct FieldEntry {
    /// The image file.
    pub image: PathBuf,
    /// The spectrometer count.
    pub nss_count: f64,
    /// The terrain class, if labelled.
    pub terrain: Option<u8>,
}

fn field_error(path: &Path, line: Option<usize>, detail: impl Into<String>) -> DatasetError {
    DatasetError::Field {
        path: path.display().to_string(),
        line,
        detail: detail.into(),
    }
}

fn parse_terrain(text: &str) -> Option<Option<u8>> {
    let t = text.trim();
    if t.is_empty() {
        return Some(None);
    }
    if let Some(i) = TERRAIN_NAMES.iter().position(|n| n.eq_ignore_ascii_case(t)) {
        return Some(Some(i as u8));
    }
    match t.parse::<u8>() {
        Ok(i) if i < 3 => Some(Some(i)),
        _ => None,
    }
}

/// Reads `DIR/manifest.csv`; every problem names the file and the line.
pub fn read_manifest(dir: &Path) -> Result<Vec<FieldEntry>, DatasetError> {
    let path = dir.join("manifest.csv");
    let mut reader = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .flexible(true)
        .from_path(&path)
        .map_err(|e| field_error(&path, None, e.to_string()))?;
    let headers = reader
        .headers()
        .map_err(|e| field_error(&path, Some(1), e.to_string()))?
        .clone();
    let column = |name: &str| headers.iter().position(|h| h.eq_ignore_ascii_case(name));
    let (Some(ci), Some(cn)) = (column("image"), column("nss_count")) else {
        return Err(field_error(
            &path,
            Some(1),
            format!(
                "the header must name the columns image and nss_count (found `{}`)",
                headers.iter().collect::<Vec<_>>().join(",")
            ),
        ));
    };
    let ct = column("terrain");
    let mut entries = Vec::new();
    for (k, record) in reader.records().enumerate() {
        let line = k + 2;
        let record = record.map_err(|e| field_error(&path, Some(line), e.to_string()))?;
        let get = |c: usize| record.get(c).unwrap_or("");
        let image = get(ci);
        if image.is_empty() {
            return Err(field_error(&path, Some(line), "no image file named"));
        }
        let count = get(cn);
        let nss_count = count
            .parse::<f64>()
            .ok()
            .filter(|c| c.is_finite())
            .ok_or_else(|| {
                field_error(
                    &path,
                    Some(line),
                    format!("nss_count `{count}` is not a number"),
                )
            })?;
        let terrain_text = ct.map_or("", get);
        let terrain = parse_terrain(terrain_text).ok_or_else(|| {
            field_error(
                &path,
                Some(line),
                format!("terrain `{terrain_text}` is not pavement, transition, wash, 0, 1 or 2"),
            )
        })?;
        entries.push(FieldEntry {
            image: dir.join(image),
            nss_count,
            terrain,
        });
    }
    if entries.is_empty() {
        return Err(field_error(&path, None, "the manifest lists no pairs"));
    }
    Ok(entries)
}

/// The median and inter-quartile range of an image's luma, in [0, 1].
pub fn image_features(path: &Path) -> Result<[f64; 2], DatasetError> {
    let img = image::open(path)
        .map_err(|e| field_error(path, None, format!("not a readable image: {e}")))?
        .to_rgb8();
    if img.width() == 0 || img.height() == 0 {
        return Err(field_error(path, None, "an empty image"));
    }
    let mut luma: Vec<u8> = img
        .pixels()
        .map(|p| {
            let [r, g, b] = p.0.map(f64::from);
            (0.299 * r + 0.587 * g + 0.114 * b)
                .round()
                .clamp(0.0, 255.0) as u8
        })
        .collect();
    luma.sort_unstable();
    let q = |f: f64| f64::from(luma[((luma.len() - 1) as f64 * f).round() as usize]) / 255.0;
    Ok([q(0.5), q(0.75) - q(0.25)])
}

/// Reads a field data set: the manifest and every image's features.
pub fn load_field_samples(dir: &Path) -> Result<Vec<FieldSample>, DatasetError> {
    read_manifest(dir)?
        .into_iter()
        .map(|e| {
            Ok(FieldSample {
                features: image_features(&e.image)?,
                nss_count: e.nss_count,
                terrain: e.terrain,
            })
        })
        .collect()
}

/// How the synthetic field set is made.
#[derive(Debug, Clone, PartialEq)]
pub struct SyntheticFieldSpec {
    /// Pairs.
    pub pairs: usize,
    /// Labelled pairs per terrain class (the classifier's training examples).
    pub labelled_per_class: usize,
    /// Image side, pixels.
    pub image_px: u32,
    /// `P(W = the class's own water | T)` (the rest shared evenly).
    pub water_given_terrain: f64,
    /// Mean count of each water class (low, medium, high).
    pub count_means: [f64; 3],
    /// Standard deviation of the counts.
    pub count_sd: f64,
}

impl Default for SyntheticFieldSpec {
    fn default() -> Self {
        Self {
            pairs: 100,
            labelled_per_class: 10,
            image_px: 96,
            water_given_terrain: 0.85,
            count_means: [20.0, 45.0, 70.0],
            count_sd: 7.0,
        }
    }
}

/// Water class each terrain is most associated with: pavements hold the most water near the
/// surface (the highest counts), washes the least.
const TERRAIN_WATER: [usize; 3] = [2, 1, 0];

/// Ground appearance per terrain: mean luma, grain contrast, pebble density.
const LOOKS: [(f64, f64, f64); 3] = [(0.36, 0.16, 0.25), (0.50, 0.10, 0.10), (0.64, 0.05, 0.02)];

fn normal(rng: &mut ChaCha8Rng) -> f64 {
    // Box-Muller.
    let u: f64 = rng.random_range(1e-12..1.0);
    let v: f64 = rng.random();
    (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
}

/// One synthetic ground image of a terrain class, with lighting, a shadow and saturated patches.
fn ground_image(terrain: usize, side: u32, rng: &mut ChaCha8Rng) -> RgbImage {
    let (mean, contrast, pebbles) = LOOKS[terrain];
    let exposure = rng.random_range(0.85..1.15);
    let tint = [
        1.0 + rng.random_range(0.05..0.12),
        1.0,
        1.0 - rng.random_range(0.05..0.15),
    ];
    // A shadow: a half-plane through a random point at a random angle, 0 to 25% of the view.
    let shadow_angle = rng.random_range(0.0..std::f64::consts::TAU);
    let shadow_offset = rng.random_range(0.5..1.0) * f64::from(side) * 0.5;
    let (sx, sy) = (shadow_angle.cos(), shadow_angle.sin());
    // Saturated patches (specular glints, white rocks): up to three small discs.
    let glints: Vec<(f64, f64, f64)> = (0..rng.random_range(0..=3))
        .map(|_| {
            (
                rng.random_range(0.0..f64::from(side)),
                rng.random_range(0.0..f64::from(side)),
                rng.random_range(2.0..0.08 * f64::from(side)),
            )
        })
        .collect();
    let c = f64::from(side) / 2.0;
    RgbImage::from_fn(side, side, |x, y| {
        let (fx, fy) = (f64::from(x), f64::from(y));
        let mut v = mean + contrast * normal(rng) * 0.5;
        if rng.random::<f64>() < pebbles {
            v += contrast * if rng.random::<bool>() { 1.5 } else { -1.5 };
        }
        let gradient = 1.0 + 0.15 * ((fx - c) / c);
        v *= exposure * gradient;
        if (fx - c) * sx + (fy - c) * sy > shadow_offset {
            v *= 0.55;
        }
        let glint = glints
            .iter()
            .any(|&(gx, gy, r)| (fx - gx).hypot(fy - gy) < r);
        let px = tint.map(|t| {
            if glint {
                255
            } else {
                (v * t * 255.0).round().clamp(0.0, 255.0) as u8
            }
        });
        Rgb(px)
    })
}

/// What [`write_synthetic_field_set`] wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct SyntheticFieldSummary {
    /// Pairs per terrain class.
    pub per_terrain: [usize; 3],
    /// Pairs per water class.
    pub per_water: [usize; 3],
    /// Labelled pairs.
    pub labelled: usize,
}

/// Writes a labelled synthetic MVP-like field set into `dir` (manifest.csv, images/*.png, and
/// truth.csv with every pair's terrain and water class).
pub fn write_synthetic_field_set(
    dir: &Path,
    spec: &SyntheticFieldSpec,
    seed: u64,
) -> Result<SyntheticFieldSummary, DatasetError> {
    if spec.pairs < 3 * spec.labelled_per_class.max(1) {
        return Err(field_error(
            dir,
            None,
            format!(
                "{} pairs cannot hold {} labelled pairs per terrain class",
                spec.pairs, spec.labelled_per_class
            ),
        ));
    }
    let io = |p: &Path, e: std::io::Error| DatasetError::Io {
        path: p.display().to_string(),
        detail: e.to_string(),
    };
    let images = dir.join("images");
    std::fs::create_dir_all(&images).map_err(|e| io(&images, e))?;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut manifest = String::from("image,nss_count,terrain\n");
    let mut truth = String::from("image,terrain,water\n");
    let mut summary = SyntheticFieldSummary {
        per_terrain: [0; 3],
        per_water: [0; 3],
        labelled: 0,
    };
    for i in 0..spec.pairs {
        // The first pairs cycle through the classes so that every class has its labels.
        let terrain = if i < 3 * spec.labelled_per_class {
            i % 3
        } else {
            rng.random_range(0..3)
        };
        let own = TERRAIN_WATER[terrain];
        let water = if rng.random::<f64>() < spec.water_given_terrain {
            own
        } else {
            let others: Vec<usize> = (0..3).filter(|&w| w != own).collect();
            others[rng.random_range(0..others.len())]
        };
        let count = (spec.count_means[water] + spec.count_sd * normal(&mut rng))
            .max(0.0)
            .round();
        let name = format!("images/pair_{i:03}.png");
        let path = dir.join(&name);
        ground_image(terrain, spec.image_px, &mut rng)
            .save(&path)
            .map_err(|e| field_error(&path, None, e.to_string()))?;
        let labelled = i < 3 * spec.labelled_per_class;
        let label = if labelled { TERRAIN_NAMES[terrain] } else { "" };
        manifest.push_str(&format!("{name},{count},{label}\n"));
        truth.push_str(&format!("{name},{},{}\n", TERRAIN_NAMES[terrain], water));
        summary.per_terrain[terrain] += 1;
        summary.per_water[water] += 1;
        summary.labelled += usize::from(labelled);
    }
    for (file, text) in [("manifest.csv", &manifest), ("truth.csv", &truth)] {
        let p = dir.join(file);
        std::fs::write(&p, text).map_err(|e| io(&p, e))?;
    }
    Ok(summary)
}
