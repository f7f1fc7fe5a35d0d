//! The task's scripted expert as a policy: its keyframe actions for the scene as set up, played
//! in order. Evaluated, it must reach the success rate its demos have on the same seeds; that
//! checks the episode loop, the seeds and the success tests independently of any model.
//!
//! With [`ExpertPolicy::with_noise`] every action gets seeded Gaussian noise
//! ([`super::noise`]): the success left at each noise level is the precision a task needs.

use tvve_sim::Env;

use super::noise::{ActionNoise, noise_seed, perturb_action};
use super::{Policy, PolicyStep};
use crate::EvalError;
use crate::spec::EpisodeSpec;

/// The scripted expert.
#[derive(Debug, Default)]
pub struct ExpertPolicy {
    plan: Vec<[f64; 9]>,
    noise: ActionNoise,
    eval_seed: u64,
    episode_seed: u64,
}

impl ExpertPolicy {
    /// A new expert.
    pub fn new() -> Self {
        Self::default()
    }

    /// The expert with `noise` on every action, drawn per (episode, step) from `eval_seed`.
    pub fn with_noise(noise: ActionNoise, eval_seed: u64) -> Self {
        ExpertPolicy {
            noise,
            eval_seed,
            ..Self::default()
        }
    }

    /// The action noise (zero for the plain expert).
    pub fn noise(&self) -> ActionNoise {
        self.noise
    }
}

impl Policy for ExpertPolicy {
    fn describe(&self) -> String {
        if self.noise.is_zero() {
            return "scripted expert".into();
        }
        format!(
            "scripted expert (noise {} mm, {} deg)",
            self.noise.position_mm, self.noise.rotation_deg
        )
    }

    fn needs_images(&self) -> bool {
        false
    }

    fn reset(&mut self, env: &Env, spec: &EpisodeSpec) -> Result<(), EvalError> {
        self.plan = env.task().expert(&env.world);
        self.episode_seed = spec.seed;
        Ok(())
    }

    fn act(&mut self, _env: &mut Env, step: usize) -> Result<Option<PolicyStep>, EvalError> {
        Ok(self.plan.get(step).map(|action| {
            let seed = noise_seed(self.eval_seed, self.episode_seed, step);
            PolicyStep {
                action: perturb_action(action, self.noise, seed),
                latency: None,
            }
        }))
    }
}

#[cfg(test)]
mod tests {
    use tvve_sim::task::task_by_name;
    use tvve_sim::{Env, EnvOptions};

    use super::*;

    fn env_and_spec() -> (Env, EpisodeSpec) {
        let spec = EpisodeSpec {
            task: "reach_target".into(),
            variation: 0,
            seed: tvve_sim::eval_seed(4),
            instruction: String::new(),
            repeat: 0,
            index: 0,
        };
        let task = task_by_name(&spec.task).unwrap();
        let env = Env::new(task, spec.seed, 0, EnvOptions::blind()).unwrap();
        (env, spec)
    }

    /// The noisy expert's action of a step is the plain expert's with that (episode, step)'s
    /// noise, whatever order the steps are asked in; without noise it is the plain action.
    #[test]
    fn noise_depends_on_episode_and_step_only() {
        let (mut env, spec) = env_and_spec();
        let mut plain = ExpertPolicy::new();
        plain.reset(&env, &spec).unwrap();
        let noise = ActionNoise::new(5.0, 5.0).unwrap();
        let mut noisy = ExpertPolicy::with_noise(noise, 7);
        noisy.reset(&env, &spec).unwrap();
        let mut zero = ExpertPolicy::with_noise(ActionNoise::NONE, 7);
        zero.reset(&env, &spec).unwrap();
        assert_eq!(zero.describe(), plain.describe());
        assert!(noisy.describe().contains("5 mm"), "{}", noisy.describe());
        let n = plain.plan.len();
        assert!(n > 0);
        for step in (0..n).rev() {
            let a = plain.act(&mut env, step).unwrap().unwrap().action;
            let b = noisy.act(&mut env, step).unwrap().unwrap().action;
            let want = perturb_action(&a, noise, noise_seed(7, spec.seed, step));
            assert_eq!(b, want, "step {step}");
            assert_ne!(a, b);
            let c = zero.act(&mut env, step).unwrap().unwrap().action;
            assert_eq!(a.map(f64::to_bits), c.map(f64::to_bits));
        }
        assert!(noisy.act(&mut env, n).unwrap().is_none());
    }
}
