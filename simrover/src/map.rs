//! A top-down picture of the whole lab, for people: location regions, a square per powder patch
//! sized by its level, obstacles, rocks coloured by kind (valuable ones ringed in yellow), the rover and its
//! camera footprint.

use hal::{ArmCamera, Level};
use image::{Rgb, RgbImage};

use crate::geom::{self, P2};
use crate::kinds::{LocationType, RockKind};
use crate::lab::MarsLab;
use crate::world::ObstacleKind;

/// Colour of a location type's region on the map.
pub fn location_colour(location: LocationType) -> [u8; 3] {
    match location {
        LocationType::Desert => [226, 200, 142],
        LocationType::Volcanic => [158, 146, 158],
        LocationType::Riverbed => [150, 192, 204],
    }
}

/// Colour of the powder markers on the map.
pub const POWDER_COLOUR: [u8; 3] = [40, 70, 255];

/// Colour of a rock kind on the map.
pub fn rock_colour(kind: RockKind) -> [u8; 3] {
    match kind {
        RockKind::Sandstone => [214, 120, 30],
        RockKind::Basalt => [25, 25, 25],
        RockKind::Conglomerate => [110, 70, 40],
        RockKind::Quartz => [255, 255, 255],
        RockKind::Scoria => [170, 50, 140],
    }
}

/// Colour of an obstacle kind on the map (untraversable areas are red, walls dark grey).
pub fn obstacle_colour(kind: ObstacleKind) -> [u8; 3] {
    match kind {
        ObstacleKind::Wall => [60, 60, 60],
        ObstacleKind::Support => [150, 25, 25],
        ObstacleKind::LargeRock => [205, 45, 35],
    }
}

/// Colour of the camera footprint: blue with the lamp off, yellow with it on (as in the paper's
/// example-path figure).
pub fn footprint_colour(uv_on: bool) -> [u8; 3] {
    if uv_on {
        [250, 210, 0]
    } else {
        [20, 70, 255]
    }
}

/// Map pixel of a world point for a lab map of `px_per_m` (image rows grow downwards, world y
/// upwards).
pub fn world_to_map_px(lab: &MarsLab, px_per_m: f64, x_m: f64, y_m: f64) -> (f64, f64) {
    let s = clamp_scale(px_per_m);
    (x_m * s, (lab.arena_m().1 - y_m) * s)
}

fn clamp_scale(px_per_m: f64) -> f64 {
    if px_per_m.is_finite() {
        px_per_m.clamp(5.0, 400.0)
    } else {
        100.0
    }
}

fn blend(a: [u8; 3], b: [u8; 3], t: f64) -> [u8; 3] {
    let mut out = [0u8; 3];
    for k in 0..3 {
        out[k] = (f64::from(a[k]) * (1.0 - t) + f64::from(b[k]) * t).round() as u8;
    }
    out
}

fn put(img: &mut RgbImage, u: i64, v: i64, c: [u8; 3]) {
    if u >= 0 && v >= 0 && (u as u32) < img.width() && (v as u32) < img.height() {
        img.put_pixel(u as u32, v as u32, Rgb(c));
    }
}

fn line(img: &mut RgbImage, a: P2, b: P2, c: [u8; 3], thickness: i64) {
    let steps = ((b.0 - a.0).abs().max((b.1 - a.1).abs()).ceil() as usize).max(1);
    for i in 0..=steps {
        let t = i as f64 / steps as f64;
        let (u, v) = (a.0 + (b.0 - a.0) * t, a.1 + (b.1 - a.1) * t);
        for du in 0..thickness {
            for dv in 0..thickness {
                put(img, u.floor() as i64 + du, v.floor() as i64 + dv, c);
            }
        }
    }
}

fn outline(img: &mut RgbImage, poly: &[P2], c: [u8; 3], thickness: i64) {
    for i in 0..poly.len() {
        line(img, poly[i], poly[(i + 1) % poly.len()], c, thickness);
    }
}

fn fill(img: &mut RgbImage, poly: &[P2], c: [u8; 3]) {
    let (w, h) = (img.width(), img.height());
    geom::fill_polygon(poly, w, h, |u, v| img.put_pixel(u, v, Rgb(c)));
}

/// Draws the map (see the module documentation).
pub(crate) fn draw(lab: &MarsLab, px_per_m: f64) -> RgbImage {
    let s = clamp_scale(px_per_m);
    let (aw, ah) = lab.arena_m();
    let (w, h) = (
        (aw * s).ceil().max(1.0) as u32,
        (ah * s).ceil().max(1.0) as u32,
    );
    let mut img = RgbImage::new(w, h);
    let to_px = |p: &P2| world_to_map_px(lab, s, p.0, p.1);
    for v in 0..h {
        for u in 0..w {
            let x = (f64::from(u) + 0.5) / s;
            let y = ah - (f64::from(v) + 0.5) / s;
            let c = match lab.location_at(x, y) {
                Some(location) => location_colour(location),
                None => [0, 0, 0],
            };
            img.put_pixel(u, v, Rgb(c));
        }
    }
    // Powder: a blue square in each patch, larger for more powder (none for little).
    let patch = lab.config().powder.patch_m;
    let (cols, rows) = ((aw / patch).ceil() as usize, (ah / patch).ceil() as usize);
    for row in 0..rows {
        for col in 0..cols {
            let centre = ((col as f64 + 0.5) * patch, (row as f64 + 0.5) * patch);
            let half = match lab.powder_at(centre.0, centre.1).map(|p| p.level) {
                Some(Level::High) => 0.3 * patch,
                Some(Level::Medium) => 0.17 * patch,
                _ => continue,
            };
            let square: Vec<P2> = geom::rectangle(centre, half, half, 0.0)
                .iter()
                .map(to_px)
                .collect();
            let (gw, gh) = (img.width(), img.height());
            geom::fill_polygon(&square, gw, gh, |u, v| {
                let p = img.get_pixel(u, v).0;
                img.put_pixel(u, v, Rgb(blend(p, POWDER_COLOUR, 0.55)));
            });
        }
    }
    for o in lab.obstacles() {
        let poly: Vec<P2> = o.outline_m.iter().map(to_px).collect();
        fill(&mut img, &poly, obstacle_colour(o.kind));
    }
    for rock in lab.rocks() {
        let poly: Vec<P2> = rock.outline_m.iter().map(to_px).collect();
        let c = rock_colour(rock.kind);
        fill(&mut img, &poly, c);
        let (cu, cv) = to_px(&rock.centre_m);
        put(&mut img, cu.floor() as i64, cv.floor() as i64, c);
        if rock.valuable {
            let r = (rock.radius_m * s).max(2.0) + 1.5;
            let ring = geom::rectangle((cu, cv), r, r, 0.0);
            outline(&mut img, &ring, [255, 230, 0], 1);
        }
    }
    let pose = lab.true_pose();
    let body: Vec<P2> = lab.rover_outline(pose).iter().map(to_px).collect();
    fill(&mut img, &body, [255, 255, 255]);
    outline(&mut img, &body, [0, 0, 0], 1);
    let r = &lab.config().rover;
    let nose = hal::body_to_world(pose, r.length_m / 2.0, 0.0);
    line(
        &mut img,
        to_px(&(pose.x_m, pose.y_m)),
        to_px(&nose),
        [0, 0, 0],
        2,
    );
    let cam = lab.model();
    let (fw, fh) = (f64::from(cam.width), f64::from(cam.height));
    let footprint: Vec<P2> = [(0.0, 0.0), (fw, 0.0), (fw, fh), (0.0, fh)]
        .iter()
        .map(|&(u, v)| to_px(&cam.pixel_to_world(pose, u, v)))
        .collect();
    outline(&mut img, &footprint, footprint_colour(lab.uv_on()), 2);
    img
}
