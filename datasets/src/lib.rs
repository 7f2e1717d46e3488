//! Mission records: recording every run to MCAP files with the ROS 2 profile (`ros2msg` schemas,
//! CDR messages) through a decorator over any `hal` rover, reading and summarising such logs
//! (ours or rosbag2's), replaying them as a `hal` rover, exporting their frames and poses, and
//! evaluating recorded image datasets offline through the executive's perception and belief
//! update.

mod cdr;
mod error;
mod eval;
mod export;
pub mod msgs;
mod reader;
mod recorder;
mod replay;
mod topics;

pub use cdr::{CdrReader, CdrWriter, CDR_LE_HEADER};
pub use error::DatasetError;
pub use eval::{evaluate, lattice_of, EvalReport, EvalStep};
pub use export::{export, save_png, ExportSummary};
pub use reader::{
    image_to_frame, planar, read_log, read_log_bytes, LogContents, LogInfo, LogMessage, TopicInfo,
};
pub use recorder::{Recorder, RecorderOptions, RecordingStats, WRITTEN_TYPES};
pub use replay::{RecordedFrame, Replay};
pub use topics::Topics;
