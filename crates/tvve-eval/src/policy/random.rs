//! Uniformly random keyframe actions (position in the scene bounds, orientation uniform on
//! SO(3), random gripper and collision flags): the floor every table is read against.

use tvve_geom::{SceneBounds, SeededRng};
use tvve_sim::Env;

use super::{Policy, PolicyStep};
use crate::EvalError;
use crate::spec::EpisodeSpec;

/// Random actions, seeded per episode.
#[derive(Debug)]
pub struct RandomPolicy {
    bounds: SceneBounds,
    seed: u64,
    rng: SeededRng,
}

impl RandomPolicy {
    /// Random actions inside `bounds`; episode draws derive from `seed` and the episode's seed.
    pub fn new(bounds: SceneBounds, seed: u64) -> Self {
        RandomPolicy {
            bounds,
            seed,
            rng: SeededRng::new(seed),
        }
    }
}

impl Policy for RandomPolicy {
    fn describe(&self) -> String {
        "random actions".into()
    }

    fn needs_images(&self) -> bool {
        false
    }

    fn reset(&mut self, _env: &Env, spec: &EpisodeSpec) -> Result<(), EvalError> {
        self.rng = SeededRng::new(SeededRng::derive_seed(self.seed, spec.seed, 0));
        Ok(())
    }

    fn act(&mut self, _env: &mut Env, _step: usize) -> Result<Option<PolicyStep>, EvalError> {
        let (lo, hi) = (self.bounds.min(), self.bounds.max());
        let r = &mut self.rng;
        let p: [f64; 3] = std::array::from_fn(|i| r.uniform(lo[i], hi[i]));
        // A point of the unit 4-ball (rejection from the cube), normalised: uniform on the unit
        // quaternions.
        let (q, norm) = loop {
            let q: [f64; 4] = std::array::from_fn(|_| r.uniform(-1.0, 1.0));
            let n = q.iter().map(|v| v * v).sum::<f64>().sqrt();
            if n > 1e-3 && n <= 1.0 {
                break (q, n);
            }
        };
        let flag = |r: &mut SeededRng| (r.below(2) == 1) as u8 as f64;
        let action = [
            p[0],
            p[1],
            p[2],
            q[0] / norm,
            q[1] / norm,
            q[2] / norm,
            q[3] / norm,
            flag(r),
            flag(r),
        ];
        Ok(Some(PolicyStep {
            action,
            latency: None,
        }))
    }
}
