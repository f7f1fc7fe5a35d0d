//! The task's scripted expert as a policy: its keyframe actions for the scene as set up, played
//! in order. Evaluated, it must reach the success rate its demos have on the same seeds; that
//! checks the episode loop, the seeds and the success tests independently of any model.

use tvve_sim::Env;

use super::{Policy, PolicyStep};
use crate::EvalError;
use crate::episode::EpisodeSpec;

/// The scripted expert.
#[derive(Debug, Default)]
pub struct ExpertPolicy {
    plan: Vec<[f64; 9]>,
}

impl ExpertPolicy {
    /// A new expert.
    pub fn new() -> Self {
        Self::default()
    }
}

impl Policy for ExpertPolicy {
    fn describe(&self) -> String {
        "scripted expert".into()
    }

    fn needs_images(&self) -> bool {
        false
    }

    fn reset(&mut self, env: &Env, _spec: &EpisodeSpec) -> Result<(), EvalError> {
        self.plan = env.task().expert(&env.world);
        Ok(())
    }

    fn act(&mut self, _env: &mut Env, step: usize) -> Result<Option<PolicyStep>, EvalError> {
        Ok(self.plan.get(step).map(|&action| PolicyStep {
            action,
            latency: None,
        }))
    }
}
