//! Training of the TVVE model (paper "Training Strategy", Appendix B-C; the anchors note for
//! what the official code really does).
//!
//! - [`pipeline`]: a whole training run in one call (load, stages 1 -> 2 -> 3, validation,
//!   plots) with progress through a callback; what `tvve train` and the quickstart call;
//! - [`dataset`]: keyframe samples of a dataset folder, task-uniform batches, augmentation;
//! - [`schedule`]: warm-up + cosine learning rate (the rate is per optimizer step);
//! - [`train`]: the supervised stages 1 (fixed views) and 3 (MVEP frozen) with LAMB;
//! - [`ppo`], [`rewards`]: stage 2, PPO on MVEP in the pseudo-environment, and its rewards;
//! - [`normaliser`]: the online reward normaliser stage 2 uses;
//! - [`checkpoint`]: the run's checkpoints (tvve-run's) with training's error type;
//! - [`validation`]: held-out errors (mm, degrees, accuracies) of the greedy policy;
//! - [`run`]: the run folder's files (tvve-run's) with training's error type;
//! - [`metrics`]: the per-step JSONL log (tvve-plot draws it).
//!
//! The run folder, its checkpoints and atomic writes are tvve-run's; the plots are tvve-plot's.

#![warn(missing_docs)]

pub mod checkpoint;
pub mod dataset;
mod error;
pub mod metrics;
pub mod normaliser;
pub mod pipeline;
pub mod ppo;
pub mod rewards;
pub mod run;
pub mod schedule;
pub mod train;
pub mod validation;

pub use error::TrainError;
