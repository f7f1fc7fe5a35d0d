//! Seeded Gaussian noise on keyframe actions, for measuring how precise a policy must be: the
//! expert's actions with noise of a known size show the success each task keeps at that error.
//!
//! - position: `N(0, σ_mm)` per axis (isotropic), added to `x y z` (metres);
//! - rotation: a rotation vector with `N(0, σ_deg)` per component (world axes), turned into a
//!   small rotation and composed on the left of the action's quaternion (a world-frame error);
//! - the gripper and collision flags are never touched.
//!
//! Each action's draws come from their own stream, [`noise_seed`]`(evaluation seed, episode
//! seed, step)`, so the noise of an (episode, step) does not depend on what ran before, and the
//! same six standard normals are drawn at every noise level (levels are paired: only the scale
//! changes). A zero σ leaves its part of the action bit-identical.

use nalgebra::Vector3;
use tvve_geom::{Quaternion, SeededRng};

use crate::EvalError;

/// Stream tag of the action noise, so it never shares a seed with other draws of the same
/// evaluation seed and episode (e.g. the random policy's).
const NOISE_STREAM: u64 = 0x4E01_5E00_AC71_0000;

/// Standard deviations of the action noise.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ActionNoise {
    /// Position noise per axis, millimetres.
    pub position_mm: f64,
    /// Rotation noise per rotation-vector component, degrees.
    pub rotation_deg: f64,
}

impl ActionNoise {
    /// No noise.
    pub const NONE: ActionNoise = ActionNoise {
        position_mm: 0.0,
        rotation_deg: 0.0,
    };

    /// Noise of these standard deviations; each must be finite and non-negative (the error names
    /// the CLI flag, `--noise-mm` or `--noise-deg`, and the value).
    pub fn new(position_mm: f64, rotation_deg: f64) -> Result<Self, EvalError> {
        for (flag, v) in [("--noise-mm", position_mm), ("--noise-deg", rotation_deg)] {
            if !v.is_finite() || v < 0.0 {
                return Err(EvalError::option(
                    flag,
                    format!("{v} is not a standard deviation (finite and >= 0)"),
                ));
            }
        }
        Ok(ActionNoise {
            position_mm,
            rotation_deg,
        })
    }

    /// Whether both parts are zero (the action passes unchanged).
    pub fn is_zero(&self) -> bool {
        self.position_mm == 0.0 && self.rotation_deg == 0.0
    }
}

/// The seed of the noise on the action of `step` in the episode with scene seed `episode_seed`,
/// under evaluation seed `eval_seed`.
pub fn noise_seed(eval_seed: u64, episode_seed: u64, step: usize) -> u64 {
    SeededRng::derive_seed(eval_seed ^ NOISE_STREAM, episode_seed, step as u64)
}

/// Six independent standard normals (Box-Muller on three pairs of uniforms).
fn standard_normals(rng: &mut SeededRng) -> [f64; 6] {
    let mut out = [0.0; 6];
    for pair in out.chunks_exact_mut(2) {
        // 1 - u is in (0, 1]: the logarithm stays finite.
        let r = (-2.0 * (1.0 - rng.next_f64()).ln()).sqrt();
        let (s, c) = (std::f64::consts::TAU * rng.next_f64()).sin_cos();
        pair[0] = r * c;
        pair[1] = r * s;
    }
    out
}

/// `action` (`[x y z qx qy qz qw gripper_open ignore_collisions]`) with `noise` drawn from
/// `seed` (see [`noise_seed`]). A quaternion that cannot be read (zero or non-finite) is left as
/// it is, for the simulator to reject.
pub fn perturb_action(action: &[f64; 9], noise: ActionNoise, seed: u64) -> [f64; 9] {
    let mut out = *action;
    if noise.is_zero() {
        return out;
    }
    let z = standard_normals(&mut SeededRng::new(seed));
    if noise.position_mm > 0.0 {
        let sigma = noise.position_mm / 1000.0;
        for i in 0..3 {
            out[i] += sigma * z[i];
        }
    }
    if noise.rotation_deg > 0.0
        && let Ok(q) = Quaternion::from_xyzw([action[3], action[4], action[5], action[6]])
    {
        let sigma = noise.rotation_deg.to_radians();
        let r = Vector3::new(z[3], z[4], z[5]) * sigma;
        let dq = Quaternion::from_axis_angle(r, r.norm());
        out[3..7].copy_from_slice(&(dq * q).to_xyzw());
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An expert-like action: the gripper pointing down, closed, collisions ignored.
    const ACTION: [f64; 9] = [0.25, -0.1, 0.9, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0];

    /// The rotation vector (radians) of a unit quaternion (`|angle| < pi`).
    fn rotation_vector(q: Quaternion) -> Vector3<f64> {
        let [x, y, z, w] = q.to_xyzw();
        let v = Vector3::new(x, y, z);
        let n = v.norm();
        if n < 1e-15 {
            return Vector3::zeros();
        }
        v / n * 2.0 * n.atan2(w)
    }

    fn std_of(values: &[f64]) -> (f64, f64) {
        let n = values.len() as f64;
        let mean = values.iter().sum::<f64>() / n;
        let var = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0);
        (mean, var.sqrt())
    }

    #[test]
    fn same_seed_same_noise_other_seed_other_noise() {
        let noise = ActionNoise::new(5.0, 5.0).unwrap();
        let a = perturb_action(&ACTION, noise, noise_seed(0, 123, 2));
        let b = perturb_action(&ACTION, noise, noise_seed(0, 123, 2));
        assert_eq!(a.map(f64::to_bits), b.map(f64::to_bits));
        for other in [
            noise_seed(0, 123, 3),
            noise_seed(0, 124, 2),
            noise_seed(1, 123, 2),
        ] {
            let c = perturb_action(&ACTION, noise, other);
            assert_ne!(
                a[..3],
                c[..3],
                "another (seed, episode, step) draws other noise"
            );
        }
        assert_ne!(a[..7], ACTION[..7]);
        assert_eq!(a[7..], ACTION[7..], "gripper and collision flags untouched");
    }

    fn bits(v: &[f64]) -> Vec<u64> {
        v.iter().map(|x| x.to_bits()).collect()
    }

    #[test]
    fn zero_noise_is_bit_identical() {
        for seed in [0, 1, u64::MAX] {
            let out = perturb_action(&ACTION, ActionNoise::NONE, seed);
            assert_eq!(bits(&out), bits(&ACTION));
        }
        // Each part alone leaves the other part bit-identical.
        let pos = perturb_action(&ACTION, ActionNoise::new(10.0, 0.0).unwrap(), 7);
        assert_eq!(bits(&pos[3..]), bits(&ACTION[3..]));
        assert_ne!(pos[..3], ACTION[..3]);
        let rot = perturb_action(&ACTION, ActionNoise::new(0.0, 10.0).unwrap(), 7);
        assert_eq!(bits(&rot[..3]), bits(&ACTION[..3]));
        assert_eq!(bits(&rot[7..]), bits(&ACTION[7..]));
        assert_ne!(rot[3..7], ACTION[3..7]);
    }

    /// 20 000 actions: 60 000 samples per part, so the sample std has a relative standard error
    /// of about 1 / sqrt(2 * 60 000) = 0.3 %; the tolerance is 3 % of σ (10 standard errors),
    /// and the mean must be within 3 % of σ of zero.
    #[test]
    fn sample_std_matches_sigma() {
        let (mm, deg) = (10.0, 8.0);
        let noise = ActionNoise::new(mm, deg).unwrap();
        let q0 = Quaternion::from_xyzw([ACTION[3], ACTION[4], ACTION[5], ACTION[6]]).unwrap();
        let (mut dp, mut dr) = (Vec::new(), Vec::new());
        for step in 0..20_000 {
            let out = perturb_action(&ACTION, noise, noise_seed(3, 99, step));
            dp.extend((0..3).map(|i| (out[i] - ACTION[i]) * 1000.0));
            let q = Quaternion::from_xyzw([out[3], out[4], out[5], out[6]]).unwrap();
            let r = rotation_vector(q * q0.inverse());
            dr.extend(r.iter().map(|v| v.to_degrees()));
        }
        let (mean, std) = std_of(&dp);
        assert!(
            (std - mm).abs() < 0.03 * mm,
            "position std {std} mm, want {mm}"
        );
        assert!(mean.abs() < 0.03 * mm, "position mean {mean} mm");
        let (mean, std) = std_of(&dr);
        assert!(
            (std - deg).abs() < 0.03 * deg,
            "rotation std {std} deg, want {deg}"
        );
        assert!(mean.abs() < 0.03 * deg, "rotation mean {mean} deg");
    }

    #[test]
    fn bad_sigmas_name_the_flag_and_value() {
        let e = ActionNoise::new(-1.0, 0.0).unwrap_err().to_string();
        assert!(e.contains("--noise-mm") && e.contains("-1"), "{e}");
        let e = ActionNoise::new(0.0, f64::NAN).unwrap_err().to_string();
        assert!(e.contains("--noise-deg") && e.contains("NaN"), "{e}");
        let e = ActionNoise::new(f64::INFINITY, 0.0)
            .unwrap_err()
            .to_string();
        assert!(e.contains("--noise-mm") && e.contains("inf"), "{e}");
        assert!(ActionNoise::new(0.0, 0.0).unwrap().is_zero());
    }
}
