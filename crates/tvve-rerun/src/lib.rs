//! Rerun recordings of tvve's inference steps, to see what the policy saw and chose: `tvve
//! eval`, `tvve serve` and `tvve viz` take `--rerun FILE.rrd` when built with the `rerun`
//! feature, and hand every step to a [`RerunRecording`]. Open the file with the Rerun viewer
//! (`rerun FILE.rrd`, from `pip install rerun-sdk==0.36.*` or `cargo install rerun-cli@0.36.3`).
//!
//! - [`convert`]: pure conversions (camera -> pinhole frustum, heatmap -> overlay, cloud
//!   thinning), tested without the SDK's file format;
//! - [`recording`]: the entities, timelines and file.

#![warn(missing_docs)]

pub mod convert;
pub mod recording;

pub use recording::{DEFAULT_POINT_BUDGET, RerunRecording};
