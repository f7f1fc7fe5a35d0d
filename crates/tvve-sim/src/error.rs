//! Errors of the simulator. An [`SimError::InvalidAction`] ends an episode as a failure, as
//! RLBench does; a [`SimError::PhysicsBlowUp`] marks the episode invalid (never counted).

use thiserror::Error;

/// Why an action could not be executed.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum InvalidAction {
    /// The action vector is not 9 finite numbers.
    #[error("action value {index} is {value} (all 9 values must be finite)")]
    NonFinite {
        /// Index in `[x y z qx qy qz qw gripper_open ignore_collisions]`.
        index: usize,
        /// The value.
        value: f64,
    },
    /// The target position lies outside the workspace bounds.
    #[error("target ({x:.3}, {y:.3}, {z:.3}) is outside the workspace bounds")]
    OutOfBounds {
        /// Target x.
        x: f64,
        /// Target y.
        y: f64,
        /// Target z.
        z: f64,
    },
    /// The quaternion has zero norm.
    #[error("target orientation has zero norm")]
    ZeroQuaternion,
    /// No joint configuration reaches the pose.
    #[error("target pose is unreachable: {0}")]
    Unreachable(String),
    /// Every path to the pose collides (with `ignore_collisions` = 0).
    #[error("no collision-free path to the target ({0})")]
    PathInCollision(String),
}

/// What went wrong in the simulator.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum SimError {
    /// The policy's action was invalid; the episode ends as a failure.
    #[error("invalid action: {0}")]
    InvalidAction(#[from] InvalidAction),
    /// The physics state became non-finite or an object left the room: the episode is invalid.
    #[error("physics blow-up: {object} at {position:?}")]
    PhysicsBlowUp {
        /// The object.
        object: String,
        /// Where it was.
        position: [f64; 3],
    },
    /// A task could not be set up (e.g. an unknown variation).
    #[error("task {task}: {problem}")]
    Task {
        /// Task name.
        task: String,
        /// What is wrong.
        problem: String,
    },
    /// The episode already used its [`crate::MAX_POLICY_STEPS`] policy steps.
    #[error("episode over: {steps} policy steps taken")]
    EpisodeOver {
        /// The limit.
        steps: usize,
    },
    /// A camera could not be built.
    #[error(transparent)]
    Geom(#[from] tvve_geom::GeomError),
}
