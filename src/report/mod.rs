//! Figures and tables for the experiment reports: box plots of per-trial scores, as in the
//! paper's Fig. 6.

// Used by the experiment commands; until they are wired up only the tests call these items.
#![cfg_attr(not(test), allow(dead_code))]

pub mod boxplot;

pub use boxplot::{box_plot_png, BoxGroup};
