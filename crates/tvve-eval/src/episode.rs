//! One closed-loop episode under RLBench's rules: the scene is set up from the episode's seed,
//! the policy acts at most [`MAX_POLICY_STEPS`] times, success is checked after every action,
//! and an invalid action (outside the bounds, unreachable, colliding) ends the episode as a
//! failure. A physics blow-up makes the episode invalid: it is reported, never counted.

use serde::{Deserialize, Serialize};
use tvve_sim::task::task_by_name;
use tvve_sim::{Env, EnvOptions, MAX_POLICY_STEPS, SimError};

use crate::EvalError;
use crate::policy::{Policy, StepLatency};

/// Which episode to play.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EpisodeSpec {
    /// Task name.
    pub task: String,
    /// Variation.
    pub variation: usize,
    /// Scene seed (an evaluation seed, see [`tvve_sim::eval_seed`]).
    pub seed: u64,
    /// The instruction given to the policy (one of the variation's phrasings).
    pub instruction: String,
    /// Repeat index.
    pub repeat: usize,
    /// Episode index within the repeat.
    pub index: usize,
}

/// How an episode ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Outcome {
    /// The task's success condition held after an action.
    Success,
    /// The policy's action could not be executed (RLBench counts it a failure).
    InvalidAction,
    /// All policy steps were used without success.
    StepLimit,
    /// The policy had no further action.
    NoAction,
    /// The physics blew up: the episode is invalid and not counted.
    PhysicsInvalid,
}

/// The result of one episode.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EpisodeResult {
    /// What was played.
    pub spec: EpisodeSpec,
    /// How it ended.
    pub outcome: Outcome,
    /// Policy steps taken.
    pub steps: usize,
    /// Why it ended, for invalid actions and blow-ups.
    pub reason: Option<String>,
    /// Per-step latency (model policies).
    pub latency: Vec<StepLatency>,
}

impl EpisodeResult {
    /// Whether the episode counts toward the success rate.
    pub fn counted(&self) -> bool {
        self.outcome != Outcome::PhysicsInvalid
    }
}

/// Plays `spec` with `policy` in an environment with `options`.
pub fn run_episode(
    policy: &mut dyn Policy,
    spec: &EpisodeSpec,
    options: &EnvOptions,
) -> Result<EpisodeResult, EvalError> {
    let task = task_by_name(&spec.task)
        .ok_or_else(|| EvalError::option("--tasks", format!("unknown task `{}`", spec.task)))?;
    let options = EnvOptions {
        render: policy.needs_images(),
        ..options.clone()
    };
    let mut env = Env::new(task, spec.seed, spec.variation, options)?;
    policy.reset(&env, spec)?;
    let mut latency = Vec::new();
    let end = |outcome, steps, reason, latency| EpisodeResult {
        spec: spec.clone(),
        outcome,
        steps,
        reason,
        latency,
    };
    for step in 0..MAX_POLICY_STEPS {
        let Some(act) = policy.act(&mut env, step)? else {
            return Ok(end(Outcome::NoAction, step, None, latency));
        };
        latency.extend(act.latency);
        match env.step(&act.action) {
            Ok(true) => return Ok(end(Outcome::Success, step + 1, None, latency)),
            Ok(false) => {}
            Err(SimError::InvalidAction(why)) => {
                let reason = Some(why.to_string());
                return Ok(end(Outcome::InvalidAction, step + 1, reason, latency));
            }
            Err(e @ SimError::PhysicsBlowUp { .. }) => {
                let reason = Some(e.to_string());
                return Ok(end(Outcome::PhysicsInvalid, step + 1, reason, latency));
            }
            Err(other) => return Err(other.into()),
        }
    }
    Ok(end(Outcome::StepLimit, MAX_POLICY_STEPS, None, latency))
}
