//! One closed-loop episode under RLBench's rules: the scene is set up from the episode's seed,
//! the policy acts at most [`MAX_POLICY_STEPS`] times, success is checked after every action,
//! and an invalid action (outside the bounds, unreachable, colliding) ends the episode as a
//! failure. A physics blow-up makes the episode invalid: it is reported, never counted.
//!
//! Each result also compares the policy's first action with the scripted expert's first keyframe
//! on the same scene ([`FirstAction`]): the closed-loop counterpart of held-out validation, which
//! tells whether an episode fails at once or after a good start.

use serde::{Deserialize, Serialize};
use tvve_geom::Quaternion;
use tvve_sim::task::task_by_name;
use tvve_sim::{Env, EnvOptions, MAX_POLICY_STEPS, SimError};

use crate::EvalError;
use crate::policy::{Policy, StepLatency};
pub use crate::spec::EpisodeSpec;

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
    /// The first action against the expert's first keyframe (none if the policy gave none).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub first_action: Option<FirstAction>,
}

/// The policy's first action measured against the expert's first keyframe of the same scene.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FirstAction {
    /// Distance between the two positions, mm.
    pub position_mm: f64,
    /// Angle between the two gripper rotations, degrees.
    pub rotation_deg: f64,
    /// Whether both open (or both close) the gripper.
    pub gripper_agrees: bool,
}

impl FirstAction {
    /// Compares two actions `[x, y, z, qx, qy, qz, qw, gripper_open, ignore_collisions]`; the
    /// rotation error is NaN where a quaternion is not one (zero or non-finite).
    pub fn of(policy: &[f64; 9], expert: &[f64; 9]) -> Self {
        let d: f64 = (0..3).map(|i| (policy[i] - expert[i]).powi(2)).sum();
        let quat = |a: &[f64; 9]| Quaternion::from_xyzw([a[3], a[4], a[5], a[6]]);
        let rotation_deg = match (quat(policy), quat(expert)) {
            (Ok(p), Ok(e)) => p.angle_to(e).to_degrees(),
            _ => f64::NAN,
        };
        FirstAction {
            position_mm: 1000.0 * d.sqrt(),
            rotation_deg,
            gripper_agrees: (policy[7] > 0.5) == (expert[7] > 0.5),
        }
    }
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
    let expert_first = env.task().expert(&env.world).first().copied();
    let mut latency = Vec::new();
    let mut first_action = None;
    let end = |outcome, steps, reason, latency, first_action| EpisodeResult {
        spec: spec.clone(),
        outcome,
        steps,
        reason,
        latency,
        first_action,
    };
    for step in 0..MAX_POLICY_STEPS {
        let Some(act) = policy.act(&mut env, step)? else {
            return Ok(end(Outcome::NoAction, step, None, latency, first_action));
        };
        if step == 0 {
            first_action = expert_first.map(|e| FirstAction::of(&act.action, &e));
        }
        latency.extend(act.latency);
        match env.step(&act.action) {
            Ok(true) => {
                return Ok(end(Outcome::Success, step + 1, None, latency, first_action));
            }
            Ok(false) => {}
            Err(SimError::InvalidAction(why)) => {
                let reason = Some(why.to_string());
                let outcome = Outcome::InvalidAction;
                return Ok(end(outcome, step + 1, reason, latency, first_action));
            }
            Err(e @ SimError::PhysicsBlowUp { .. }) => {
                let reason = Some(e.to_string());
                let outcome = Outcome::PhysicsInvalid;
                return Ok(end(outcome, step + 1, reason, latency, first_action));
            }
            Err(other) => return Err(other.into()),
        }
    }
    Ok(end(
        Outcome::StepLimit,
        MAX_POLICY_STEPS,
        None,
        latency,
        first_action,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn first_action_measures_distance_angle_and_gripper() {
        let expert = [0.1, 0.2, 0.3, 0.0, 0.0, 0.0, 1.0, 1.0, 0.0];
        let same = FirstAction::of(&expert, &expert);
        assert!(same.position_mm < 1e-9 && same.rotation_deg < 1e-6 && same.gripper_agrees);
        // 30 mm off in y, turned 90 degrees about z (q and -q alike), gripper closed.
        let h = std::f64::consts::FRAC_1_SQRT_2;
        for sign in [1.0, -1.0] {
            let policy = [0.1, 0.23, 0.3, 0.0, 0.0, sign * h, sign * h, 0.0, 0.0];
            let m = FirstAction::of(&policy, &expert);
            assert!((m.position_mm - 30.0).abs() < 1e-9);
            assert!((m.rotation_deg - 90.0).abs() < 1e-6, "{}", m.rotation_deg);
            assert!(!m.gripper_agrees);
        }
    }
}
