//! The static Mars Lab, laid out once from the configuration and the seed: walls, support
//! structures and large rocks; location-type regions; UV powder patches; small rocks; the ground
//! colour; the a-priori occupancy grid.

use hal::{FeatureLevels, Level, OccupancyGrid};
use rand::seq::SliceRandom;
use rand::Rng;

use crate::config::SimConfig;
use crate::error::SimError;
use crate::geom::{self, P2};
use crate::kinds::{LocationType, RockKind};
use crate::random::{categorical, stream, uniform};
use crate::rocks::{self, Rock, RockFeatures, RockId};
use crate::texture::{fbm, CoarseField};

/// What a static obstacle is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ObstacleKind {
    /// A wall of the arena.
    Wall,
    /// A support structure (pillar, stand).
    Support,
    /// A rock too large to drive over.
    LargeRock,
}

/// A static obstacle: a convex polygon, also a fixed rapier collider.
#[derive(Debug, Clone, PartialEq)]
pub struct Obstacle {
    /// What it is.
    pub kind: ObstacleKind,
    /// Convex outline, world frame, counter-clockwise, metres.
    pub outline_m: Vec<(f64, f64)>,
}

/// The location type of every cell of a grid over the arena, origin at the world origin.
#[derive(Debug, Clone, PartialEq)]
pub struct LocationGrid {
    /// Cell size, metres.
    pub resolution_m: f64,
    /// Columns (along x).
    pub width: usize,
    /// Rows (along y), row 0 at y = 0.
    pub height: usize,
    /// Row-major location types.
    pub cells: Vec<LocationType>,
    /// `1 / resolution_m`, for fast lookups.
    inv_resolution: f64,
}

impl LocationGrid {
    /// The cell index of a world point on the grid.
    #[inline]
    pub(crate) fn index_of(&self, x_m: f64, y_m: f64) -> Option<usize> {
        let col = (x_m * self.inv_resolution).floor();
        let row = (y_m * self.inv_resolution).floor();
        if !(col >= 0.0 && row >= 0.0) {
            return None;
        }
        let (col, row) = (col as usize, row as usize);
        (col < self.width && row < self.height).then(|| row * self.width + col)
    }

    /// The location type at a world point, `None` outside the arena.
    pub fn at(&self, x_m: f64, y_m: f64) -> Option<LocationType> {
        self.index_of(x_m, y_m)
            .and_then(|i| self.cells.get(i).copied())
    }

    /// The fraction of the arena covered by each type, in [`LocationType::ALL`] order.
    pub fn fractions(&self) -> [f64; 3] {
        let mut counts = [0usize; 3];
        for c in &self.cells {
            counts[c.index()] += 1;
        }
        let n = self.cells.len().max(1) as f64;
        counts.map(|k| k as f64 / n)
    }
}

/// The UV-reflective powder at a point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PowderSample {
    /// The level (the network's `B`).
    pub level: Level,
    /// Quantity, 0 to 1 (the share of `max_coverage` covered by grains).
    pub quantity: f64,
}

/// Powder patches: a level and quantity per patch and location type.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct PowderMap {
    inv_patch: f64,
    cols: usize,
    rows: usize,
    samples: Vec<[PowderSample; 3]>,
}

impl PowderMap {
    #[inline]
    pub(crate) fn at(&self, x_m: f64, y_m: f64, location: LocationType) -> Option<PowderSample> {
        let col = (x_m * self.inv_patch).floor();
        let row = (y_m * self.inv_patch).floor();
        if !(col >= 0.0 && row >= 0.0) {
            return None;
        }
        let (col, row) = (col as usize, row as usize);
        if col >= self.cols || row >= self.rows {
            return None;
        }
        self.samples
            .get(row * self.cols + col)
            .map(|s| s[location.index()])
    }
}

/// Rocks binned on a coarse grid for footprint queries.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct RockIndex {
    bin_m: f64,
    cols: usize,
    rows: usize,
    bins: Vec<Vec<u32>>,
}

impl RockIndex {
    fn new(width_m: f64, height_m: f64, bin_m: f64) -> Self {
        let cols = (width_m / bin_m).ceil().max(1.0) as usize;
        let rows = (height_m / bin_m).ceil().max(1.0) as usize;
        Self {
            bin_m,
            cols,
            rows,
            bins: vec![Vec::new(); cols * rows],
        }
    }

    fn bin_range(&self, lo: f64, hi: f64, n: usize) -> (usize, usize) {
        let a = (lo / self.bin_m).floor().max(0.0) as usize;
        let b = ((hi / self.bin_m).floor().max(0.0) as usize).min(n.saturating_sub(1));
        (a.min(n.saturating_sub(1)), b)
    }

    fn insert(&mut self, id: u32, x: f64, y: f64) {
        let (c, _) = self.bin_range(x, x, self.cols);
        let (r, _) = self.bin_range(y, y, self.rows);
        if let Some(bin) = self.bins.get_mut(r * self.cols + c) {
            bin.push(id);
        }
    }

    /// Ids of the rocks whose centre lies in a bin touching the box, each once, ascending.
    pub(crate) fn query(&self, min_x: f64, min_y: f64, max_x: f64, max_y: f64) -> Vec<u32> {
        let (c0, c1) = self.bin_range(min_x, max_x, self.cols);
        let (r0, r1) = self.bin_range(min_y, max_y, self.rows);
        let mut ids = Vec::new();
        for r in r0..=r1 {
            for c in c0..=c1 {
                if let Some(bin) = self.bins.get(r * self.cols + c) {
                    ids.extend_from_slice(bin);
                }
            }
        }
        ids.sort_unstable();
        ids
    }
}

/// The whole static lab.
#[derive(Debug, Clone)]
pub(crate) struct Layout {
    pub(crate) width_m: f64,
    pub(crate) height_m: f64,
    pub(crate) obstacles: Vec<Obstacle>,
    pub(crate) locations: LocationGrid,
    pub(crate) powder: PowderMap,
    pub(crate) rocks: Vec<Rock>,
    pub(crate) rock_index: RockIndex,
    /// Ground albedo on the location grid, RGB, after smoothing the region boundaries.
    pub(crate) ground: Vec<[f32; 3]>,
    pub(crate) occupancy: OccupancyGrid,
    /// Largest rock radius (bounds footprint queries).
    pub(crate) max_rock_radius_m: f64,
}

/// Bin size of the rock index, metres.
const ROCK_BIN_M: f64 = 0.1;

impl Layout {
    pub(crate) fn build(config: &SimConfig, seed: u64) -> Result<Self, SimError> {
        let (w, h) = (config.arena.width_m, config.arena.height_m);
        let obstacles = place_obstacles(config, seed)?;
        let locations = lay_out_regions(config, seed);
        let powder = lay_powder(config, seed);
        let ground = ground_colours(config, &locations, seed);
        let occupancy = rasterise_occupancy(config, &obstacles)?;
        let mut rock_index = RockIndex::new(w, h, ROCK_BIN_M);
        let rocks = place_rocks(config, seed, &obstacles, &locations, &mut rock_index);
        let max_rock_radius_m = rocks.iter().map(|r| r.radius_m).fold(0.0, f64::max);
        Ok(Self {
            width_m: w,
            height_m: h,
            obstacles,
            locations,
            powder,
            rocks,
            rock_index,
            ground,
            occupancy,
            max_rock_radius_m,
        })
    }

    /// Bilinear ground albedo at a world point (clamped to the arena).
    #[inline]
    pub(crate) fn ground_albedo(&self, x_m: f64, y_m: f64) -> [f32; 3] {
        let g = &self.locations;
        let fx = (x_m * g.inv_resolution - 0.5).clamp(0.0, (g.width - 1) as f64);
        let fy = (y_m * g.inv_resolution - 0.5).clamp(0.0, (g.height - 1) as f64);
        let (ix, iy) = (fx as usize, fy as usize);
        let (ix1, iy1) = ((ix + 1).min(g.width - 1), (iy + 1).min(g.height - 1));
        let (tx, ty) = ((fx - ix as f64) as f32, (fy - iy as f64) as f32);
        let at = |c: usize, r: usize| {
            self.ground
                .get(r * g.width + c)
                .copied()
                .unwrap_or([0.5; 3])
        };
        let (a, b, c, d) = (at(ix, iy), at(ix1, iy), at(ix, iy1), at(ix1, iy1));
        let mut out = [0f32; 3];
        for k in 0..3 {
            let top = a[k] + (b[k] - a[k]) * tx;
            let bottom = c[k] + (d[k] - c[k]) * tx;
            out[k] = top + (bottom - top) * ty;
        }
        out
    }
}

fn place_obstacles(config: &SimConfig, seed: u64) -> Result<Vec<Obstacle>, SimError> {
    let (w, h, t) = (
        config.arena.width_m,
        config.arena.height_m,
        config.arena.wall_thickness_m,
    );
    if 2.0 * t >= w.min(h) {
        return Err(SimError::Layout(format!(
            "walls {t} m thick leave no room in a {w} m x {h} m arena"
        )));
    }
    let rect = |x0: f64, y0: f64, x1: f64, y1: f64| {
        geom::rectangle(
            ((x0 + x1) / 2.0, (y0 + y1) / 2.0),
            (x1 - x0) / 2.0,
            (y1 - y0) / 2.0,
            0.0,
        )
    };
    let mut obstacles = vec![
        Obstacle {
            kind: ObstacleKind::Wall,
            outline_m: rect(0.0, 0.0, w, t),
        },
        Obstacle {
            kind: ObstacleKind::Wall,
            outline_m: rect(0.0, h - t, w, h),
        },
        Obstacle {
            kind: ObstacleKind::Wall,
            outline_m: rect(0.0, t, t, h - t),
        },
        Obstacle {
            kind: ObstacleKind::Wall,
            outline_m: rect(w - t, t, w, h - t),
        },
    ];
    for (i, s) in config.obstacles.supports.iter().enumerate() {
        let (hx, hy) = (s.size_x_m / 2.0, s.size_y_m / 2.0);
        if s.x_m - hx < 0.0 || s.x_m + hx > w || s.y_m - hy < 0.0 || s.y_m + hy > h {
            return Err(SimError::Layout(format!(
                "obstacles.supports[{i}] at ({}, {}) does not fit in the arena",
                s.x_m, s.y_m
            )));
        }
        obstacles.push(Obstacle {
            kind: ObstacleKind::Support,
            outline_m: geom::rectangle((s.x_m, s.y_m), hx, hy, 0.0),
        });
    }
    let mut rng = stream(seed, "obstacles");
    let o = &config.obstacles;
    for k in 0..o.large_rocks {
        let mut placed = false;
        for _ in 0..2000 {
            let r = uniform(&mut rng, o.large_rock_radius_m);
            let margin = t + r + o.clearance_m;
            if 2.0 * margin >= w || 2.0 * margin >= h {
                break;
            }
            let c = (
                rng.random_range(margin..w - margin),
                rng.random_range(margin..h - margin),
            );
            let points: Vec<P2> = (0..12)
                .map(|i| {
                    let phi =
                        (i as f64 + rng.random_range(-0.35..0.35)) / 12.0 * std::f64::consts::TAU;
                    let rr = r * rng.random_range(0.7..1.0);
                    (c.0 + rr * phi.cos(), c.1 + rr * phi.sin())
                })
                .collect();
            let hull = geom::convex_hull(&points);
            let clear = obstacles
                .iter()
                .filter(|ob| ob.kind != ObstacleKind::Wall)
                .all(|ob| geom::polygon_distance(&ob.outline_m, &hull) >= o.clearance_m);
            if hull.len() >= 3 && clear {
                obstacles.push(Obstacle {
                    kind: ObstacleKind::LargeRock,
                    outline_m: hull,
                });
                placed = true;
                break;
            }
        }
        if !placed {
            return Err(SimError::Layout(format!(
                "could not place large rock {} of {} with {} m clearance",
                k + 1,
                o.large_rocks,
                o.clearance_m
            )));
        }
    }
    Ok(obstacles)
}

fn lay_out_regions(config: &SimConfig, seed: u64) -> LocationGrid {
    let (w, h) = (config.arena.width_m, config.arena.height_m);
    let r = &config.regions;
    let mut rng = stream(seed, "regions");
    let sites: Vec<P2> = (0..r.count)
        .map(|_| (rng.random::<f64>() * w, rng.random::<f64>() * h))
        .collect();
    let mut types: Vec<LocationType> = (0..r.count).map(|i| LocationType::ALL[i % 3]).collect();
    types.shuffle(&mut rng);
    let warp_seed: u64 = rng.random();
    let field = |seed: u64| CoarseField::new(w, h, 0.1, |x, y| 2.0 * fbm(x, y, 1.2, 3, seed) - 1.0);
    let (warp_x, warp_y) = (field(warp_seed), field(warp_seed ^ 0xABCD));
    let width = (w / r.grid_m).ceil() as usize;
    let height = (h / r.grid_m).ceil() as usize;
    let mut cells = Vec::with_capacity(width * height);
    for row in 0..height {
        for col in 0..width {
            let x = (col as f64 + 0.5) * r.grid_m;
            let y = (row as f64 + 0.5) * r.grid_m;
            let wx = x + r.boundary_warp_m * warp_x.at(x, y);
            let wy = y + r.boundary_warp_m * warp_y.at(x, y);
            let nearest = sites
                .iter()
                .enumerate()
                .map(|(i, s)| (i, (s.0 - wx).powi(2) + (s.1 - wy).powi(2)))
                .fold(
                    (0, f64::INFINITY),
                    |best, cur| if cur.1 < best.1 { cur } else { best },
                )
                .0;
            cells.push(types.get(nearest).copied().unwrap_or(LocationType::Desert));
        }
    }
    LocationGrid {
        resolution_m: r.grid_m,
        width,
        height,
        cells,
        inv_resolution: 1.0 / r.grid_m,
    }
}

fn lay_powder(config: &SimConfig, seed: u64) -> PowderMap {
    let p = &config.powder;
    let cols = (config.arena.width_m / p.patch_m).ceil().max(1.0) as usize;
    let rows = (config.arena.height_m / p.patch_m).ceil().max(1.0) as usize;
    let mut rng = stream(seed, "powder");
    let samples = (0..cols * rows)
        .map(|_| {
            LocationType::ALL.map(|location| {
                let weights = config.locations.get(location).powder;
                let level = Level::ALL[categorical(&mut rng, &weights)];
                let quantity = uniform(&mut rng, p.quantity_ranges[level.index()]);
                PowderSample { level, quantity }
            })
        })
        .collect();
    PowderMap {
        inv_patch: 1.0 / p.patch_m,
        cols,
        rows,
        samples,
    }
}

fn ground_colours(config: &SimConfig, grid: &LocationGrid, seed: u64) -> Vec<[f32; 3]> {
    let mut rng = stream(seed, "ground");
    let (s1, s2): (u64, u64) = (rng.random(), rng.random());
    let (w, h) = (config.arena.width_m, config.arena.height_m);
    let light_field = CoarseField::new(w, h, 0.05, |x, y| fbm(x, y, 0.8, 3, s1) - 0.5);
    let warm_field = CoarseField::new(w, h, 0.1, |x, y| fbm(x, y, 1.5, 2, s2) - 0.5);
    let mut colours: Vec<[f32; 3]> = Vec::with_capacity(grid.cells.len());
    for row in 0..grid.height {
        for col in 0..grid.width {
            let x = (col as f64 + 0.5) * grid.resolution_m;
            let y = (row as f64 + 0.5) * grid.resolution_m;
            let location = grid.cells[row * grid.width + col];
            let base = config.locations.get(location).ground_rgb;
            // Low-frequency brightness and warmth variation, as on a raked sand floor.
            let light = 1.0 + 0.16 * light_field.at(x, y);
            let warm = 0.06 * warm_field.at(x, y);
            colours.push([
                (base[0] * light * (1.0 + warm)) as f32,
                (base[1] * light) as f32,
                (base[2] * light * (1.0 - warm)) as f32,
            ]);
        }
    }
    // Soften region boundaries over about 10 cm (two separable box passes of radius 2 cells).
    for _ in 0..2 {
        colours = box_blur(&colours, grid.width, grid.height, 2);
    }
    colours
}

fn box_blur(src: &[[f32; 3]], w: usize, h: usize, r: usize) -> Vec<[f32; 3]> {
    let mut tmp = vec![[0f32; 3]; src.len()];
    for row in 0..h {
        for col in 0..w {
            let (a, b) = (col.saturating_sub(r), (col + r).min(w - 1));
            let mut acc = [0f32; 3];
            for c in a..=b {
                let p = src[row * w + c];
                for k in 0..3 {
                    acc[k] += p[k];
                }
            }
            let n = (b - a + 1) as f32;
            tmp[row * w + col] = acc.map(|v| v / n);
        }
    }
    let mut out = vec![[0f32; 3]; src.len()];
    for row in 0..h {
        let (a, b) = (row.saturating_sub(r), (row + r).min(h - 1));
        for col in 0..w {
            let mut acc = [0f32; 3];
            for rr in a..=b {
                let p = tmp[rr * w + col];
                for k in 0..3 {
                    acc[k] += p[k];
                }
            }
            let n = (b - a + 1) as f32;
            out[row * w + col] = acc.map(|v| v / n);
        }
    }
    out
}

fn rasterise_occupancy(
    config: &SimConfig,
    obstacles: &[Obstacle],
) -> Result<OccupancyGrid, SimError> {
    let res = config.obstacles.occupancy_resolution_m;
    let width = (config.arena.width_m / res).ceil() as usize;
    let height = (config.arena.height_m / res).ceil() as usize;
    let mut occupied = vec![false; width * height];
    let half_diagonal = res * std::f64::consts::FRAC_1_SQRT_2;
    for o in obstacles {
        let (x0, y0, x1, y1) = geom::bounds(&o.outline_m);
        let c0 = ((x0 - res) / res).floor().max(0.0) as usize;
        let r0 = ((y0 - res) / res).floor().max(0.0) as usize;
        let c1 = (((x1 + res) / res).ceil() as usize).min(width);
        let r1 = (((y1 + res) / res).ceil() as usize).min(height);
        for row in r0..r1 {
            for col in c0..c1 {
                let centre = ((col as f64 + 0.5) * res, (row as f64 + 0.5) * res);
                // Conservative: a cell is occupied when any part of it may touch the obstacle.
                if geom::point_distance(&o.outline_m, centre) <= half_diagonal {
                    occupied[row * width + col] = true;
                }
            }
        }
    }
    OccupancyGrid::new(res, 0.0, 0.0, width, height, occupied)
        .map_err(|e| SimError::Layout(format!("occupancy grid: {e}")))
}

fn level_value<R: Rng + ?Sized>(
    rng: &mut R,
    ranges: &[[f64; 2]; 3],
    level: Level,
    log: bool,
) -> f64 {
    let [lo, hi] = ranges[level.index()];
    if log && lo > 0.0 {
        (lo.ln() + (hi.ln() - lo.ln()) * rng.random::<f64>()).exp()
    } else {
        lo + (hi - lo) * rng.random::<f64>()
    }
}

fn luma(rgb: [f64; 3]) -> f64 {
    0.299 * rgb[0] + 0.587 * rgb[1] + 0.114 * rgb[2]
}

fn place_rocks(
    config: &SimConfig,
    seed: u64,
    obstacles: &[Obstacle],
    locations: &LocationGrid,
    index: &mut RockIndex,
) -> Vec<Rock> {
    let k = &config.rocks;
    let (w, h) = (config.arena.width_m, config.arena.height_m);
    let mut rng = stream(seed, "rocks");
    let target = (k.density_per_m2 * w * h).round() as usize;
    let (nx, ny) = ((w / k.grid_m).floor() as u64, (h / k.grid_m).floor() as u64);
    let mut rocks: Vec<Rock> = Vec::with_capacity(target);
    let mut attempts = 0usize;
    while rocks.len() < target && attempts < 4 * target + 100 {
        attempts += 1;
        let centre = (
            (rng.random_range(0..nx.max(1)) as f64 + 0.5) * k.grid_m,
            (rng.random_range(0..ny.max(1)) as f64 + 0.5) * k.grid_m,
        );
        let Some(location) = locations.at(centre.0, centre.1) else {
            continue;
        };
        let kind = RockKind::ALL[categorical(
            &mut rng,
            &config.locations.get(location).rock_kinds.as_array(),
        )];
        let model = config.kinds.get(kind);
        let levels = FeatureLevels {
            circularity: Level::ALL[categorical(&mut rng, &model.circularity)],
            size: Level::ALL[categorical(&mut rng, &model.size)],
            colour: Level::ALL[categorical(&mut rng, &model.colour)],
        };
        let features = RockFeatures {
            circularity: level_value(&mut rng, &k.circularity_ranges, levels.circularity, false),
            area_m2: level_value(&mut rng, &k.size_ranges_m2, levels.size, true),
            colour: level_value(&mut rng, &k.colour_ranges, levels.colour, false),
        };
        let local = rocks::outline(&mut rng, features.circularity, features.area_m2);
        let radius_m = local.iter().map(|p| p.0.hypot(p.1)).fold(0.0, f64::max);
        // Reject rocks that touch an obstacle or overlap another rock (bounding circles).
        let near = index.query(
            centre.0 - radius_m - 0.1,
            centre.1 - radius_m - 0.1,
            centre.0 + radius_m + 0.1,
            centre.1 + radius_m + 0.1,
        );
        let overlaps = near.iter().any(|&j| {
            rocks.get(j as usize).is_some_and(|o| {
                (o.centre_m.0 - centre.0).hypot(o.centre_m.1 - centre.1)
                    < o.radius_m + radius_m + k.min_gap_m
            })
        });
        if overlaps
            || obstacles
                .iter()
                .any(|o| geom::point_distance(&o.outline_m, centre) < radius_m + 0.01)
        {
            continue;
        }
        let tint = model.tint;
        let tint_luma = luma(tint).max(1e-9);
        let albedo_rgb = tint.map(|t| (features.colour * t / tint_luma).clamp(0.0, 1.0));
        let outline_m: Vec<P2> = local
            .iter()
            .map(|p| (p.0 + centre.0, p.1 + centre.1))
            .collect();
        let radial = rocks::radial_profile(&outline_m, centre);
        let mean_radius = (features.area_m2 / std::f64::consts::PI).sqrt();
        let id = rocks.len() as u32;
        index.insert(id, centre.0, centre.1);
        rocks.push(Rock {
            id: RockId(id),
            kind,
            location,
            centre_m: centre,
            outline_m,
            radius_m,
            features,
            levels,
            albedo_rgb,
            height_m: config.lighting.rock_height_ratio * mean_radius,
            valuable: false,
            grain: model.grain,
            radial,
        });
    }
    let valuable = (k.valuable_fraction * rocks.len() as f64).round() as usize;
    let mut order: Vec<usize> = (0..rocks.len()).collect();
    order.shuffle(&mut rng);
    for &i in order.iter().take(valuable) {
        if let Some(r) = rocks.get_mut(i) {
            r.valuable = true;
        }
    }
    rocks
}
