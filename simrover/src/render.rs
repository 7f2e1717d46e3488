//! The arm camera's renderer: a top-down image of the ground patch in the camera footprint only
//! (ground texture, irregular shaded rocks with cast shadows, obstacles, lighting variation,
//! sensor noise; with the UV lamp on, the powder glows blue), and its per-pixel ground truth.

use hal::{CameraModel, Frame, Level, PixelEncoding, Pose2};
use rand::RngCore;

use crate::config::SimConfig;
use crate::geom::{self, P2};
use crate::kinds::LocationType;
use crate::rocks::RockId;
use crate::texture::Tile;
use crate::world::{Layout, ObstacleKind};

/// Label of pixels showing an obstacle (wall, support, large rock) or the world beyond the arena.
pub const OBSTACLE_LABEL: u32 = u32::MAX;

/// Edge of a ground-texture texel, metres: the texture is anchored to the world, not the camera.
const TEXEL_M: f64 = 0.0005;
/// Texel of the coarse grain, metres: not a multiple of `TEXEL_M`, so that the two tiles' periods
/// (25.6 cm and 17.9 cm) do not line up into a visible repeat.
const COARSE_TEXEL_M: f64 = 0.0007;

/// A rock seen in a frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct VisibleRock {
    /// The rock.
    pub id: RockId,
    /// Number of pixels showing it.
    pub pixels: usize,
    /// Whether its whole outline is inside the frame.
    pub whole: bool,
}

/// Ground truth of one rendered frame, for evaluating perception.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameTruth {
    /// Capture time, simulated seconds.
    pub stamp_s: f64,
    /// The rover's true pose at capture.
    pub pose: Pose2,
    /// Whether the UV lamp lit the frame.
    pub uv_on: bool,
    /// Width, pixels.
    pub width: u32,
    /// Height, pixels.
    pub height: u32,
    /// Per pixel, row-major: 0 for ground, `id + 1` for a rock, [`OBSTACLE_LABEL`] for obstacles.
    pub labels: Vec<u32>,
    /// Per pixel: ground in a rock's cast shadow.
    pub shadow: Vec<bool>,
    /// The rocks in the frame, by id.
    pub rocks: Vec<VisibleRock>,
    /// Pixels over each location type, in [`LocationType::ALL`] order.
    pub location_pixels: [usize; 3],
    /// Bare-ground pixels over each powder level, in [`Level::ALL`] order.
    pub powder_pixels: [usize; 3],
    /// Mean powder quantity over bare-ground pixels (0 when there are none).
    pub mean_powder_quantity: f64,
}

impl FrameTruth {
    /// Per pixel: whether it shows a rock.
    pub fn rock_mask(&self) -> Vec<bool> {
        self.labels
            .iter()
            .map(|&l| l != 0 && l != OBSTACLE_LABEL)
            .collect()
    }

    /// The rock under a pixel, if any.
    pub fn rock_at(&self, u: u32, v: u32) -> Option<RockId> {
        if u >= self.width || v >= self.height {
            return None;
        }
        let l = *self
            .labels
            .get(v as usize * self.width as usize + u as usize)?;
        (l != 0 && l != OBSTACLE_LABEL).then(|| RockId(l - 1))
    }

    /// The share of the footprint over each location type.
    pub fn location_fractions(&self) -> [f64; 3] {
        let n: usize = self.location_pixels.iter().sum();
        self.location_pixels.map(|k| k as f64 / n.max(1) as f64)
    }

    /// The location type covering most of the footprint.
    pub fn dominant_location(&self) -> Option<LocationType> {
        argmax(&self.location_pixels).and_then(LocationType::from_index)
    }

    /// The powder level covering most of the visible ground.
    pub fn dominant_powder_level(&self) -> Option<Level> {
        argmax(&self.powder_pixels).and_then(Level::from_index)
    }

    /// A picture of the labels: rocks white, shadows dark grey, obstacles light grey, ground
    /// black.
    pub fn mask_image(&self) -> image::GrayImage {
        let mut img = image::GrayImage::new(self.width, self.height);
        for (i, p) in img.pixels_mut().enumerate() {
            let label = self.labels.get(i).copied().unwrap_or(0);
            p.0[0] = match label {
                0 if self.shadow.get(i).copied().unwrap_or(false) => 70,
                0 => 0,
                OBSTACLE_LABEL => 150,
                _ => 255,
            };
        }
        img
    }
}

fn argmax(counts: &[usize; 3]) -> Option<usize> {
    if counts.iter().all(|&c| c == 0) {
        return None;
    }
    let mut best = 0;
    for i in 1..3 {
        if counts[i] > counts[best] {
            best = i;
        }
    }
    Some(best)
}

/// The precomputed textures.
#[derive(Debug, Clone)]
pub(crate) struct Renderer {
    grain_fine: Tile,
    grain_coarse: Tile,
    rock_grain: Tile,
    powder: Tile,
}

impl Renderer {
    pub(crate) fn new(seed: u64) -> Self {
        Self {
            grain_fine: Tile::noise(512, 64, 3, 0.03, seed ^ 0x11),
            grain_coarse: Tile::noise(256, 8, 3, 0.0, seed ^ 0x22),
            rock_grain: Tile::noise(256, 32, 3, 0.01, seed ^ 0x33),
            powder: Tile::uniform(256, seed ^ 0x44),
        }
    }

    /// Renders the frame the camera sees from `pose` (the rover's true pose): the ground, the
    /// obstacles, the rocks' cast shadows and then the rocks, then the frame's exposure and the
    /// sensor's noise.
    pub(crate) fn render(
        &self,
        layout: &Layout,
        config: &SimConfig,
        camera: &CameraModel,
        view: View,
        rng: &mut dyn RngCore,
    ) -> Result<(Frame, FrameTruth), hal::HalError> {
        let (w, h) = (camera.width, camera.height);
        let pose = view.pose;
        let p00 = camera.pixel_to_world(pose, 0.5, 0.5);
        let p10 = camera.pixel_to_world(pose, 1.5, 0.5);
        let p01 = camera.pixel_to_world(pose, 0.5, 1.5);
        let px = Pixels {
            w,
            h,
            p00,
            du: (p10.0 - p00.0, p10.1 - p00.1),
            dv: (p01.0 - p00.0, p01.1 - p00.1),
        };
        let mut canvas = Canvas::new(w as usize * h as usize);
        self.paint_ground(&mut canvas, &px, layout, config.powder.max_coverage);

        // Footprint bounds in the world, grown by the largest rock and its shadow.
        let corners = [
            px.world(-0.5, -0.5),
            px.world(f64::from(w) - 0.5, -0.5),
            px.world(-0.5, f64::from(h) - 0.5),
            px.world(f64::from(w) - 0.5, f64::from(h) - 0.5),
        ];
        let (mut x0, mut y0, mut x1, mut y1) = geom::bounds(&corners);
        let light = Light::of(&config.lighting);
        let grow = layout.max_rock_radius_m
            * (1.0 + config.lighting.rock_height_ratio * light.shadow_per_height);
        x0 -= grow;
        y0 -= grow;
        x1 += grow;
        y1 += grow;
        let to_px = |p: &P2| camera.world_to_pixel(pose, p.0, p.1);
        paint_obstacles(&mut canvas, &px, layout, (x0, y0, x1, y1), &to_px);
        let candidates = layout.rock_index.query(x0, y0, x1, y1);
        // Cast shadows first, then the rocks over them.
        paint_shadows(&mut canvas, &px, layout, &candidates, &light, &to_px);
        let rocks_seen = self.paint_rocks(&mut canvas, &px, layout, &candidates, &light, &to_px);
        let data = expose(&canvas, &px, config, view.uv_on, rng);
        let frame = Frame::new(view.stamp_s, w, h, PixelEncoding::Rgb8, data)?;
        Ok((frame, canvas.truth(view, w, h, rocks_seen)))
    }

    /// Ground: albedo from the smoothed region colours and world-anchored grain; powder.
    fn paint_ground(&self, c: &mut Canvas, px: &Pixels, layout: &Layout, coverage: f64) {
        for v in 0..px.h {
            for u in 0..px.w {
                let i = px.index(u, v);
                let (x, y) = px.world(f64::from(u), f64::from(v));
                let (tx, ty) = texel(x, y, INV_TEXEL);
                let (cx, cy) = texel(x, y, INV_COARSE);
                match layout.locations.at(x, y) {
                    Some(location) => {
                        c.location_pixels[location.index()] += 1;
                        let base = layout.ground_albedo(x, y);
                        let g = 1.0
                            + 0.12 * self.grain_fine.at(tx, ty)
                            + 0.08 * self.grain_coarse.at(cx, cy);
                        c.albedo[i] = base.map(|c| c * g);
                        if let Some(p) = layout.powder.at(x, y, location) {
                            c.powder_level[i] = p.level.index() as u8;
                            c.powder_quantity[i] = p.quantity as f32;
                            let grain = self.powder.at(tx, ty);
                            if f64::from(grain) < p.quantity * coverage {
                                c.glow[i] = 0.7 + 0.3 * (grain / (coverage as f32).max(1e-3));
                            }
                        }
                    }
                    None => {
                        c.albedo[i] = [0.18, 0.18, 0.19];
                        c.labels[i] = OBSTACLE_LABEL;
                    }
                }
            }
        }
    }

    /// The rocks over the ground and shadows, shaded as domes; the rocks the frame shows.
    fn paint_rocks(
        &self,
        c: &mut Canvas,
        px: &Pixels,
        layout: &Layout,
        candidates: &[u32],
        light: &Light,
        to_px: &dyn Fn(&P2) -> P2,
    ) -> Vec<VisibleRock> {
        let (w, h) = (px.w, px.h);
        let (ambient, dir) = (light.ambient, light.dir);
        let flat = ambient + (1.0 - ambient) * dir.2;
        let mut rocks_seen = Vec::new();
        for &id in candidates {
            let Some(rock) = layout.rocks.get(id as usize) else {
                continue;
            };
            let poly: Vec<P2> = rock.outline_m.iter().map(to_px).collect();
            let whole = poly.iter().all(|&(pu, pv)| {
                pu >= 0.0 && pv >= 0.0 && pu <= f64::from(w) && pv <= f64::from(h)
            });
            let mut pixels = 0usize;
            let offset = i64::from(id) * 131;
            geom::fill_polygon(&poly, w, h, |u, v| {
                let i = px.index(u, v);
                if c.labels[i] == OBSTACLE_LABEL {
                    return;
                }
                let (x, y) = px.world(f64::from(u), f64::from(v));
                let (dx, dy) = (x - rock.centre_m.0, y - rock.centre_m.1);
                let dist = dx.hypot(dy);
                let rho = if dist > 0.0 {
                    (dist / rock.radius_towards(dy.atan2(dx)).max(1e-6)).min(1.0)
                } else {
                    0.0
                };
                // A dome-like surface: the normal tilts outwards towards the outline.
                let tilt = 1.3 * rho;
                let (nx, ny) = if dist > 0.0 {
                    (dx / dist * tilt, dy / dist * tilt)
                } else {
                    (0.0, 0.0)
                };
                let norm = (nx * nx + ny * ny + 1.0).sqrt();
                let ndotl = ((nx * dir.0 + ny * dir.1 + dir.2) / norm).max(0.0);
                let s = (ambient + (1.0 - ambient) * ndotl) / flat;
                let (tx, ty) = texel(x, y, INV_TEXEL);
                let g = 1.0 + rock.grain as f32 * self.rock_grain.at(tx + offset, ty - offset);
                c.albedo[i] = rock.albedo_rgb.map(|c| c as f32 * g);
                c.shade[i] = s as f32;
                c.shadow[i] = false;
                c.glow[i] = 0.0;
                c.labels[i] = id + 1;
                pixels += 1;
            });
            if pixels > 0 {
                rocks_seen.push(VisibleRock {
                    id: RockId(id),
                    pixels,
                    whole,
                });
            }
        }
        rocks_seen
    }
}

const INV_TEXEL: f64 = 1.0 / TEXEL_M;
const INV_COARSE: f64 = 1.0 / COARSE_TEXEL_M;

/// The texel of a world point on a grid of `inv` texels per metre.
fn texel(x: f64, y: f64, inv: f64) -> (i64, i64) {
    ((x * inv).floor() as i64, (y * inv).floor() as i64)
}

/// The frame's pixels and where they fall in the world.
struct Pixels {
    w: u32,
    h: u32,
    /// The world point of pixel (0, 0)'s centre, and the steps of one pixel along `u` and `v`.
    p00: P2,
    du: P2,
    dv: P2,
}

impl Pixels {
    fn world(&self, u: f64, v: f64) -> P2 {
        (
            self.p00.0 + u * self.du.0 + v * self.dv.0,
            self.p00.1 + u * self.du.1 + v * self.dv.1,
        )
    }
    fn index(&self, u: u32, v: u32) -> usize {
        v as usize * self.w as usize + u as usize
    }
}

/// The sun: its direction, how long a shadow a unit of height casts, the ambient share and the
/// shade in a shadow.
struct Light {
    dir: (f64, f64, f64),
    elevation_rad: f64,
    shadow_per_height: f64,
    ambient: f64,
    shadow_factor: f64,
}

impl Light {
    fn of(l: &crate::config::LightingConfig) -> Self {
        let (az, el) = (l.azimuth_deg.to_radians(), l.elevation_deg.to_radians());
        Self {
            dir: (az.cos() * el.cos(), az.sin() * el.cos(), el.sin()),
            elevation_rad: el,
            shadow_per_height: 1.0 / el.tan(),
            ambient: l.ambient,
            shadow_factor: l.shadow_factor,
        }
    }
}

/// What the passes paint, per pixel, before the frame is exposed.
struct Canvas {
    albedo: Vec<[f32; 3]>,
    shade: Vec<f32>,
    glow: Vec<f32>,
    labels: Vec<u32>,
    shadow: Vec<bool>,
    location_pixels: [usize; 3],
    powder_level: Vec<u8>,
    powder_quantity: Vec<f32>,
}

impl Canvas {
    fn new(n: usize) -> Self {
        Self {
            albedo: vec![[0f32; 3]; n],
            shade: vec![1f32; n],
            glow: vec![0f32; n],
            labels: vec![0u32; n],
            shadow: vec![false; n],
            location_pixels: [0usize; 3],
            powder_level: vec![u8::MAX; n],
            powder_quantity: vec![0f32; n],
        }
    }

    /// The frame's ground truth: labels, shadows, the rocks seen, and the location types and
    /// powder of the bare ground in view.
    fn truth(self, view: View, w: u32, h: u32, rocks: Vec<VisibleRock>) -> FrameTruth {
        let mut powder_pixels = [0usize; 3];
        let mut quantity_sum = 0.0f64;
        for i in 0..self.labels.len() {
            if self.labels[i] == 0 && self.powder_level[i] < 3 {
                powder_pixels[self.powder_level[i] as usize] += 1;
                quantity_sum += f64::from(self.powder_quantity[i]);
            }
        }
        let ground_pixels: usize = powder_pixels.iter().sum();
        FrameTruth {
            stamp_s: view.stamp_s,
            pose: view.pose,
            uv_on: view.uv_on,
            width: w,
            height: h,
            labels: self.labels,
            shadow: self.shadow,
            rocks,
            location_pixels: self.location_pixels,
            powder_pixels,
            mean_powder_quantity: if ground_pixels > 0 {
                quantity_sum / ground_pixels as f64
            } else {
                0.0
            },
        }
    }
}

/// Obstacles in the footprint's bounds, flat-topped.
fn paint_obstacles(
    c: &mut Canvas,
    px: &Pixels,
    layout: &Layout,
    (x0, y0, x1, y1): (f64, f64, f64, f64),
    to_px: &dyn Fn(&P2) -> P2,
) {
    for o in &layout.obstacles {
        let (ox0, oy0, ox1, oy1) = geom::bounds(&o.outline_m);
        if ox1 < x0 || ox0 > x1 || oy1 < y0 || oy0 > y1 {
            continue;
        }
        let colour = match o.kind {
            ObstacleKind::Wall | ObstacleKind::Support => [0.62, 0.61, 0.58],
            ObstacleKind::LargeRock => [0.36, 0.31, 0.27],
        };
        let poly: Vec<P2> = o.outline_m.iter().map(to_px).collect();
        geom::fill_polygon(&poly, px.w, px.h, |u, v| {
            let i = px.index(u, v);
            c.albedo[i] = colour;
            c.labels[i] = OBSTACLE_LABEL;
            c.glow[i] = 0.0;
        });
    }
}

/// The shadows the rocks cast on the ground (not on obstacles, not twice).
fn paint_shadows(
    c: &mut Canvas,
    px: &Pixels,
    layout: &Layout,
    candidates: &[u32],
    light: &Light,
    to_px: &dyn Fn(&P2) -> P2,
) {
    let el = light.elevation_rad;
    for &id in candidates {
        let Some(rock) = layout.rocks.get(id as usize) else {
            continue;
        };
        let len = rock.height_m * light.shadow_per_height;
        let (ox, oy) = (-light.dir.0 / el.cos() * len, -light.dir.1 / el.cos() * len);
        let mut pts = rock.outline_m.clone();
        pts.extend(rock.outline_m.iter().map(|p| (p.0 + ox, p.1 + oy)));
        let hull: Vec<P2> = geom::convex_hull(&pts).iter().map(to_px).collect();
        geom::fill_polygon(&hull, px.w, px.h, |u, v| {
            let i = px.index(u, v);
            if c.labels[i] == 0 && !c.shadow[i] {
                c.shadow[i] = true;
                c.shade[i] = light.shadow_factor as f32;
            }
        });
    }
}

/// Exposure and lighting variation of this frame, then the sensor: the frame's RGB bytes.
fn expose(
    c: &Canvas,
    px: &Pixels,
    config: &SimConfig,
    uv_on: bool,
    rng: &mut dyn RngCore,
) -> Vec<u8> {
    let (w, h) = (px.w, px.h);
    let l = &config.lighting;
    let gain = 1.0 + l.gain_variation * (2.0 * unit(rng) - 1.0);
    let psi = unit(rng) * std::f64::consts::TAU;
    let gradient = l.gradient * unit(rng);
    let (gx, gy) = (gradient * psi.cos(), gradient * psi.sin());
    let uv = &config.uv;
    let noise_std = config.camera.noise_std as f32;
    let mut data = vec![0u8; c.labels.len() * 3];
    for v in 0..h {
        let nv = f64::from(v) / f64::from(h) - 0.5;
        for u in 0..w {
            let nu = f64::from(u) / f64::from(w) - 0.5;
            let r2 = 2.0 * (nu * nu + nv * nv);
            let illum =
                (gain * (1.0 + 2.0 * (gx * nu + gy * nv)) * (1.0 - l.vignetting * r2)) as f32;
            let i = px.index(u, v);
            let a = c.albedo[i];
            let s = c.shade[i];
            let rgb: [f32; 3] = if uv_on {
                let amb = uv.ambient as f32;
                let mut out = [0f32; 3];
                for k in 0..3 {
                    out[k] = (a[k] * s * amb
                        + a[k] * uv.lamp_rgb[k] as f32
                        + c.glow[i] * uv.glow_rgb[k] as f32)
                        * illum;
                }
                out
            } else {
                let dust = 0.04 * c.glow[i];
                a.map(|c| (c * s + dust) * illum)
            };
            let bits = rng.next_u64();
            for (k, value) in rgb.iter().enumerate() {
                let b = (bits >> (k * 21)) & 0x1F_FFFF;
                // Irwin-Hall of three 7-bit uniforms (mean 190.5, standard deviation 64.0):
                // close to Gaussian, and cheap.
                let sum = (b & 0x7F) + ((b >> 7) & 0x7F) + ((b >> 14) & 0x7F);
                let z = (sum as f32 - 190.5) / 64.0;
                let dn = value * 255.0 + z * noise_std;
                data[i * 3 + k] = dn.round().clamp(0.0, 255.0) as u8;
            }
        }
    }
    data
}

/// What to render: from where, when, and with which light.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct View {
    pub(crate) pose: Pose2,
    pub(crate) stamp_s: f64,
    pub(crate) uv_on: bool,
}

fn unit(rng: &mut dyn RngCore) -> f64 {
    (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64
}
