//! Missions in the simulated Mars Lab, built the one way every user of the lab builds them
//! (`continuum mission`, `experiment marslab`, `sim-bridge`, `rover` against the lab's twin, and
//! the closed-loop tests): the lab's site ([`lab_site`]) through
//! `autonomy::mission::MissionSetup::for_rover` with the lab's own camera, a safe lattice start
//! drawn from a trial seed, and the lab's location types on the mission's lattice as the ground
//! truth of the recognition score.

use autonomy::mission::{
    MissionConfig, MissionConfigError, MissionError, MissionSetup, MissionSite,
};
use autonomy::occupancy::KeepOut;
use hal::Pose2;
use knowledge::{mars_network, BifError};
use planning::{derive_seed, PlanRng};
use rand::SeedableRng;
use simrover::{LocationType, MarsLab, SimConfig, SimError};

/// A mission file: the mission's settings (`[mission]`) and the simulated lab's (`[sim]`), what
/// `continuum mission --config`, `experiment marslab --config`, `sim-bridge` and the lab's
/// examples read. Read it with `autonomy::settings::from_toml_over_defaults`, so that a table or
/// a key left out keeps its default.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MissionFile {
    /// Budget, costs, planner, drive and perception.
    pub mission: MissionConfig,
    /// The simulated Mars Lab.
    pub sim: SimConfig,
}

/// A mission file whose settings cannot work.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MissionFileError {
    /// A `[mission]` key.
    #[error(transparent)]
    Mission(#[from] MissionConfigError),
    /// A `[sim]` key.
    #[error("`sim`: {0}")]
    Sim(String),
}

impl MissionFile {
    /// Checks both tables before any work; the error names the key.
    pub fn validate(&self) -> Result<(), MissionFileError> {
        self.mission.validate()?;
        self.sim.validate().map_err(MissionFileError::Sim)
    }
}

/// Why a lab mission cannot be built.
#[derive(Debug, thiserror::Error)]
pub enum LabError {
    /// The lab's configuration.
    #[error("building the Mars Lab with seed {seed}: {error}")]
    Lab {
        /// The lab's seed.
        seed: u64,
        /// What the simulator said.
        error: SimError,
    },
    /// The shipped knowledge network.
    #[error(transparent)]
    Network(#[from] BifError),
    /// The mission's settings on this lab.
    #[error(transparent)]
    Mission(#[from] MissionError),
    /// No lattice pose of the lab is safe for the rover.
    #[error("no safe start pose in the lab (1,000 free poses drawn, none on a safe lattice pose)")]
    NoSafeStart,
    /// The rover could not be placed at its start.
    #[error("placing the rover at its start: {0}")]
    Start(SimError),
}

/// A lab with its mission set up and its rover at the start, before the first action.
pub struct LabMission {
    /// The simulated lab (also the a-priori map of a rover driven over ROS 2).
    pub lab: MarsLab,
    /// The mission's setup, with the lab's camera.
    pub setup: MissionSetup,
    /// The start pose (the lab's rover is placed there).
    pub start: Pose2,
    /// The true location type of every lattice cell, where the lab has one.
    pub truth: Vec<Option<usize>>,
}

impl LabMission {
    /// Builds the lab of `lab_seed` and the mission on it, and puts the lab's rover at a random
    /// safe lattice pose drawn from `trial_seed` (the same start for every policy).
    pub fn prepare(
        mission: &MissionConfig,
        sim: &SimConfig,
        lab_seed: u64,
        trial_seed: u64,
    ) -> Result<Self, LabError> {
        let mut lab = MarsLab::new(sim.clone(), lab_seed).map_err(|error| LabError::Lab {
            seed: lab_seed,
            error,
        })?;
        let net = mars_network()?;
        let setup = MissionSetup::for_rover(mission.clone(), &net, lab_site(&lab), &lab, None)?;
        // A random safe lattice pose, so the trial starts where the planner's model holds.
        let mut rng = PlanRng::seed_from_u64(derive_seed(trial_seed, &[21]));
        let clearance = setup.safety.clearance_m;
        let start = (0..1000)
            .find_map(|_| {
                let pose = lab.sample_free_pose(&mut rng, clearance)?;
                let lattice = setup.nearest_safe_pose(pose)?;
                let world = setup.world_pose(lattice);
                lab.check_pose(world).ok().map(|_| world)
            })
            .ok_or(LabError::NoSafeStart)?;
        lab.teleport(start).map_err(LabError::Start)?;
        let g = setup.setting.config.grid_cells;
        let cell = setup.config.cell_size_m;
        let truth = (0..setup.setting.config.cells())
            .map(|i| {
                let (cx, cy) = ((i % g) as f64 + 0.5, (i / g) as f64 + 0.5);
                lab.location_at(cx * cell, cy * cell)
                    .map(LocationType::index)
            })
            .collect();
        Ok(Self {
            lab,
            setup,
            start,
            truth,
        })
    }
}

/// What a mission in the lab knows before it starts: the lab's occupancy map, its valuable
/// rocks as keep-out discs, its arena and the rover's size.
pub fn lab_site(lab: &MarsLab) -> MissionSite {
    MissionSite {
        occupancy: lab.occupancy().clone(),
        keep_out: lab
            .rocks()
            .iter()
            .filter(|r| r.valuable)
            .map(|r| KeepOut {
                x_m: r.centre_m.0,
                y_m: r.centre_m.1,
                radius_m: r.radius_m,
            })
            .collect(),
        arena_m: lab.arena_m(),
        rover_radius_m: lab.rover_radius_m(),
    }
}

/// The seed of trial `trial` of `experiment marslab` on the lab of `seed`.
pub fn trial_seed(seed: u64, trial: usize) -> u64 {
    derive_seed(seed, &[30, trial as u64])
}
