//! The one error type of perception.

use std::path::PathBuf;

/// What can go wrong turning an image into observations.
#[derive(Debug, thiserror::Error)]
pub enum PerceptionError {
    /// A frame that cannot be used: empty, zero-sized, or whose data does not match its size.
    #[error("invalid frame: {detail}")]
    InvalidFrame {
        /// What is wrong with it.
        detail: String,
    },
    /// A frame or image with a channel count the operation cannot use.
    #[error("{what}: {found} channel(s), expected {expected}")]
    WrongChannels {
        /// The frame or file.
        what: String,
        /// Channels found.
        found: usize,
        /// What the operation needs, in words.
        expected: String,
    },
    /// Two images that must have the same size do not.
    #[error("{what} is {found_w}x{found_h} pixels, expected {expected_w}x{expected_h}")]
    SizeMismatch {
        /// The offending image.
        what: String,
        /// Expected width, pixels.
        expected_w: u32,
        /// Expected height, pixels.
        expected_h: u32,
        /// Found width, pixels.
        found_w: u32,
        /// Found height, pixels.
        found_h: u32,
    },
    /// A file that cannot be read or written.
    #[error("{}: {error}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating-system error (in the message, not chained as a source, so that it is
        /// printed once).
        error: std::io::Error,
    },
    /// A file whose contents are not a usable image.
    #[error("{}: {detail}", path.display())]
    Decode {
        /// The file.
        path: PathBuf,
        /// Why it cannot be decoded.
        detail: String,
    },
    /// A configuration value out of its range.
    #[error("configuration `{key}`: {detail}")]
    InvalidConfig {
        /// The key, as it is spelled in a configuration file.
        key: String,
        /// What is wrong with its value.
        detail: String,
    },
    /// A labelled evaluation set that does not follow the documented layout.
    #[error("labelled set {}: {detail}", path.display())]
    Dataset {
        /// The folder or file.
        path: PathBuf,
        /// What is wrong.
        detail: String,
    },
    /// OpenCV reported a failure.
    #[error("OpenCV failed in {context}: {message}")]
    OpenCv {
        /// The operation that failed.
        context: &'static str,
        /// OpenCV's message.
        message: String,
    },
}

/// Attaches the failing operation to an OpenCV error.
pub(crate) trait CvContext<T> {
    /// Converts the error, naming the operation.
    fn cv(self, context: &'static str) -> Result<T, PerceptionError>;
}

impl<T> CvContext<T> for opencv::Result<T> {
    fn cv(self, context: &'static str) -> Result<T, PerceptionError> {
        self.map_err(|e| PerceptionError::OpenCv {
            context,
            message: e.message,
        })
    }
}
