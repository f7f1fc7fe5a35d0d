//! A trained TVVE run on disk, below training, evaluation and the policy server, which all read
//! or write it:
//!
//! - [`folder`]: the run folder's own files (`config.toml`, `vocabulary.json`, `tasks.json`),
//!   written by training and checked against each other when read;
//! - [`checkpoint`]: `checkpoints/stageS-step-N/` folders (safetensors and burnpack weights,
//!   optimizer state, `state.json`), the `latest` and `best` pointers, and resume discovery;
//! - [`trained`]: a run folder loaded as a policy ([`TrainedRun`]) and a live observation
//!   turned into the model's inputs exactly as training built them;
//! - [`export`]: one checkpoint's weights with the run files, for sharing (`tvve run export`);
//! - [`atomic`]: every file here is written to a temporary name and renamed into place.
//!
//! It does not train (tvve-train), evaluate (tvve-eval) or serve (tvve-serve), and it picks no
//! device: callers pass one.

#![warn(missing_docs)]

pub mod atomic;
pub mod checkpoint;
mod error;
pub mod export;
pub mod folder;
pub mod trained;

pub use atomic::write_atomic;
pub use checkpoint::CheckpointChoice;
pub use error::RunError;
pub use trained::{GripperState, TrainedRun};
