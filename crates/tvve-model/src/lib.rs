//! The learning core of tvve, in burn: the two Multi-View Transformers with TaskMoE, the
//! Multi-Viewpoint Exploration Policy, the ARP-style autoregressive action head, every loss, and
//! the instruction encoders.
//!
//! The data path (DESIGN.md) in module order:
//! - [`text`]: instruction -> language tokens (learned word embedding, or frozen MiniLM);
//! - [`mvt`]: 10-channel views -> tokens -> per-view feature maps and heatmap logits, with
//!   [`taskmoe`] between its per-view and joint halves;
//! - [`mvep`]: zoomed cloud -> K Gaussian look-at cameras, critic value;
//! - [`head`]: stage-2 feature maps -> stage-2 heatmaps, rotation bins, gripper, collision;
//! - [`losses`]: soft-label heatmap cross-entropy (masked where the target is not visible),
//!   class cross-entropies;
//! - [`pipeline`]: the coarse-to-fine step that joins them with the renderer (host side:
//!   rendering, heatmap search, zoom) and returns the action in the world frame.
//!
//! Everything runs on any burn [`Device`](burn::tensor::Device); the default is the pure-Rust
//! `flex` CPU backend. Modules are created on an autodiff device to train and on a plain one to
//! run. The hand-written CPU kernels of the ops a step spends its time in are the `tvve-kernels`
//! crate ([`fused`]), so this crate holds no `unsafe` code.

#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod attention;
mod config;
pub mod cost;
mod error;
pub mod head;
pub mod layers;
pub mod losses;
pub mod mvep;
pub mod mvt;
pub mod pipeline;
pub mod taskmoe;
pub mod text;

pub use config::{
    HeadConfig, HeadKind, ModelConfig, MoeConfig, MvepConfig, TextConfig, TextEncoderKind,
};
pub use error::ModelError;
/// The fused ops (attention, linear, conv, softmax, layer norm, GELU, tanh) the modules are
/// built from, and the compute pool a step runs on.
pub use tvve_kernels as fused;
