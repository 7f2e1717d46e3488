//! Arm-camera perception for the Continuum rover: turns camera frames into the observations the
//! knowledge network consumes, namely rock instances with discretised features (circularity, size,
//! colour) from SLIC superpixel segmentation, and a discretised UV level from UV-lit frames. It
//! depends only on `hal` for the frame type and never prints; callers receive values and errors.

mod classify;
mod config;
mod descriptors;
mod error;
mod eval;
mod learned;
mod overlay;
mod raster;
mod rocks;
mod segmenter;
mod superpixel;
mod uv;

pub use classify::SuperpixelClass;
pub use config::{
    Classifier, ClassifyConfig, PerceptionConfig, RockConfig, SlicAlgorithm, SlicConfig,
    SuperpixelBackend,
};
pub use error::PerceptionError;
pub use eval::{
    camera_for, evaluate, fit_thresholds, read_mask, score_frame, score_image, segmenter_for,
    summarise, truth_rocks, CameraConfusion, EvalReport, FeatureAccuracy, FeaturePair, FittedCut,
    FittedThresholds, ImageScore, LabelledImage, LabelledRock, LabelledSet, RockLabels, TruthRock,
};
pub use learned::{
    FeatureVector, SuperpixelModel, TrainConfig, Tree, TreeNode, FEATURES, FEATURE_NAMES,
};
pub use overlay::{contact_sheet, mask_frame, render_overlay, SheetRow};
pub use raster::{read_frame, write_png, MAX_IMAGE_PIXELS};
pub use rocks::{rock_ground_positions, PixelBox, RockDetection, RockFeatures};
pub use segmenter::{RockSegmenter, Segmentation, TrainingSamples};
pub use superpixel::Superpixels;
pub use uv::{uv_level, UvReading};

// The hal types of this crate's signatures, so that callers need not depend on hal themselves.
pub use hal::{
    CameraModel, FeatureLevels, FeatureThresholds, Frame, Level, LevelThresholds, PixelEncoding,
    Pose2,
};

#[doc(hidden)]
pub mod dev {
    pub use crate::classify::*;
    pub use crate::descriptors::*;
}
