//! The one error type of the hardware abstraction.

/// What can go wrong talking to the rover's hardware (or its simulation, or a replayed log).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum HalError {
    /// Nothing arrived within the allowed time.
    #[error("{what}: nothing received within {after_s} s")]
    Timeout {
        /// The device or topic.
        what: String,
        /// The time waited, seconds.
        after_s: f64,
    },
    /// The device is gone (unplugged, node down, end of a replayed log).
    #[error("{what}: disconnected ({detail})")]
    Disconnected {
        /// The device or topic.
        what: String,
        /// What is known about why.
        detail: String,
    },
    /// The device reports a failure (a lamp that does not light, a stalled drive).
    #[error("{what}: fault: {detail}")]
    Fault {
        /// The device.
        what: String,
        /// The failure.
        detail: String,
    },
    /// Data that cannot be used (wrong size, unknown encoding, non-finite numbers).
    #[error("{what}: invalid data: {detail}")]
    InvalidData {
        /// The device or message.
        what: String,
        /// What is wrong with it.
        detail: String,
    },
    /// A command that cannot be carried out (a non-finite velocity, a pose off the map).
    #[error("{what}: invalid command: {detail}")]
    InvalidCommand {
        /// The device.
        what: String,
        /// What is wrong with the command.
        detail: String,
    },
}
