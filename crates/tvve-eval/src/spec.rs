//! Which episode to play: the task, variation, scene seed and instruction that both the
//! episode loop ([`crate::episode`]) and the policies' reset ([`crate::policy::Policy::reset`])
//! read; and which of an evaluation's episodes one shard plays ([`Shard`]).

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use crate::EvalError;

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

/// Shard `index` of `count` (written `I/N`, `0 <= I < N`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// Which shard, from 0.
    pub index: usize,
    /// How many shards.
    pub count: usize,
}

impl Shard {
    /// Whether the episode at `position` of the unsharded order is this shard's.
    pub fn contains(&self, position: usize) -> bool {
        position % self.count == self.index
    }
}

impl FromStr for Shard {
    type Err = EvalError;

    fn from_str(s: &str) -> Result<Self, EvalError> {
        let bad = || {
            EvalError::option(
                "--shard",
                format!("`{s}` is not I/N with 0 <= I < N (e.g. 0/4 for the first of four)"),
            )
        };
        let (i, n) = s.split_once('/').ok_or_else(bad)?;
        let (index, count) = (
            i.trim().parse().map_err(|_| bad())?,
            n.trim().parse().map_err(|_| bad())?,
        );
        if count == 0 || index >= count {
            return Err(bad());
        }
        Ok(Shard { index, count })
    }
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_parse_and_partition_positions() {
        let s: Shard = "2/3".parse().unwrap();
        assert_eq!(s, Shard { index: 2, count: 3 });
        assert_eq!(s.to_string(), "2/3");
        for bad in ["3/3", "0/0", "1", "a/b", "-1/2"] {
            let e = bad.parse::<Shard>().unwrap_err().to_string();
            assert!(e.contains("--shard") && e.contains(bad), "{e}");
        }
        // Every position belongs to exactly one shard.
        let shards: Vec<Shard> = (0..3).map(|i| Shard { index: i, count: 3 }).collect();
        for p in 0..20 {
            assert_eq!(shards.iter().filter(|s| s.contains(p)).count(), 1);
        }
    }
}
