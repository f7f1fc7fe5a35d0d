//! Closed-loop evaluation of TVVE in the built-in simulator: what a manipulation policy is judged
//! by (paper Tables 1, 4, 5): success rate per task over repeated runs, averages and ranks,
//! the view ablations, the Colosseum-style robustness suites, per-stage latency, and a report.
//!
//! - [`policy`]: what acts in an episode: a trained run ([`ModelPolicy`], with learned, fixed or
//!   random stage-2 views), the scripted expert and a random policy (baselines and checks);
//! - [`observe`]: a simulator frame fused into the world cloud and gripper state the model reads;
//! - [`spec`]: which episode to play; [`episode`]: one episode, RLBench's rules (at most 25
//!   policy steps, an invalid action ends it as a failure);
//! - [`evaluate`]: tasks x episodes x repeats from evaluation seeds no training demo uses;
//! - [`suite`]: the perturbation suites; [`compare`]: average rank over runs;
//! - [`shard`]: one shard of an evaluation's episodes, and shards merged into the whole report;
//! - [`report`]: Markdown with SVG bar charts (success, perturbation, latency breakdown) and a
//!   PNG of the learned views.
#![warn(missing_docs)]

pub mod compare;
pub mod episode;
mod error;
pub mod evaluate;
pub mod observe;
pub mod policy;
pub mod report;
pub mod shard;
pub mod spec;
pub mod suite;

pub use error::EvalError;
pub use evaluate::{EvalOptions, EvalReport, TaskResult, evaluate};
pub use policy::{ExpertPolicy, ModelPolicy, Policy, RandomPolicy, ViewTrace};
pub use suite::Suite;
