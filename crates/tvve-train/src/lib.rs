//! Training of the TVVE model (paper "Training Strategy", Appendix B-C; the anchors note for
//! what the official code really does).
//!
//! - [`dataset`]: keyframe samples of a dataset folder, task-uniform batches, augmentation;
//! - [`schedule`]: warm-up + cosine learning rate (the rate is per optimizer step);
//! - [`train`]: the supervised stages 1 (fixed views) and 3 (MVEP frozen) with LAMB;
//! - [`ppo`], [`rewards`]: stage 2, PPO on MVEP in the pseudo-environment, and its rewards;
//! - [`normaliser`]: the online reward normaliser stage 2 uses;
//! - [`checkpoint`]: atomic checkpoints (safetensors weights, optimizer state, step) and resume;
//! - [`validation`]: held-out errors (mm, degrees, accuracies) of the greedy policy;
//! - [`metrics`]: the per-step JSONL log; [`plots`]: its SVG plots (and the
//!   report charts' drawing helpers);
//! - [`run`]: a trained run folder loaded as a policy (eval, serve, viz).

pub mod checkpoint;
pub mod dataset;
mod error;
pub mod metrics;
pub mod normaliser;
pub mod plots;
pub mod ppo;
pub mod rewards;
pub mod run;
pub mod schedule;
pub mod train;
pub mod validation;

pub use error::TrainError;
