//! The paper's simulation studies, reproduced and extended: the Mars exploration study (Sec. VI:
//! location types learned through a camera and a UV sensor, [`mars`]) and the MVP water study
//! (Sec. VII: `P(water | terrain)` learned online under a goal constraint, [`mvp`]). Each study is
//! a world, a belief, a planning domain for the planners of the `planning` crate, its own
//! planners (the fixed cycle, the lawnmower) and what its experiment needs: its maps, one trial,
//! its table names. [`experiment`] runs every study's experiment (the driver, trial rows, paired
//! comparisons, tables and `trials.csv` columns) and [`stats`] holds the paired tests their
//! tables report. It never prints; it returns values and errors.

pub mod experiment;
pub mod mars;
pub mod mvp;
pub mod stats;
