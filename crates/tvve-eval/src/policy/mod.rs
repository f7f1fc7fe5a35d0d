//! What acts in an episode. [`ModelPolicy`] is a trained run; [`ExpertPolicy`] (the task's
//! scripted expert) and [`RandomPolicy`] are the reference points that check the evaluation
//! itself: the expert must reach its known success rate and random actions must score near 0.

mod expert;
pub mod model;
pub mod noise;
mod random;

pub use expert::ExpertPolicy;
pub use model::{ModelPolicy, ViewTrace};
pub use noise::ActionNoise;
pub use random::RandomPolicy;

use serde::{Deserialize, Serialize};
use tvve_sim::Env;

use crate::EvalError;
use crate::spec::EpisodeSpec;

/// Wall time of one policy step by stage, milliseconds (the latency table of the report).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct StepLatency {
    /// Fusing the cameras into the world cloud.
    pub point_cloud: f64,
    /// Crop, cube placement and the three stage-1 renders.
    pub stage1_render: f64,
    /// MVT-1 and the stage-1 heatmap search.
    pub mvt1: f64,
    /// FPS and MVEP (or the fixed / random views).
    pub mvep: f64,
    /// Zoom and the stage-2 renders.
    pub stage2_render: f64,
    /// MVT-2, the action head and the stage-2 search.
    pub mvt2_head: f64,
    /// The whole step.
    pub total: f64,
}

impl StepLatency {
    /// The stages in report order, with their names.
    pub fn stages(&self) -> [(&'static str, f64); 6] {
        [
            ("point_cloud", self.point_cloud),
            ("stage1_render", self.stage1_render),
            ("mvt1", self.mvt1),
            ("mvep", self.mvep),
            ("stage2_render", self.stage2_render),
            ("mvt2_head", self.mvt2_head),
        ]
    }
}

/// One action of a policy.
#[derive(Debug, Clone, PartialEq)]
pub struct PolicyStep {
    /// `[x y z qx qy qz qw gripper_open ignore_collisions]`.
    pub action: [f64; 9],
    /// Per-stage time, for a model.
    pub latency: Option<StepLatency>,
}

/// A policy for closed-loop episodes.
pub trait Policy {
    /// The name tables use (e.g. `run-a (learned views)`).
    fn describe(&self) -> String;
    /// Whether the environment must render camera images for it.
    fn needs_images(&self) -> bool;
    /// A new episode of `spec` begins in `env` (freshly set up).
    fn reset(&mut self, env: &Env, spec: &EpisodeSpec) -> Result<(), EvalError>;
    /// The next action, or `None` when the policy has none left (the episode fails).
    fn act(&mut self, env: &mut Env, step: usize) -> Result<Option<PolicyStep>, EvalError>;
}
