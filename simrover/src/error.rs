//! The errors of building and using the simulated Mars Lab (the hal traits return `HalError`).

/// What can go wrong building the lab or asking it something it cannot do.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimError {
    /// A configuration that cannot be read or holds an invalid value.
    #[error("{origin}: {detail}")]
    Config {
        /// Where the configuration came from (a file name).
        origin: String,
        /// What is wrong, naming the key.
        detail: String,
    },
    /// A file that cannot be read or written.
    #[error("{path}: {detail}")]
    Io {
        /// The file.
        path: String,
        /// What went wrong.
        detail: String,
    },
    /// A rover pose outside the arena, inside an obstacle or not finite.
    #[error("invalid rover pose: {0}")]
    InvalidPose(String),
    /// The lab could not be laid out (e.g. obstacles that do not fit the arena).
    #[error("cannot lay out the lab: {0}")]
    Layout(String),
}
