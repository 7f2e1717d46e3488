//! The abstract Mars world of the simulation study (paper Sec. VI-C): homogeneous regions of
//! location types, a fine rock grid, and ground truth for every node sampled from the network.
//! The robot never sees this; it only receives observations sampled from it.

use rand::Rng;

use super::config::MarsConfig;
use super::geometry::{CellIndex, Footprints, GridPose};
use super::model::{MarsModel, LOCATION_TYPES, MAX_FEATURES};
use planning::PlanRng;

/// A rock of the ground truth.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rock {
    /// Its rock cell within its location cell (`j * side + i`).
    pub bit: u16,
    /// Its rock type (a state of `R`).
    pub kind: u8,
    /// Its features (states of `F_k`); entries past the model's feature count are zero.
    pub features: [u8; MAX_FEATURES],
}

/// A rock seen by the camera: where it is and the observed feature levels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RockSighting {
    /// The location cell holding the rock.
    pub cell: CellIndex,
    /// Its rock cell within that location cell.
    pub bit: u16,
    /// The observed level of each feature (states of `Z_k`).
    pub z: [u8; MAX_FEATURES],
}

/// What one sensing action returns.
#[derive(Debug, Clone, PartialEq)]
pub enum MarsObservation {
    /// A camera image: the pose it was taken from (which fixes the footprint) and every rock in it.
    Camera {
        /// The pose of the robot.
        pose: GridPose,
        /// The rocks inside the footprint.
        rocks: Vec<RockSighting>,
    },
    /// A UV reading of the robot's cell.
    Uv {
        /// The cell read.
        cell: CellIndex,
        /// The reading (a state of `U`).
        reading: u8,
    },
}

/// Ground truth of one Mars map.
#[derive(Debug, Clone)]
pub struct MarsWorld {
    grid: usize,
    rows: usize,
    words: usize,
    location: Vec<u8>,
    uv_material: Vec<u8>,
    rock_masks: Vec<u64>,
    rocks: Vec<Rock>,
    rock_start: Vec<u32>,
}

pub(crate) fn sample_index(rng: &mut PlanRng, p: &[f64]) -> usize {
    let u: f64 = rng.random();
    let mut acc = 0.0;
    for (i, x) in p.iter().enumerate() {
        acc += x;
        if u < acc {
            return i;
        }
    }
    p.len().saturating_sub(1)
}

impl MarsWorld {
    /// Samples a world: each region's location type uniformly from the three, then for each
    /// location cell its UV material `B | L`, and for each rock cell a rock with probability
    /// `rock_density`, whose type is drawn from `R | L` and features from `F_k | R`.
    pub fn generate(config: &MarsConfig, model: &MarsModel, rng: &mut PlanRng) -> Self {
        let grid = config.grid_cells;
        let rows = config.rows();
        let side = config.rock_cells_per_cell;
        let words = (side * side).div_ceil(64);
        let regions_per_side = grid.div_ceil(config.region_cells);
        let region_rows = rows.div_ceil(config.region_cells);
        let region_type: Vec<u8> = (0..regions_per_side * region_rows)
            .map(|_| rng.random_range(0..LOCATION_TYPES) as u8)
            .collect();
        let cells = grid * rows;
        let mut location = Vec::with_capacity(cells);
        let mut uv_material = Vec::with_capacity(cells);
        let mut rock_masks = vec![0u64; cells * words];
        let mut rocks = Vec::new();
        let mut rock_start = Vec::with_capacity(cells + 1);
        for cell in 0..cells {
            let (x, y) = (cell % grid, cell / grid);
            let region = (y / config.region_cells) * regions_per_side + x / config.region_cells;
            let l = region_type[region];
            location.push(l);
            let nb = model.nb;
            let lb = usize::from(l);
            uv_material
                .push(sample_index(rng, &model.uv_given_location[lb * nb..(lb + 1) * nb]) as u8);
            rock_start.push(rocks.len() as u32);
            for bit in 0..side * side {
                if rng.random::<f64>() >= config.rock_density {
                    continue;
                }
                let nr = model.nr;
                let kind =
                    sample_index(rng, &model.rock_given_location[lb * nr..(lb + 1) * nr]) as u8;
                let mut features = [0u8; MAX_FEATURES];
                for (k, f) in model.features.iter().enumerate() {
                    let r = usize::from(kind);
                    features[k] = sample_index(rng, &f.given_rock[r * f.nf..(r + 1) * f.nf]) as u8;
                }
                rock_masks[cell * words + bit / 64] |= 1 << (bit % 64);
                rocks.push(Rock {
                    bit: bit as u16,
                    kind,
                    features,
                });
            }
        }
        rock_start.push(rocks.len() as u32);
        Self {
            grid,
            rows,
            words,
            location,
            uv_material,
            rock_masks,
            rocks,
            rock_start,
        }
    }

    /// Location cells along x.
    pub fn grid(&self) -> usize {
        self.grid
    }

    /// Location cells along y.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// The true location type of every cell, row-major.
    pub fn location_types(&self) -> &[u8] {
        &self.location
    }

    /// The true UV material of every cell, row-major.
    pub fn uv_material(&self) -> &[u8] {
        &self.uv_material
    }

    /// The rocks of one location cell, ordered by rock cell.
    pub fn rocks_in(&self, cell: usize) -> &[Rock] {
        let (a, b) = (
            self.rock_start[cell] as usize,
            self.rock_start[cell + 1] as usize,
        );
        &self.rocks[a..b]
    }

    /// The number of rocks in the world.
    pub fn rock_count(&self) -> usize {
        self.rocks.len()
    }

    /// The rock-presence mask of one location cell.
    pub fn rock_mask(&self, cell: usize) -> &[u64] {
        &self.rock_masks[cell * self.words..(cell + 1) * self.words]
    }

    /// The index of a cell, if it is on the map.
    pub fn cell_index(&self, x: i32, y: i32) -> Option<usize> {
        let (g, h) = (self.grid as i32, self.rows as i32);
        (0..g).contains(&x).then_some(())?;
        (0..h).contains(&y).then_some(())?;
        Some((y * g + x) as usize)
    }

    /// Takes a camera image at `pose`: noisy features of every rock in the footprint.
    pub fn observe_camera(
        &self,
        pose: GridPose,
        model: &MarsModel,
        footprints: &Footprints,
        rng: &mut PlanRng,
    ) -> MarsObservation {
        let mut rocks = Vec::new();
        for fc in footprints.of(pose.heading) {
            let Some(cell) = self.cell_index(pose.x + fc.dx, pose.y + fc.dy) else {
                continue;
            };
            for rock in self.rocks_in(cell) {
                let bit = usize::from(rock.bit);
                if fc.mask[bit / 64] & (1 << (bit % 64)) == 0 {
                    continue;
                }
                let mut z = [0u8; MAX_FEATURES];
                for (k, f) in model.features.iter().enumerate() {
                    let fv = usize::from(rock.features[k]);
                    z[k] = sample_index(rng, &f.observation[fv * f.nz..(fv + 1) * f.nz]) as u8;
                }
                rocks.push(RockSighting {
                    cell: CellIndex(cell as u32),
                    bit: rock.bit,
                    z,
                });
            }
        }
        MarsObservation::Camera { pose, rocks }
    }

    /// Takes a UV reading of a cell (`None` if the cell is off the map).
    pub fn observe_uv(
        &self,
        cell: usize,
        model: &MarsModel,
        rng: &mut PlanRng,
    ) -> Option<MarsObservation> {
        let b = usize::from(*self.uv_material.get(cell)?);
        let reading = sample_index(
            rng,
            &model.reading_given_uv[b * model.nu..(b + 1) * model.nu],
        ) as u8;
        Some(MarsObservation::Uv {
            cell: CellIndex(cell as u32),
            reading,
        })
    }
}
