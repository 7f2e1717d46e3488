//! Setting a mission up: the safety map and lattice of the site, the planning network
//! conditioned on what the rover's camera registers, and the conversions between the lattice,
//! the world and the belief's cells. Fixed for the whole mission.

use hal::{ArmCamera, CameraModel, Frame, OccupancyGrid, Pose2};
use perception::RockSegmenter;

use super::config::MissionConfig;
use super::registry::MapPlacement;
use crate::occupancy::{KeepOut, SafetyMap};
use knowledge::BayesNet;
use studies::mars::{CellIndex, GridPose, MarsConfig, MarsModel, MarsSetting, Motion};

/// Why a mission cannot be set up.
#[derive(Debug, thiserror::Error)]
pub enum MissionError {
    /// A setting that cannot work.
    #[error("mission setting `{key}`: {reason}")]
    Config {
        /// The key.
        key: &'static str,
        /// Why.
        reason: String,
    },
    /// The knowledge network cannot serve the mission.
    #[error(transparent)]
    Model(#[from] studies::mars::MarsModelError),
    /// The planning setting is invalid.
    #[error(transparent)]
    Setting(#[from] studies::mars::ConfigError),
    /// Perception cannot be built.
    #[error(transparent)]
    Perception(#[from] perception::PerceptionError),
}

/// The network with the camera's measured confusion in place of `P(Z_k | F_k)` (feature `k` is
/// the `k`-th child of `R`, its observation that feature's only child), mixed with 3% of uniform.
fn with_camera_confusion(
    network: &BayesNet,
    camera: &super::config::CameraModelConfig,
) -> Result<BayesNet, MissionError> {
    let bad = |reason: String| MissionError::Config {
        key: "camera_model.confusion",
        reason,
    };
    let mut net = network.clone();
    let Some(confusion) = &camera.confusion else {
        return Ok(net);
    };
    for (k, rows) in confusion.iter().enumerate() {
        for (t, row) in rows.iter().enumerate() {
            let sum: f64 = row.iter().sum();
            if row.iter().any(|p| !(p.is_finite() && *p >= 0.0)) || (sum - 1.0).abs() > 0.02 {
                return Err(bad(format!(
                    "feature {k}, true level {t}: {row:?} is not a probability row"
                )));
            }
        }
    }
    let r = net
        .var("R")
        .ok_or_else(|| bad("the network has no rock variable `R`".into()))?;
    let features: Vec<_> = net.children(r).to_vec();
    if features.len() != 3 {
        return Err(bad(format!(
            "the network's `R` has {} feature children; the camera model has 3",
            features.len()
        )));
    }
    for (k, &f) in features.iter().enumerate() {
        let [z] = net.children(f) else {
            return Err(bad(
                "each feature needs exactly one observation child".into()
            ));
        };
        let z = *z;
        if net.card(f) != 3 || net.card(z) != 3 {
            return Err(bad("features and observations need three levels".into()));
        }
        let table: Vec<f64> = confusion[k]
            .iter()
            .flat_map(|row| {
                let sum: f64 = row.iter().sum();
                row.map(|p| 0.97 * p / sum + 0.01)
            })
            .collect();
        net.set_table(z, table)
            .map_err(|e| bad(format!("setting `{}`: {e}", net.variable(z).name)))?;
    }
    Ok(net)
}

/// The network of a registered rock: `P(R | L)` and each `P(F_k | R)` conditioned on the rock
/// being registered, when a rock with features `F` is registered with probability
/// `prod_k d_k(F_k)` (the camera model's `detection`). With `c_k(R) = sum_F P(F_k = F | R)
/// d_k(F)`: `P'(F_k | R) = P(F_k | R) d_k(F_k) / c_k(R)` and `P'(R | L)` proportional to
/// `P(R | L) prod_k c_k(R)`. `P(L)` stays: a mission does not read the type from how many rocks
/// it registers.
fn with_camera_selection(
    mut net: BayesNet,
    camera: &super::config::CameraModelConfig,
) -> Result<BayesNet, MissionError> {
    let bad = |reason: String| MissionError::Config {
        key: "camera_model.detection",
        reason,
    };
    let Some(detection) = &camera.detection else {
        return Ok(net);
    };
    let r = net
        .var("R")
        .ok_or_else(|| bad("the network has no rock variable `R`".into()))?;
    let rock_types = net.card(r);
    let features: Vec<_> = net.children(r).to_vec();
    if features.len() != detection.len() {
        return Err(bad(format!(
            "the network's `R` has {} feature children; the camera model has {}",
            features.len(),
            detection.len()
        )));
    }
    // c[rock type] = prod_k c_k(rock type)
    let mut c = vec![1.0; rock_types];
    for (&f, rates) in features.iter().zip(detection) {
        if net.parents(f) != [r] || net.card(f) != rates.len() {
            return Err(bad(format!(
                "feature `{}` needs `R` as its only parent and {} levels",
                net.variable(f).name,
                rates.len()
            )));
        }
        let mut table = net.cpt(f).table.clone();
        for (row, c) in table.chunks_mut(rates.len()).zip(c.iter_mut()) {
            let ck: f64 = row.iter().zip(rates).map(|(p, d)| p * d).sum();
            if !(ck.is_finite() && ck > 0.0) {
                return Err(bad(format!("rates {rates:?} register no rock")));
            }
            for (p, d) in row.iter_mut().zip(rates) {
                *p *= d / ck;
            }
            *c *= ck;
        }
        net.set_table(f, table)
            .map_err(|e| bad(format!("setting `{}`: {e}", net.variable(f).name)))?;
    }
    let mut table = net.cpt(r).table.clone();
    for row in table.chunks_mut(rock_types) {
        for (p, c) in row.iter_mut().zip(&c) {
            *p *= c;
        }
        let sum: f64 = row.iter().sum();
        row.iter_mut().for_each(|p| *p /= sum);
    }
    net.set_table(r, table)
        .map_err(|e| bad(format!("setting `R`: {e}")))?;
    Ok(net)
}

/// Everything fixed during a mission.
#[derive(Debug)]
pub struct MissionSetup {
    /// The settings.
    pub config: MissionConfig,
    /// The planning setting on the mission's lattice.
    pub setting: MarsSetting,
    /// Where the rover may drive.
    pub safety: SafetyMap,
    /// The arm camera's geometry.
    pub camera: CameraModel,
    /// The rock segmenter.
    pub segmenter: RockSegmenter,
}

/// Where a mission runs, as known before it starts: the occupancy map, the valuable rocks to keep
/// away from, the arena and the rover's size. It says nothing about the rover's sensors: those
/// come from the rover itself ([`MissionSetup::for_rover`]).
#[derive(Debug, Clone, PartialEq)]
pub struct MissionSite {
    /// The occupancy map of the arena.
    pub occupancy: OccupancyGrid,
    /// Valuable rocks, kept out of the rover's footprint.
    pub keep_out: Vec<KeepOut>,
    /// Arena size (x, y), metres, with its origin at `(0, 0)`.
    pub arena_m: (f64, f64),
    /// The rover's circumscribed radius, metres.
    pub rover_radius_m: f64,
}

impl MissionSite {
    /// An arena of `arena_m` (x, y) metres with nothing in it and a rover of no size: the site of
    /// an offline evaluation of recorded frames, where nothing is driven.
    pub fn open(arena_m: (f64, f64)) -> Result<Self, MissionError> {
        let resolution = 0.1;
        let cells = |m: f64| (m / resolution).ceil();
        let (w, h) = (cells(arena_m.0), cells(arena_m.1));
        if !(w >= 1.0 && h >= 1.0 && w * h <= 1e8) {
            return Err(MissionError::Config {
                key: "arena",
                reason: format!(
                    "{} m x {} m is not a size an open site can map",
                    arena_m.0, arena_m.1
                ),
            });
        }
        let (w, h) = (w as usize, h as usize);
        let occupancy = OccupancyGrid::new(resolution, 0.0, 0.0, w, h, vec![false; w * h])
            .map_err(|e| MissionError::Config {
                key: "arena",
                reason: e.to_string(),
            })?;
        Ok(Self {
            occupancy,
            keep_out: Vec::new(),
            arena_m,
            rover_radius_m: 0.0,
        })
    }
}

impl MissionSetup {
    /// Builds the mission for `rover` at `site`: the safety map dilated by the rover's radius and
    /// the localisation margin, and the lattice, footprints and registration from the camera
    /// geometry the rover reports ([`ArmCamera::model`]), so that rocks are registered where
    /// this rover's camera saw them whatever any simulated camera looks like.
    pub fn for_rover<C: ArmCamera + ?Sized>(
        config: MissionConfig,
        network: &BayesNet,
        site: MissionSite,
        rover: &C,
        ground: Option<&Frame>,
    ) -> Result<Self, MissionError> {
        if !(site.rover_radius_m.is_finite() && site.rover_radius_m >= 0.0) {
            return Err(MissionError::Config {
                key: "rover radius",
                reason: format!("{} m is not a size", site.rover_radius_m),
            });
        }
        let safety = SafetyMap {
            grid: site.occupancy,
            keep_out: site.keep_out,
            clearance_m: site.rover_radius_m + config.localisation_margin_m,
        };
        Self::new(config, network, safety, rover.model(), site.arena_m, ground)
    }

    /// Builds the lattice over an arena of `arena_m` (x, y) metres with its origin at `(0, 0)`,
    /// compiles the network, and removes unsafe motions.
    pub fn new(
        config: MissionConfig,
        network: &BayesNet,
        safety: SafetyMap,
        camera: CameraModel,
        arena_m: (f64, f64),
        ground: Option<&Frame>,
    ) -> Result<Self, MissionError> {
        let side = check_lattice(&config, arena_m)?;
        let rock = config.rock_cell_m;
        let (width_m, depth_m, rock_density) = camera_reach(&config, &camera)?;
        let network = &with_camera_selection(
            with_camera_confusion(network, &config.camera_model)?,
            &config.camera_model,
        )?;
        let mars = MarsConfig {
            grid_cells: (arena_m.0 / config.cell_size_m).ceil() as usize,
            grid_rows: Some((arena_m.1 / config.cell_size_m).ceil() as usize),
            region_cells: 1,
            world: studies::mars::WorldKind::Open,
            room_cells: 8,
            rock_cells_per_cell: side as usize,
            camera_width_rock_cells: (width_m / rock).round().max(1.0) as usize,
            camera_depth_rock_cells: (depth_m / rock).round().max(1.0) as usize,
            camera_near_rock_cells: ((camera.centre_x_m - depth_m / 2.0) / rock).max(0.0),
            camera_cost: config.camera_cost,
            uv_cost: config.uv_cost,
            motions: Motion::ROVER.to_vec(),
            uv_reads_footprint: true,
            kernel: config.kernel,
            greedy_samples: config.greedy_samples,
            mcts: config.mcts,
            imcts: config.imcts,
            // The lab's kernel reaches 49 cells: overlapping readings must share their worth.
            overlap_claims: true,
            rock_density,
        };
        let model = MarsModel::new(network)?;
        let mut setting = MarsSetting::new(mars, model)?;
        let cell = config.cell_size_m;
        let centre = |p: GridPose| ((f64::from(p.x) + 0.5) * cell, (f64::from(p.y) + 0.5) * cell);
        setting.restrict_motions(|pose, motion| {
            let next = motion.apply(pose);
            safety.motion_is_safe(centre(pose), centre(next))
        });
        let segmenter = RockSegmenter::new(config.perception.clone(), ground)?;
        Ok(Self {
            config,
            setting,
            safety,
            camera,
            segmenter,
        })
    }

    /// The world pose of a lattice pose.
    pub fn world_pose(&self, p: GridPose) -> Pose2 {
        let c = self.config.cell_size_m;
        Pose2::new(
            (f64::from(p.x) + 0.5) * c,
            (f64::from(p.y) + 0.5) * c,
            f64::from(p.heading) * std::f64::consts::FRAC_PI_4,
        )
    }

    /// The safe lattice pose nearest to a world pose (position first, then heading).
    pub fn nearest_safe_pose(&self, pose: Pose2) -> Option<GridPose> {
        let heading =
            ((pose.theta_rad / std::f64::consts::FRAC_PI_4).round() as i32).rem_euclid(8) as u8;
        let (g, h) = (
            self.setting.config.grid_cells as i32,
            self.setting.config.rows() as i32,
        );
        let mut best: Option<(f64, GridPose)> = None;
        for y in 0..h {
            for x in 0..g {
                let p = GridPose { x, y, heading };
                let w = self.world_pose(p);
                let here = (w.x_m, w.y_m);
                if !self.safety.motion_is_safe(here, here) {
                    continue;
                }
                let d = (w.x_m - pose.x_m).hypot(w.y_m - pose.y_m);
                if best.is_none_or(|(bd, _)| d < bd) {
                    best = Some((d, p));
                }
            }
        }
        best.map(|(_, p)| p)
    }

    /// The map placement of a world point.
    pub fn place(&self, x_m: f64, y_m: f64) -> Option<MapPlacement> {
        let c = self.config.cell_size_m;
        let side = self.setting.config.rock_cells_per_cell as i64;
        let (g, h) = (
            self.setting.config.grid_cells as i64,
            self.setting.config.rows() as i64,
        );
        let (cx, cy) = ((x_m / c).floor() as i64, (y_m / c).floor() as i64);
        if cx < 0 || cy < 0 || cx >= g || cy >= h {
            return None;
        }
        let rock = c / side as f64;
        let bx = (((x_m - cx as f64 * c) / rock).floor() as i64).clamp(0, side - 1);
        let by = (((y_m - cy as f64 * c) / rock).floor() as i64).clamp(0, side - 1);
        Some(MapPlacement {
            cell: CellIndex((cy * g + cx) as u32),
            bit: (by * side + bx) as u16,
        })
    }
}

/// Checks the drive's settings and the lattice a mission's cells make over an arena of
/// `arena_m`, before the rover moves; the rock cells per location cell along a side.
fn check_lattice(config: &MissionConfig, arena_m: (f64, f64)) -> Result<f64, MissionError> {
    let bad = |key, reason: String| Err(MissionError::Config { key, reason });
    // The drive's settings (pose_max_age_s, pose_wait_s, ...) fail here, before the rover
    // moves, rather than at the first drive.
    if let Err(e) = config.drive.validate() {
        return bad("drive", e.to_string());
    }
    if !(config.cell_size_m.is_finite() && config.cell_size_m > 0.0) {
        return bad("cell_size_m", "must be positive".into());
    }
    let side = (config.cell_size_m / config.rock_cell_m).round();
    if !(1.0..=64.0).contains(&side) {
        return bad(
            "rock_cell_m",
            format!("gives {side} rock cells per location cell (1 to 64 allowed)"),
        );
    }
    if !(arena_m.0.is_finite() && arena_m.1.is_finite() && arena_m.0 > 0.0 && arena_m.1 > 0.0) {
        return bad(
            "arena",
            format!("{} x {} m is not a positive size", arena_m.0, arena_m.1),
        );
    }
    // The lattice the study builds, checked here so that the error names the mission's keys
    // rather than the study's.
    let (gx, gy) = (
        (arena_m.0 / config.cell_size_m).ceil(),
        (arena_m.1 / config.cell_size_m).ceil(),
    );
    let cells = gx * gy;
    if gx > 4096.0 || gy > 4096.0 || cells > studies::mars::MAX_LOCATION_CELLS as f64 {
        return bad(
            "cell_size_m",
            format!(
                "{} m over the {} x {} m arena makes {gx} x {gy} location cells, more than \
                 the limit of {} (at most 4096 a side)",
                config.cell_size_m,
                arena_m.0,
                arena_m.1,
                studies::mars::MAX_LOCATION_CELLS
            ),
        );
    }
    if cells * side * side > studies::mars::MAX_ROCK_CELLS as f64 {
        return bad(
            "rock_cell_m",
            format!(
                "{} m makes {} rock cells over the arena, more than the limit of {}",
                config.rock_cell_m,
                cells * side * side,
                studies::mars::MAX_ROCK_CELLS
            ),
        );
    }
    if config.budget == 0 {
        return bad("budget", "must be positive".into());
    }
    Ok(side)
}

/// The camera's footprint in metres (width, depth) and the density of rocks a frame registers,
/// checked against the study's limits.
fn camera_reach(
    config: &MissionConfig,
    camera: &CameraModel,
) -> Result<(f64, f64, f64), MissionError> {
    let bad = |key, reason: String| Err(MissionError::Config { key, reason });
    let rock = config.rock_cell_m;
    let (depth_m, width_m) = camera.footprint_m();
    let reach = (width_m / rock)
        .max(depth_m / rock)
        .max((camera.centre_x_m - depth_m / 2.0) / rock);
    if !(reach.is_finite() && reach <= studies::mars::MAX_FOOTPRINT_ROCK_CELLS as f64) {
        return bad(
            "rock_cell_m",
            format!(
                "the camera's footprint ({width_m} x {depth_m} m, {} m ahead) spans {reach:.0} \
                 rock cells of {rock} m, more than the limit of {}",
                camera.centre_x_m,
                studies::mars::MAX_FOOTPRINT_ROCK_CELLS
            ),
        );
    }
    let footprint_rock_cells =
        (width_m / rock).round().max(1.0) * (depth_m / rock).round().max(1.0);
    let rock_density = match config.camera_model.detected_rocks_per_frame {
        None => config.rock_density,
        Some(n) if n.is_finite() && n >= 0.0 && n <= footprint_rock_cells => {
            n / footprint_rock_cells
        }
        Some(n) => {
            return bad(
                "camera_model.detected_rocks_per_frame",
                format!(
                    "{n} is not between 0 and the footprint's {footprint_rock_cells} rock cells"
                ),
            )
        }
    };
    Ok((width_m, depth_m, rock_density))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mission::config::CameraModelConfig;

    fn mars() -> BayesNet {
        BayesNet::from_bif_str(
            include_str!("../../../knowledge/networks/mars.bif"),
            "mars.bif",
        )
        .unwrap()
    }

    /// `P(F_1, F_2, F_3 | L = l)` of a network, by enumeration over `R`.
    fn features_given_location(net: &BayesNet, l: usize) -> Vec<f64> {
        let r = net.var("R").unwrap();
        let f: Vec<_> = net.children(r).to_vec();
        let pr = &net.cpt(r).table[l * 3..][..3];
        let mut out = vec![0.0; 27];
        for (rt, p) in pr.iter().enumerate() {
            for (cell, q) in out.iter_mut().enumerate() {
                let levels = [cell / 9, cell / 3 % 3, cell % 3];
                let mut w = *p;
                for (k, &level) in levels.iter().enumerate() {
                    w *= net.cpt(f[k]).table[rt * 3 + level];
                }
                *q += w;
            }
        }
        out
    }

    #[test]
    fn the_registered_rocks_network_is_the_network_conditioned_on_registration() {
        let detection = [[0.9, 0.6, 0.3], [1.0, 0.5, 0.2], [0.4, 0.8, 0.7]];
        let camera = CameraModelConfig {
            detection: Some(detection),
            ..CameraModelConfig::default()
        };
        let net = mars();
        let registered = with_camera_selection(net.clone(), &camera).unwrap();
        for l in 0..3 {
            // Bayes by brute force: P(F | L, registered) = P(F | L) d(F) / sum.
            let prior = features_given_location(&net, l);
            let weighted: Vec<f64> = prior
                .iter()
                .enumerate()
                .map(|(cell, p)| {
                    p * detection[0][cell / 9] * detection[1][cell / 3 % 3] * detection[2][cell % 3]
                })
                .collect();
            let sum: f64 = weighted.iter().sum();
            let got = features_given_location(&registered, l);
            for (g, w) in got.iter().zip(&weighted) {
                assert!(
                    (g - w / sum).abs() < 1e-12,
                    "L = {l}: {g} against {}",
                    w / sum
                );
            }
        }
        // Equal rates change nothing; rates that register nothing are refused.
        let flat = CameraModelConfig {
            detection: Some([[0.5; 3]; 3]),
            ..CameraModelConfig::default()
        };
        let same = with_camera_selection(net.clone(), &flat).unwrap();
        for id in net.ids() {
            for (a, b) in net.cpt(id).table.iter().zip(&same.cpt(id).table) {
                assert!((a - b).abs() < 1e-12);
            }
        }
        let none = CameraModelConfig {
            detection: Some([[0.0; 3]; 3]),
            ..CameraModelConfig::default()
        };
        let err = with_camera_selection(net, &none).unwrap_err().to_string();
        assert!(err.contains("camera_model.detection"), "{err}");
    }
}
