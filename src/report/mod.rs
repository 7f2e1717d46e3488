//! Figures and tables for the experiment reports: box plots of per-trial scores, as in the
//! paper's Fig. 6, line plots of the planners' anytime curves, the mission map and the belief over time, and the
//! MVP planners' paths.

pub mod boxplot;
pub mod lines;
pub mod mission_map;
pub mod mvp_paths;

pub use boxplot::{box_plot_png, BoxGroup};
pub use lines::{log_x_lines_png, Panel, Series};
pub use mission_map::{
    mission_map_png, planners_png, timeline_gif, timeline_png, BeliefSnapshot, MissionPicture,
    PlannerRun, Track,
};
pub use mvp_paths::{mvp_paths_png, MvpPathPanel, MvpPathsPicture};
