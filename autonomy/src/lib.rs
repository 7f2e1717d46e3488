//! The autonomy of the Continuum rover: the mission executive, generic over the `hal` traits,
//! that plans with the scientists' knowledge network (`knowledge`) and the planners
//! (`planning`) over the Mars study's lattice and belief (`studies::mars`), drives through
//! `control`, perceives through `perception`, registers rocks to its map and learns; and the
//! occupancy checks that keep the rover's footprint clear of obstacles and valuable rocks. It
//! never prints; it returns values and errors and logs through `tracing`.

pub mod mission;
pub mod occupancy;
pub mod settings;
