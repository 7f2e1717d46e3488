//! A generator of labelled arm-camera images of a Mars-Lab-like ground, for the tests and benches
//! of `perception` and the CLI tests of `continuum perceive`.
//!
//! It is written independently of `simrover`'s renderer so that the two do not share
//! assumptions: sand with grain, mottling and specks; rocks as irregular polygons (elongated and
//! jagged to various degrees) whose albedo is close to the ground's, shaded as domes lit from a
//! random direction, with darkened contact edges; cast shadows with soft edges; a lighting
//! gradient, vignetting and a global exposure that change from frame to frame; optical blur and
//! sensor noise. Everything comes from one seed. It has its own small generator (SplitMix64) so
//! that the root package's tests, which include this file, need no random-number crate.

#![allow(dead_code)]

use std::f64::consts::PI;

/// SplitMix64: a small, good, seedable generator.
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Self(seed ^ 0x5DEE_CE66_D1CE_4E5B)
    }

    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1).
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }

    pub fn int(&mut self, lo: usize, hi_inclusive: usize) -> usize {
        lo + (self.next_u64() % (hi_inclusive - lo + 1) as u64) as usize
    }

    /// Standard normal (Box-Muller).
    pub fn normal(&mut self) -> f64 {
        let u1 = self.unit().max(1e-300);
        let u2 = self.unit();
        (-2.0 * u1.ln()).sqrt() * (2.0 * PI * u2).cos()
    }
}

/// An RGB image, 3 bytes per pixel, row-major.
#[derive(Debug, Clone)]
pub struct Image {
    pub width: usize,
    pub height: usize,
    pub rgb: Vec<u8>,
}

/// The truth about one rock of a scene.
#[derive(Debug, Clone)]
pub struct TruthRock {
    /// Its value in the scene's mask.
    pub label: u8,
    /// Centroid of the polygon, image coordinates (pixel centres at +0.5).
    pub centroid_px: (f64, f64),
    /// `4 pi A / P^2` of the polygon.
    pub circularity: f64,
    /// Polygon area, pixels.
    pub area_px: f64,
    /// Polygon area on the ground, square metres.
    pub area_m2: f64,
    /// Brightness: Rec. 601 luma of the rock's albedo, 0 to 1.
    pub colour: f64,
}

/// A labelled scene.
#[derive(Debug, Clone)]
pub struct Scene {
    pub image: Image,
    /// One byte per pixel: 0 ground, `k` rock `k`.
    pub mask: Vec<u8>,
    pub rocks: Vec<TruthRock>,
    /// Pixels darkened by a cast shadow (more than half-way).
    pub shadow: Vec<bool>,
}

/// What scenes look like.
#[derive(Debug, Clone, Copy)]
pub struct Spec {
    pub width: usize,
    pub height: usize,
    /// Number of rocks, inclusive range.
    pub rocks: (usize, usize),
    /// Nominal rock radius, pixels.
    pub radius_px: (f64, f64),
    /// Ground sampling distance, metres per pixel.
    pub ground_sampling_m: f64,
    /// Cast shadows.
    pub shadows: bool,
    /// Peak-to-peak strength of the lighting gradient (0 for none).
    pub gradient: f64,
    /// Global exposure, inclusive range.
    pub exposure: (f64, f64),
    /// Sensor noise, grey levels (standard deviation).
    pub noise: f64,
}

impl Spec {
    /// The arm camera's frame: 640 x 480 at 0.5 mm per pixel.
    pub fn vga() -> Self {
        Self {
            width: 640,
            height: 480,
            rocks: (3, 7),
            radius_px: (13.0, 50.0),
            ground_sampling_m: 0.0005,
            shadows: true,
            gradient: 0.6,
            exposure: (0.8, 1.2),
            noise: 2.5,
        }
    }

    /// A small frame for quick tests: 320 x 240 at 0.75 mm per pixel.
    pub fn small() -> Self {
        Self {
            width: 320,
            height: 240,
            rocks: (2, 4),
            radius_px: (10.0, 30.0),
            ground_sampling_m: 0.00075,
            ..Self::vga()
        }
    }
}

/// Smooth value noise: random values on a lattice of `cell` pixels, interpolated with smoothstep.
fn value_noise(rng: &mut Rng, w: usize, h: usize, cell: f64) -> Vec<f64> {
    let gx = (w as f64 / cell).ceil() as usize + 2;
    let gy = (h as f64 / cell).ceil() as usize + 2;
    let lattice: Vec<f64> = (0..gx * gy).map(|_| rng.range(-1.0, 1.0)).collect();
    let smooth = |t: f64| t * t * (3.0 - 2.0 * t);
    let mut out = vec![0.0; w * h];
    for y in 0..h {
        let fy = y as f64 / cell;
        let (y0, ty) = (fy.floor() as usize, smooth(fy.fract()));
        for x in 0..w {
            let fx = x as f64 / cell;
            let (x0, tx) = (fx.floor() as usize, smooth(fx.fract()));
            let at = |i: usize, j: usize| lattice[j * gx + i];
            let top = at(x0, y0) * (1.0 - tx) + at(x0 + 1, y0) * tx;
            let bottom = at(x0, y0 + 1) * (1.0 - tx) + at(x0 + 1, y0 + 1) * tx;
            out[y * w + x] = top * (1.0 - ty) + bottom * ty;
        }
    }
    out
}

/// Fine sand grain: white noise smoothed with a 3x3 binomial kernel (unit variance).
fn grain(rng: &mut Rng, w: usize, h: usize) -> Vec<f64> {
    let white: Vec<f64> = (0..w * h).map(|_| rng.normal()).collect();
    let mut out = vec![0.0; w * h];
    let k = [1.0, 2.0, 1.0];
    for y in 0..h {
        for x in 0..w {
            let mut s = 0.0;
            for (dy, ky) in k.iter().enumerate() {
                for (dx, kx) in k.iter().enumerate() {
                    let yy = (y + dy).saturating_sub(1).min(h - 1);
                    let xx = (x + dx).saturating_sub(1).min(w - 1);
                    s += ky * kx * white[yy * w + xx];
                }
            }
            // The kernel's weights sum to 16 and their squares to 36: rescale to unit variance.
            out[y * w + x] = s / 6.0;
        }
    }
    out
}

fn point_in_polygon(poly: &[(f64, f64)], x: f64, y: f64) -> bool {
    let mut inside = false;
    let n = poly.len();
    for i in 0..n {
        let (xi, yi) = poly[i];
        let (xj, yj) = poly[(i + n - 1) % n];
        if (yi > y) != (yj > y) && x < (xj - xi) * (y - yi) / (yj - yi) + xi {
            inside = !inside;
        }
    }
    inside
}

fn polygon_area_perimeter_centroid(poly: &[(f64, f64)]) -> (f64, f64, (f64, f64)) {
    let n = poly.len();
    let (mut a2, mut p, mut cx, mut cy) = (0.0, 0.0, 0.0, 0.0);
    for i in 0..n {
        let (x0, y0) = poly[i];
        let (x1, y1) = poly[(i + 1) % n];
        let cross = x0 * y1 - x1 * y0;
        a2 += cross;
        cx += (x0 + x1) * cross;
        cy += (y0 + y1) * cross;
        p += ((x1 - x0).powi(2) + (y1 - y0).powi(2)).sqrt();
    }
    let area = a2 / 2.0;
    (area.abs(), p, (cx / (3.0 * a2), cy / (3.0 * a2)))
}

struct Rock {
    poly: Vec<(f64, f64)>,
    centre: (f64, f64),
    radius: f64,
    albedo: [f64; 3],
    texture_seed: u64,
}

/// Rec. 601 luma of an albedo on the 0..255 scale, as a fraction.
pub fn luma(rgb: [f64; 3]) -> f64 {
    (0.299 * rgb[0] + 0.587 * rgb[1] + 0.114 * rgb[2]) / 255.0
}

/// The luma of the sand's mean albedo, 0 to 1 (every scene's is within 1.2% of it).
pub const GROUND_LUMA: f64 = (0.299 * 185.0 + 0.587 * 130.0 + 0.114 * 95.0) / 255.0;

/// The ground's albedo (RGB, 0..255 scale) for a scene: one sand, a little variation.
fn ground_albedo(rng: &mut Rng) -> [f64; 3] {
    [
        185.0 + rng.range(-3.0, 3.0),
        130.0 + rng.range(-3.0, 3.0),
        95.0 + rng.range(-3.0, 3.0),
    ]
}

/// Sand albedo per pixel, RGB.
fn sand(rng: &mut Rng, w: usize, h: usize, base: [f64; 3]) -> Vec<[f64; 3]> {
    let mottle = value_noise(rng, w, h, 48.0);
    let mottle2 = value_noise(rng, w, h, 14.0);
    let g = grain(rng, w, h);
    let tint = value_noise(rng, w, h, 64.0);
    let mut out = Vec::with_capacity(w * h);
    for i in 0..w * h {
        let mut f = 1.0 + 0.05 * mottle[i] + 0.03 * mottle2[i] + 0.08 * g[i];
        // Specks: dark and light grains of a pixel or two.
        let u = rng.unit();
        if u < 0.002 {
            f *= 0.7;
        } else if u < 0.004 {
            f *= 1.25;
        }
        let t = 0.03 * tint[i];
        out.push([
            base[0] * f * (1.0 + t),
            base[1] * f,
            base[2] * f * (1.0 - t),
        ]);
    }
    out
}

/// The lighting: exposure times a linear gradient in a random direction times vignetting.
fn lighting(rng: &mut Rng, spec: &Spec) -> Vec<f64> {
    let (w, h) = (spec.width, spec.height);
    let exposure = rng.range(spec.exposure.0, spec.exposure.1);
    let phi = rng.range(0.0, 2.0 * PI);
    let a = spec.gradient * rng.range(0.5, 1.0);
    let vignette = rng.range(0.1, 0.3);
    let (cx, cy) = (w as f64 / 2.0, h as f64 / 2.0);
    let rmax2 = cx * cx + cy * cy;
    let diag = (w as f64).hypot(h as f64);
    let mut out = vec![0.0; w * h];
    for y in 0..h {
        for x in 0..w {
            let (dx, dy) = (x as f64 + 0.5 - cx, y as f64 + 0.5 - cy);
            let along = (dx * phi.cos() + dy * phi.sin()) / diag;
            out[y * w + x] =
                exposure * (1.0 + a * along) * (1.0 - vignette * (dx * dx + dy * dy) / rmax2);
        }
    }
    out
}

fn make_rock(rng: &mut Rng, centre: (f64, f64), radius: f64, ground: [f64; 3]) -> Rock {
    let m = rng.int(6, 11);
    let elongation = rng.range(0.3, 1.0);
    let alpha = rng.range(0.0, PI);
    let jag = rng.range(0.05, 0.22);
    let phase = rng.range(0.0, 2.0 * PI);
    let mut poly = Vec::with_capacity(m);
    for i in 0..m {
        let theta = phase + 2.0 * PI * (i as f64 + rng.range(-0.3, 0.3)) / m as f64;
        let r = radius * (1.0 + jag * rng.normal()).clamp(0.6, 1.4);
        let (px, py) = (r * theta.cos(), r * elongation * theta.sin());
        poly.push((
            centre.0 + px * alpha.cos() - py * alpha.sin(),
            centre.1 + px * alpha.sin() + py * alpha.cos(),
        ));
    }
    // Albedo: brightness from half to 1.3 times the ground's; chromaticity a third greyer
    // (basalt-like), a third like the ground's, a third a little redder.
    let grey_level = (ground[0] + ground[1] + ground[2]) / 3.0 * rng.range(0.5, 1.3);
    let ground_r = ground[0] / (ground[0] + ground[1] + ground[2]);
    let r_chroma = match rng.int(0, 2) {
        0 => rng.range(0.35, 0.385),
        1 => rng.range(0.395, 0.425),
        _ => rng.range(0.435, ground_r.max(0.45) + 0.01),
    };
    let g_chroma = 0.3185 + rng.range(-0.01, 0.01);
    let b_chroma = 1.0 - r_chroma - g_chroma;
    let albedo = [
        3.0 * grey_level * r_chroma,
        3.0 * grey_level * g_chroma,
        3.0 * grey_level * b_chroma,
    ];
    Rock {
        poly,
        centre,
        radius,
        albedo,
        texture_seed: rng.next_u64(),
    }
}

/// Renders a scene.
pub fn scene(spec: &Spec, seed: u64) -> Scene {
    let mut rng = Rng::new(seed);
    let (w, h) = (spec.width, spec.height);
    let ground = ground_albedo(&mut rng);
    let mut albedo = sand(&mut rng, w, h, ground);
    let light = lighting(&mut rng, spec);
    // The sun: azimuth and the shadow length per unit of rock radius.
    let azimuth = rng.range(0.0, 2.0 * PI);
    let shadow_len = rng.range(0.3, 0.65);
    let elevation = rng.range(0.6, 1.0);
    let sun = (
        azimuth.cos() * elevation.cos(),
        azimuth.sin() * elevation.cos(),
        elevation.sin(),
    );
    let ambient = rng.range(0.45, 0.65);

    // Place rocks without overlaps.
    let n = rng.int(spec.rocks.0, spec.rocks.1);
    let mut rocks: Vec<Rock> = Vec::new();
    let mut attempts = 0;
    while rocks.len() < n && attempts < 500 {
        attempts += 1;
        let radius = rng.range(spec.radius_px.0, spec.radius_px.1);
        let margin = radius * 1.45;
        let centre = (
            rng.range(margin, w as f64 - margin),
            rng.range(margin, h as f64 - margin),
        );
        let clear = rocks.iter().all(|r| {
            let d = (r.centre.0 - centre.0).hypot(r.centre.1 - centre.1);
            d > 1.5 * (r.radius + radius) + 8.0
        });
        if clear {
            rocks.push(make_rock(&mut rng, centre, radius, ground));
        }
    }

    let mut mask = vec![0u8; w * h];
    let mut shade = vec![1.0f64; w * h];
    let mut shadow_amount = vec![0.0f64; w * h];
    let mut truth = Vec::new();
    for (k, rock) in rocks.iter().enumerate() {
        let label = (k + 1) as u8;
        let (xs, ys): (Vec<f64>, Vec<f64>) = rock.poly.iter().copied().unzip();
        let x0 = xs
            .iter()
            .copied()
            .fold(f64::INFINITY, f64::min)
            .floor()
            .max(0.0) as usize;
        let x1 = (xs.iter().copied().fold(0.0, f64::max).ceil() as usize).min(w - 1);
        let y0 = ys
            .iter()
            .copied()
            .fold(f64::INFINITY, f64::min)
            .floor()
            .max(0.0) as usize;
        let y1 = (ys.iter().copied().fold(0.0, f64::max).ceil() as usize).min(h - 1);
        let mut tex_rng = Rng::new(rock.texture_seed);
        let bw = x1 - x0 + 1;
        let bh = y1 - y0 + 1;
        let tex = value_noise(&mut tex_rng, bw, bh, 9.0);
        let tex_grain = grain(&mut tex_rng, bw, bh);
        // Radius of the polygon in each direction from its centre, for the dome's shading.
        let reach = |x: f64, y: f64| -> f64 {
            let (dx, dy) = (x - rock.centre.0, y - rock.centre.1);
            let d = dx.hypot(dy).max(1e-9);
            let (ux, uy) = (dx / d, dy / d);
            // March outwards to the boundary.
            let mut r = d;
            while r < 3.0 * rock.radius
                && point_in_polygon(&rock.poly, rock.centre.0 + ux * r, rock.centre.1 + uy * r)
            {
                r += 1.0;
            }
            r
        };
        for y in y0..=y1 {
            for x in x0..=x1 {
                let (px, py) = (x as f64 + 0.5, y as f64 + 0.5);
                if !point_in_polygon(&rock.poly, px, py) {
                    continue;
                }
                let i = y * w + x;
                mask[i] = label;
                let (dx, dy) = (px - rock.centre.0, py - rock.centre.1);
                let edge_r = reach(px, py);
                let rho = (dx.hypot(dy) / edge_r).min(0.97);
                let (ux, uy) = if dx.hypot(dy) > 1e-9 {
                    (dx / dx.hypot(dy), dy / dx.hypot(dy))
                } else {
                    (0.0, 0.0)
                };
                // A dome: the normal tilts outwards with the distance from the top.
                let steep = 0.85;
                let (nx, ny, nz) = (
                    ux * rho * steep,
                    uy * rho * steep,
                    (1.0 - (rho * steep).powi(2)).sqrt(),
                );
                let lambert = (nx * sun.0 + ny * sun.1 + nz * sun.2).max(0.0) / sun.2;
                let mut s = ambient + (1.0 - ambient) * lambert;
                // Contact darkening within two pixels of the outline.
                if edge_r - dx.hypot(dy) < 2.0 {
                    s *= 0.85;
                }
                let (bx, by) = (x - x0, y - y0);
                let t = 1.0 + 0.06 * tex[by * bw + bx] + 0.03 * tex_grain[by * bw + bx];
                shade[i] = s;
                albedo[i] = [rock.albedo[0] * t, rock.albedo[1] * t, rock.albedo[2] * t];
            }
        }
        let (area, perimeter, centroid) = polygon_area_perimeter_centroid(&rock.poly);
        truth.push(TruthRock {
            label,
            centroid_px: centroid,
            circularity: 4.0 * PI * area / (perimeter * perimeter),
            area_px: area,
            area_m2: area * spec.ground_sampling_m * spec.ground_sampling_m,
            colour: luma(rock.albedo),
        });
    }
    if spec.shadows {
        // Each rock's shadow: the outline swept away from the sun, on the ground only.
        let (sx, sy) = (-sun.0 / sun.0.hypot(sun.1), -sun.1 / sun.0.hypot(sun.1));
        for rock in &rocks {
            let len = shadow_len * rock.radius;
            for step in 1..=8 {
                let t = len * step as f64 / 8.0;
                let shifted: Vec<(f64, f64)> = rock
                    .poly
                    .iter()
                    .map(|&(x, y)| (x + sx * t, y + sy * t))
                    .collect();
                let (xs, ys): (Vec<f64>, Vec<f64>) = shifted.iter().copied().unzip();
                let x0 = xs
                    .iter()
                    .copied()
                    .fold(f64::INFINITY, f64::min)
                    .floor()
                    .max(0.0) as usize;
                let x1 =
                    (xs.iter().copied().fold(0.0, f64::max).ceil().max(0.0) as usize).min(w - 1);
                let y0 = ys
                    .iter()
                    .copied()
                    .fold(f64::INFINITY, f64::min)
                    .floor()
                    .max(0.0) as usize;
                let y1 =
                    (ys.iter().copied().fold(0.0, f64::max).ceil().max(0.0) as usize).min(h - 1);
                for y in y0..=y1 {
                    for x in x0..=x1 {
                        if point_in_polygon(&shifted, x as f64 + 0.5, y as f64 + 0.5) {
                            shadow_amount[y * w + x] = 1.0;
                        }
                    }
                }
            }
        }
        // A soft penumbra: a 5x5 box blur of the shadow.
        let mut soft = vec![0.0; w * h];
        for y in 0..h {
            for x in 0..w {
                let mut s = 0.0;
                let mut c = 0.0;
                for yy in y.saturating_sub(2)..=(y + 2).min(h - 1) {
                    for xx in x.saturating_sub(2)..=(x + 2).min(w - 1) {
                        s += shadow_amount[yy * w + xx];
                        c += 1.0;
                    }
                }
                soft[y * w + x] = s / c;
            }
        }
        shadow_amount = soft;
    }
    let mut linear = vec![[0.0f64; 3]; w * h];
    for i in 0..w * h {
        let shadow = if mask[i] == 0 {
            1.0 - (1.0 - ambient) * shadow_amount[i]
        } else {
            1.0
        };
        let f = light[i] * shade[i] * shadow;
        linear[i] = [albedo[i][0] * f, albedo[i][1] * f, albedo[i][2] * f];
    }
    let image = finish(&mut rng, &linear, w, h, spec.noise);
    let shadow = (0..w * h)
        .map(|i| mask[i] == 0 && shadow_amount[i] > 0.5)
        .collect();
    Scene {
        image,
        mask,
        rocks: truth,
        shadow,
    }
}

/// Optical blur (3x3 binomial), sensor noise and quantisation.
fn finish(rng: &mut Rng, linear: &[[f64; 3]], w: usize, h: usize, noise: f64) -> Image {
    let k = [1.0, 2.0, 1.0];
    let mut rgb = vec![0u8; w * h * 3];
    for y in 0..h {
        for x in 0..w {
            let mut s = [0.0f64; 3];
            for (dy, ky) in k.iter().enumerate() {
                for (dx, kx) in k.iter().enumerate() {
                    let yy = (y + dy).saturating_sub(1).min(h - 1);
                    let xx = (x + dx).saturating_sub(1).min(w - 1);
                    let p = linear[yy * w + xx];
                    for c in 0..3 {
                        s[c] += ky * kx * p[c] / 16.0;
                    }
                }
            }
            for c in 0..3 {
                rgb[(y * w + x) * 3 + c] =
                    (s[c] + noise * rng.normal()).round().clamp(0.0, 255.0) as u8;
            }
        }
    }
    Image {
        width: w,
        height: h,
        rgb,
    }
}

/// Bare ground under its own lighting (a training image).
pub fn bare_ground(spec: &Spec, seed: u64) -> Image {
    let bare = Spec {
        rocks: (0, 0),
        ..*spec
    };
    scene(&bare, seed).image
}

/// A UV-lit frame: dim violet ground, and blobs of powder glowing blue covering about
/// `powder_fraction` of the view.
pub fn uv_frame(width: usize, height: usize, powder_fraction: f64, seed: u64) -> (Image, f64) {
    let mut rng = Rng::new(seed);
    let blobs = value_noise(&mut rng, width, height, 40.0);
    let g = grain(&mut rng, width, height);
    // The threshold on the noise that covers the wanted fraction.
    let mut sorted = blobs.clone();
    sorted.sort_by(f64::total_cmp);
    let cut = if powder_fraction <= 0.0 {
        f64::INFINITY
    } else {
        let idx = ((1.0 - powder_fraction) * sorted.len() as f64) as usize;
        sorted[idx.min(sorted.len() - 1)]
    };
    let mut linear = vec![[0.0f64; 3]; width * height];
    let mut covered = 0usize;
    for i in 0..width * height {
        let f = 1.0 + 0.08 * g[i];
        linear[i] = if blobs[i] >= cut {
            covered += 1;
            [80.0 * f, 120.0 * f, 250.0 * f]
        } else {
            [60.0 * f, 40.0 * f, 55.0 * f]
        };
    }
    let image = finish(&mut rng, &linear, width, height, 2.0);
    (image, covered as f64 / (width * height) as f64)
}
