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

/// Shard `index` of `count` (written `I/N`), always with `0 <= index < count`: the command
/// line ([`FromStr`]), shard files (deserialisation) and [`Shard::new`] all check it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(try_from = "ShardFields")]
pub struct Shard {
    index: usize,
    count: usize,
}

/// [`Shard`] as a file holds it, before the check.
#[derive(Deserialize)]
struct ShardFields {
    index: usize,
    count: usize,
}

impl TryFrom<ShardFields> for Shard {
    type Error = EvalError;

    fn try_from(f: ShardFields) -> Result<Self, EvalError> {
        Shard::new(f.index, f.count)
    }
}

impl Shard {
    /// Shard `index` of `count`; an error unless `index < count`.
    pub fn new(index: usize, count: usize) -> Result<Self, EvalError> {
        if index >= count {
            return Err(EvalError::option(
                "--shard",
                format!(
                    "`{index}/{count}` is not I/N with 0 <= I < N (e.g. 0/4 for the first of four)"
                ),
            ));
        }
        Ok(Shard { index, count })
    }

    /// The whole work as one shard (`0/1`).
    pub const WHOLE: Shard = Shard { index: 0, count: 1 };

    /// Which shard, from 0.
    pub fn index(&self) -> usize {
        self.index
    }

    /// How many shards.
    pub fn count(&self) -> usize {
        self.count
    }

    /// Whether item `position` of the unsharded order is this shard's.
    pub fn contains(&self, position: usize) -> bool {
        position % self.count == self.index
    }

    /// How many of the items `0..total` are this shard's.
    pub fn share_of(&self, total: usize) -> usize {
        (total + self.count - 1 - self.index) / self.count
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
        Shard::new(index, count).map_err(|_| bad())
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
        assert_eq!(s, Shard::new(2, 3).unwrap());
        assert_eq!(s.to_string(), "2/3");
        for bad in ["3/3", "0/0", "1", "a/b", "-1/2"] {
            let e = bad.parse::<Shard>().unwrap_err().to_string();
            assert!(e.contains("--shard") && e.contains(bad), "{e}");
        }
        // Every position belongs to exactly one shard, and each shard's share is its count.
        let shards: Vec<Shard> = (0..3).map(|i| Shard::new(i, 3).unwrap()).collect();
        for p in 0..20 {
            assert_eq!(shards.iter().filter(|s| s.contains(p)).count(), 1);
        }
        for total in 0..10 {
            for s in &shards {
                assert_eq!(
                    s.share_of(total),
                    (0..total).filter(|&p| s.contains(p)).count()
                );
            }
        }
        // A shard file cannot smuggle in an impossible shard.
        for bad in [r#"{"index": 3, "count": 3}"#, r#"{"index": 0, "count": 0}"#] {
            assert!(serde_json::from_str::<Shard>(bad).is_err(), "{bad}");
        }
        let good: Shard = serde_json::from_str(r#"{"index": 1, "count": 3}"#).unwrap();
        assert_eq!(good, shards[1]);
    }
}
