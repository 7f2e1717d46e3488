//! The MVP study (paper Sec. VII): learning `P(water | terrain)` online with Dirichlet rows while
//! planning goal-constrained sensing paths, on Voronoi terrain maps.

mod belief;
mod config;
mod domain;
mod estimate;
mod experiment;
mod field;
mod lawnmower;
mod mission;
mod world;

pub use belief::{cell_joint, water_marginal, Joint, MvpBelief};
pub use config::{MvpConfig, MvpConfigError, MvpLearning};
pub use domain::{Direction, MvpAction, MvpDomain, MvpError, MvpSetting, MvpSim};
pub use estimate::{MvpSketch, MOVE_CLASS, NSS_CLASS};
pub use experiment::{mvp_map, run_mvp_study, MvpDetail, MvpPriors, MvpStudy, MvpTrial};
pub use field::{
    run_field_study, FieldError, FieldModel, FieldSample, FieldStudyPlan, NssClusters,
    TerrainClassifier, FIELD_COLUMNS,
};
pub use lawnmower::{lawnmower_plan, LawnmowerPlanner};
pub use mission::{run_mvp_mission, MvpOutcome, MvpPolicy, MvpPolicyKind};
pub use world::{MvpWorld, CLASSES};
