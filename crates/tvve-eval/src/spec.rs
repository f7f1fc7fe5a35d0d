//! Which episode to play: the task, variation, scene seed and instruction that both the
//! episode loop ([`crate::episode`]) and the policies' reset ([`crate::policy::Policy::reset`])
//! read.

use serde::{Deserialize, Serialize};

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
