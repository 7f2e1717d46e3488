//! Figures and tables for the experiment reports: box plots of per-trial scores, as in the
//! paper's Fig. 6.

pub mod boxplot;
pub mod mission_map;

pub use boxplot::{box_plot_png, BoxGroup};
pub use mission_map::{mission_map_png, MissionPicture};
