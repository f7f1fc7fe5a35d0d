//! Watching inference steps from outside: `tvve eval`, `tvve serve` and `tvve viz` hand each
//! step's observation, action and trace to a [`StepObserver`] (a Rerun recording, for one) that
//! this crate knows nothing about.

use super::{ActTrace, Action, Observation};

/// Where a step sits, for a viewer's timelines and labels.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StepContext<'a> {
    /// The task.
    pub task: &'a str,
    /// The instruction the policy was given.
    pub instruction: &'a str,
    /// The episode (`tvve eval`), the request number (`tvve serve`) or 0 (`tvve viz`).
    pub episode: usize,
    /// The policy step within the episode (keyframes so far).
    pub step: usize,
    /// Which stage-2 views ran: `learned`, `fixed` or `random`.
    pub views: &'a str,
}

/// Receives every inference step of an evaluation, a server or a visualisation.
pub trait StepObserver: Send {
    /// One step: what the policy was given, what it did and what it saw.
    fn observe(
        &mut self,
        context: &StepContext<'_>,
        observation: &Observation,
        action: &Action,
        trace: &ActTrace,
    ) -> Result<(), ObserverError>;

    /// Writes out what is buffered (called once at the end).
    fn finish(&mut self) -> Result<(), ObserverError> {
        Ok(())
    }
}

/// Why an observer failed (it names its file).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct ObserverError(pub String);
