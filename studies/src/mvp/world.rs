//! The MVP world (paper Sec. VII-D): Voronoi regions of terrain, water drawn from `P(W | T)`, and
//! the camera and neutron spectrometer that observe them with fixed error rates.

use rand::Rng;

use super::config::MvpConfig;
use planning::PlanRng;

/// Classes of terrain and of water.
pub const CLASSES: usize = 3;

/// Ground truth of one MVP map.
#[derive(Debug, Clone, PartialEq)]
pub struct MvpWorld {
    grid: usize,
    terrain: Vec<u8>,
    water: Vec<u8>,
    /// Fixed readings per cell (camera, spectrometer), for worlds made of recorded data.
    readings: Option<(Vec<u8>, Vec<u8>)>,
}

/// The true class with probability `1 - error`, otherwise one of the others uniformly.
fn noisy(truth: u8, error: f64, rng: &mut PlanRng) -> u8 {
    if rng.random::<f64>() >= error {
        truth
    } else {
        let shift = rng.random_range(1..CLASSES as u8);
        (truth + shift) % CLASSES as u8
    }
}

impl MvpWorld {
    /// Samples a world: `voronoi_seeds` random seed cells each with a uniform terrain class,
    /// every cell takes the class of its nearest seed (Euclidean, ties to the lower seed index),
    /// and water is drawn per cell from `P(W | T)` with `water_correlation` on the diagonal.
    pub fn generate(config: &MvpConfig, rng: &mut PlanRng) -> Self {
        let g = config.grid_cells;
        let seeds: Vec<(usize, usize, u8)> = (0..config.voronoi_seeds)
            .map(|_| {
                (
                    rng.random_range(0..g),
                    rng.random_range(0..g),
                    rng.random_range(0..CLASSES as u8),
                )
            })
            .collect();
        let mut terrain = Vec::with_capacity(g * g);
        let mut water = Vec::with_capacity(g * g);
        for y in 0..g {
            for x in 0..g {
                let mut best = (usize::MAX, 0u8);
                for &(sx, sy, t) in &seeds {
                    let d = sx.abs_diff(x).pow(2) + sy.abs_diff(y).pow(2);
                    if d < best.0 {
                        best = (d, t);
                    }
                }
                terrain.push(best.1);
                water.push(noisy(best.1, 1.0 - config.water_correlation, rng));
            }
        }
        // `noisy` with error 1 - c keeps the class with probability c: the diagonal of P(W | T).
        Self {
            grid: g,
            terrain,
            water,
            readings: None,
        }
    }

    /// A world of recorded data: per cell its terrain and water classes and the fixed readings
    /// its camera image and spectrometer count give. All four lists have `grid * grid` entries.
    pub fn from_readings(
        grid: usize,
        terrain: Vec<u8>,
        water: Vec<u8>,
        camera: Vec<u8>,
        nss: Vec<u8>,
    ) -> Option<Self> {
        let n = grid * grid;
        if [terrain.len(), water.len(), camera.len(), nss.len()] != [n; 4] {
            return None;
        }
        Some(Self {
            grid,
            terrain,
            water,
            readings: Some((camera, nss)),
        })
    }

    /// Cells along a side.
    pub fn grid(&self) -> usize {
        self.grid
    }

    /// True terrain classes, row-major (`y * grid + x`).
    pub fn terrain(&self) -> &[u8] {
        &self.terrain
    }

    /// True water classes, row-major.
    pub fn water(&self) -> &[u8] {
        &self.water
    }

    /// A camera reading of a cell's terrain.
    pub fn observe_terrain(&self, cell: usize, config: &MvpConfig, rng: &mut PlanRng) -> u8 {
        match &self.readings {
            Some((camera, _)) => camera[cell],
            None => noisy(self.terrain[cell], config.camera_error, rng),
        }
    }

    /// A neutron-spectrometer reading of a cell's water.
    pub fn observe_water(&self, cell: usize, config: &MvpConfig, rng: &mut PlanRng) -> u8 {
        match &self.readings {
            Some((_, nss)) => nss[cell],
            None => noisy(self.water[cell], config.nss_error, rng),
        }
    }
}
