//! Mission records: recording every run to MCAP files with the ROS 2 profile (`ros2msg` schemas,
//! CDR messages) through a decorator over any `hal` rover, reading and summarising such logs
//! (ours or rosbag2's) whatever their bytes, recovering killed or damaged ones as whole files,
//! replaying them as a `hal` rover, exporting their frames and poses, and evaluating recorded
//! image datasets offline through the executive's perception and belief update; and field data
//! sets of (ground image, spectrometer count) pairs for the MVP study.

mod camera;
mod cdr;
mod error;
mod eval;
mod export;
mod field;
pub mod msgs;
mod reader;
mod recorder;
mod records;
mod recover;
mod replay;
mod scan;
mod summary;
mod topics;

pub use camera::{CameraOrigin, CameraSettings, CameraSource};
pub use cdr::{CdrReader, CdrWriter, CDR_LE_HEADER};
pub use error::DatasetError;
pub use eval::{evaluate, lattice_of, EvalNote, EvalReport, EvalStep};
pub use export::{export, save_png, ExportSummary};
pub use field::{
    image_features, load_field_samples, read_manifest, write_synthetic_field_set, FieldEntry,
    SyntheticFieldSpec, SyntheticFieldSummary, TERRAIN_NAMES,
};
pub use reader::{
    image_to_frame, planar, read_log, read_log_bytes, LogContents, LogInfo, LogMessage, TopicInfo,
};
pub use recorder::{Recorder, RecorderOptions, RecordingStats, WRITTEN_TYPES};
pub use recover::{recover, recover_bytes, RecoveryReport};
pub use replay::{RecordedFrame, Replay};
pub use topics::Topics;
