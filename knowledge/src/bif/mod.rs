//! Reading and writing the Bayesian Interchange Format.

pub(crate) mod syntax;
mod write;

pub use write::write_bif;
