//! The autonomy of the Continuum rover: the knowledge engine that holds the scientists' domain
//! knowledge as a discrete Bayesian network (`knowledge`), and, as they are added, the belief
//! maps, the planners that choose where to move and which sensor to use under a sensing budget,
//! the occupancy checks, the mission executive and the paper's simulation studies. It never
//! prints; it returns values and errors and logs through `tracing`.

pub mod belief;
pub mod knowledge;
pub mod mars;
pub mod mission;
pub mod mvp;
pub mod occupancy;
pub mod plan;
pub mod stats;
