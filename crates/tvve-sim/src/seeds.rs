//! Episode seeds: training and evaluation seeds are disjoint by construction. Demos for training
//! use seeds below [`EVAL_SEED_BASE`] (`tvve sim gen` refuses others); evaluation episode `k`
//! uses [`eval_seed`]`(k)` = `EVAL_SEED_BASE + k`. Every random choice of a scene (object poses,
//! colours, perturbation factors) derives from its seed, so no evaluation scene can be a
//! training scene.

/// The first evaluation seed (2^32): far above any training seed.
pub const EVAL_SEED_BASE: u64 = 1 << 32;

/// The seed of evaluation episode `k`.
pub fn eval_seed(k: u64) -> u64 {
    EVAL_SEED_BASE + k
}

/// Whether `seed` may be used for training demos.
pub fn is_training_seed(seed: u64) -> bool {
    seed < EVAL_SEED_BASE
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn training_and_evaluation_seeds_are_disjoint() {
        assert!(is_training_seed(0) && is_training_seed(EVAL_SEED_BASE - 1));
        assert!((0..1000).all(|k| !is_training_seed(eval_seed(k))));
    }
}
