//! RLBench-format demonstrations for tvve: read and write the on-disk format exactly, find
//! keyframes as PerAct does, turn episodes into training samples, and cache samples in a compact
//! memory-mapped file.
//!
//! - [`discover_episodes`]: both layouts (stock `TASK/variationV/episodes/episodeN`, PerAct's
//!   `[SPLIT/]TASK/all_variations/episodes/episodeN`).
//! - [`Episode`]: one episode's [`Demo`] (`low_dim_obs.pkl`), descriptions, and images decoded on
//!   demand ([`codec`]: RLBench's 24-bit depth and mask codecs); [`Episode::point_cloud`].
//!   Optional parts that are missing or malformed are [`ReadWarning`]s on the episode, not
//!   errors; with no usable descriptions the instruction follows [`INSTRUCTION_FALLBACK_RULE`].
//! - [`write_episode`]: the same layout back, with pickles Python loads as `rlbench.demo.Demo`.
//! - [`discover_keyframes`]: PerAct's `keypoint_discovery`, exactly.
//! - [`episode_samples`], [`write_cache`] / [`SampleCache`]: training samples and their cache.
//! - [`synthetic`]: a scripted, exactly known episode for fixtures.
//!
//! It does not render views or know the model; it stops at world-frame point clouds and actions.
#![warn(missing_docs)]

mod cache;
pub mod codec;
mod demo;
mod episode;
mod error;
mod image_io;
mod keyframes;
mod layout;
pub mod pickle;
mod pickle_file;
mod sample;
mod scan;
mod sidecar;
pub mod synthetic;
mod warning;
mod write;

pub use cache::{SampleCache, write_cache};
pub use demo::{CAMERA_NAMES, CameraCalibration, Demo, Observation};
pub use episode::{Episode, ImageKind};
pub use error::DataError;
pub use image_io::{
    DepthImage, MAX_PIXELS, MaskImage, RgbImage, decode_depth_png, decode_mask_png, decode_rgb_png,
    read_rgb_png, write_rgb_png,
};
pub use keyframes::{KeyframeInput, STOPPING_DELTA, discover_keyframes, discover_keyframes_with};
pub use layout::{EpisodeRef, discover_episodes, episode_ref};
pub use sample::{
    AUGMENTATION_MARGIN, CollisionLabelFrame, SampleOptions, TargetAction, TrainingSample,
    demo_keyframes, episode_keyframes, episode_samples,
};
pub use warning::{INSTRUCTION_FALLBACK_RULE, ReadWarning, WarningKind, fallback_instruction};
pub use write::{CameraFrame, EpisodeRecord, write_episode};
