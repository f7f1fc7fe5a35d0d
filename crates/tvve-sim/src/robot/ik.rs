//! Inverse kinematics of the Panda's TCP: a 6-DoF pose to joint angles.
//!
//! The solver is Levenberg-Marquardt on the pose residual (position error in metres, rotation
//! vector in radians, both in the world frame) with the damping of Sugihara ("Solvability-
//! unconcerned inverse kinematics by the Levenberg-Marquardt method", IEEE T-RO 27(5), 2011):
//! `(J^T W J + (mu E + lambda) I) dq = J^T W e` with `E = e^T W e / 2`, so that it damps hard far
//! from the goal or near singularities and becomes Gauss-Newton close to the goal; `mu` adapts
//! (down on a step that lowers `E`, up on one that does not). Joints that sit at a limit and would
//! be pushed past it are held still for the step, and every step is clamped into the joint limits
//! ([`JOINT_LIMITS`](super::JOINT_LIMITS)). When a descent stalls, it restarts from
//! deterministic perturbations of the start, growing from small to the whole joint range, drawn
//! from a [`SeededRng`] seeded by [`IkOptions::seed`]: the same inputs give the same bits.

use nalgebra::{SMatrix, SVector, Vector3};
use tvve_geom::{Pose, Quaternion, SeededRng};

use super::panda::{Chain, HOME, JOINT_LIMITS, JOINTS, JointVector, PandaKinematics};
use super::panda::{jacobian_of, rotation_vector};

/// How much a radian of rotation error weighs against a metre of position error.
const ROTATION_WEIGHT: f64 = 0.5;
/// The constant part of the damping (keeps the normal equations well posed at singularities).
const DAMPING_BIAS: f64 = 1e-6;
/// Bounds of the adaptive damping multiplier; above the upper one a descent has stalled.
const MU_MIN: f64 = 1e-3;
const MU_MAX: f64 = 1e8;
/// A descent also stops after this many accepted steps in a row that barely lower the cost.
const STALL_STEPS: usize = 8;

/// Settings of [`solve_ik`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IkOptions {
    /// Damped steps (forward-kinematics evaluations) per descent.
    pub max_iterations: usize,
    /// Extra descents from perturbed starts after the first one fails.
    pub restarts: usize,
    /// Success when the TCP is this close to the target (metres)...
    pub position_tolerance: f64,
    /// ...and its rotation this close (radians).
    pub rotation_tolerance: f64,
    /// Seed of the perturbations of the restarts.
    pub seed: u64,
}

impl Default for IkOptions {
    fn default() -> Self {
        IkOptions {
            max_iterations: 200,
            restarts: 8,
            position_tolerance: 1e-4,
            rotation_tolerance: 1e-3,
            seed: 0,
        }
    }
}

/// Why [`solve_ik`] found no configuration.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum IkError {
    /// The target has a NaN or infinite component.
    #[error("target pose is not finite")]
    NonFinite,
    /// No descent reached the tolerances; the errors are those of the best configuration found.
    #[error("unreachable: best solution is {position_error} m and {rotation_error} rad away")]
    Unreachable {
        /// Distance of the best TCP position from the target (metres).
        position_error: f64,
        /// Angle of the best TCP rotation from the target (radians).
        rotation_error: f64,
    },
}

/// Joint angles, within [`JOINT_LIMITS`], that put `kin`'s TCP at `target` (a world pose).
///
/// The descent starts at `start` (clamped into the limits; a non-finite start is replaced by
/// [`HOME`]), so a nearby start gives a nearby solution of the redundant arm.
pub fn solve_ik(
    kin: &PandaKinematics,
    target: &Pose,
    start: &JointVector,
    options: &IkOptions,
) -> Result<JointVector, IkError> {
    let finite = target.translation.iter().all(|v| v.is_finite())
        && target.rotation.to_xyzw().iter().all(|v| v.is_finite());
    if !finite {
        return Err(IkError::NonFinite);
    }
    let mut seed = if start.iter().all(|v| v.is_finite()) {
        *start
    } else {
        HOME
    };
    PandaKinematics::clamp_to_limits(&mut seed);
    let goal = Goal {
        position: target.translation,
        rotation: target.rotation,
    };
    let mut rng = SeededRng::new(options.seed);
    let mut best: Option<Descent> = None;
    for attempt in 0..=options.restarts {
        let q0 = if attempt == 0 {
            seed
        } else {
            perturb(
                &seed,
                (attempt as f64 / options.restarts as f64).sqrt(),
                &mut rng,
            )
        };
        let run = descend(kin, &goal, q0, options);
        if run.converged(options) {
            return Ok(run.q);
        }
        if best.as_ref().is_none_or(|b| run.cost < b.cost) {
            best = Some(run);
        }
    }
    let best = best.expect("at least one descent runs");
    Err(IkError::Unreachable {
        position_error: best.position_error,
        rotation_error: best.rotation_error,
    })
}

struct Goal {
    position: Vector3<f64>,
    rotation: Quaternion,
}

/// The outcome of one descent: where it ended and how far that is from the goal.
struct Descent {
    q: JointVector,
    cost: f64,
    position_error: f64,
    rotation_error: f64,
}

impl Descent {
    fn converged(&self, options: &IkOptions) -> bool {
        self.position_error < options.position_tolerance
            && self.rotation_error < options.rotation_tolerance
    }
}

/// A configuration, its chain and its weighted residual.
struct State {
    q: JointVector,
    chain: Chain,
    residual: SVector<f64, 6>,
    cost: f64,
}

impl State {
    fn new(kin: &PandaKinematics, goal: &Goal, q: JointVector) -> State {
        let chain = kin.chain(&q);
        let position = goal.position - chain.origins[8];
        let current = Quaternion::from_matrix(&chain.rotations[8]);
        let rotation = rotation_vector(goal.rotation * current.inverse()) * ROTATION_WEIGHT;
        let residual = SVector::<f64, 6>::new(
            position.x, position.y, position.z, rotation.x, rotation.y, rotation.z,
        );
        let cost = 0.5 * residual.norm_squared();
        State {
            q,
            chain,
            residual,
            cost,
        }
    }

    fn outcome(&self) -> Descent {
        Descent {
            q: self.q,
            cost: self.cost,
            position_error: self.residual.fixed_rows::<3>(0).norm(),
            rotation_error: self.residual.fixed_rows::<3>(3).norm() / ROTATION_WEIGHT,
        }
    }
}

/// One Levenberg-Marquardt descent from `q0`.
fn descend(kin: &PandaKinematics, goal: &Goal, q0: JointVector, options: &IkOptions) -> Descent {
    let mut state = State::new(kin, goal, q0);
    let mut mu = 1.0;
    let mut stalled = 0;
    let (mut hessian, mut gradient) = normal_equations(&state);
    for _ in 0..options.max_iterations {
        if state.outcome().converged(options) {
            break;
        }
        let damping = mu * state.cost + DAMPING_BIAS;
        let Some(step) = limited_step(&state.q, &hessian, &gradient, damping) else {
            break; // not reachable with a positive damping, but never loop on NaNs
        };
        let mut q = state.q;
        for (v, dv) in q.iter_mut().zip(step.iter()) {
            *v += dv;
        }
        PandaKinematics::clamp_to_limits(&mut q);
        let next = State::new(kin, goal, q);
        if next.cost < state.cost {
            stalled = if next.cost > state.cost * (1.0 - 1e-6) {
                stalled + 1
            } else {
                0
            };
            state = next;
            (hessian, gradient) = normal_equations(&state);
            mu = (mu * 0.25).max(MU_MIN);
            if stalled >= STALL_STEPS {
                break;
            }
        } else {
            mu *= 8.0;
            if mu > MU_MAX {
                break;
            }
        }
    }
    state.outcome()
}

/// The damped step, with the joints that sit at a limit and would move past it held still
/// (a clamped step would otherwise bend the direction of the others).
fn limited_step(
    q: &JointVector,
    hessian: &SMatrix<f64, 7, 7>,
    gradient: &SVector<f64, 7>,
    damping: f64,
) -> Option<SVector<f64, 7>> {
    let mut held = [false; JOINTS];
    loop {
        let mut h = *hessian;
        let mut g = *gradient;
        for i in 0..JOINTS {
            if held[i] {
                h.row_mut(i).fill(0.0);
                h.column_mut(i).fill(0.0);
                g[i] = 0.0;
            }
            h[(i, i)] += damping;
        }
        let step = h.cholesky()?.solve(&g);
        let mut changed = false;
        for i in 0..JOINTS {
            let (lo, hi) = JOINT_LIMITS[i];
            let blocked = (q[i] <= lo && step[i] < 0.0) || (q[i] >= hi && step[i] > 0.0);
            if blocked && !held[i] {
                held[i] = true;
                changed = true;
            }
        }
        if !changed {
            return Some(step);
        }
    }
}

/// `J^T W J` and `J^T W e` of a state (W weighs the rotation rows).
fn normal_equations(state: &State) -> (SMatrix<f64, 7, 7>, SVector<f64, 7>) {
    let mut j = jacobian_of(&state.chain);
    for r in 3..6 {
        for c in 0..JOINTS {
            j[(r, c)] *= ROTATION_WEIGHT;
        }
    }
    let jt = j.transpose();
    (jt * j, jt * state.residual)
}

/// A start drawn uniformly within `spread` (0..=1) of each joint's half range around `seed`,
/// intersected with the limits.
fn perturb(seed: &JointVector, spread: f64, rng: &mut SeededRng) -> JointVector {
    std::array::from_fn(|i| {
        let (lo, hi) = JOINT_LIMITS[i];
        let half = 0.5 * (hi - lo) * spread;
        rng.uniform((seed[i] - half).max(lo), (seed[i] + half).min(hi))
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn kin() -> PandaKinematics {
        let base = Pose::from_position_xyzw([-0.3, 0.0, 0.75], [0.0, 0.0, 0.0, 1.0]).unwrap();
        PandaKinematics::new(base)
    }

    fn random_q(rng: &mut SeededRng) -> JointVector {
        std::array::from_fn(|i| rng.uniform(JOINT_LIMITS[i].0, JOINT_LIMITS[i].1))
    }

    fn assert_reaches(kin: &PandaKinematics, q: &JointVector, target: &Pose) {
        assert!(PandaKinematics::within_limits(q), "{q:?}");
        let tcp = kin.tcp(q);
        assert!((tcp.translation - target.translation).norm() < 1e-3);
        assert!(tcp.rotation.angle_to(target.rotation) < 0.5f64.to_radians());
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]
        #[test]
        fn reaches_poses_of_random_configurations(
            q in prop::array::uniform7(0.0f64..1.0)
                .prop_map(|u| std::array::from_fn::<f64, JOINTS, _>(|i| {
                    let (lo, hi) = JOINT_LIMITS[i];
                    lo + (hi - lo) * u[i]
                })),
            noise in prop::array::uniform7(-0.3f64..0.3),
        ) {
            let kin = kin();
            let target = kin.tcp(&q);
            let mut start = q;
            for (s, n) in start.iter_mut().zip(noise) {
                *s += n;
            }
            let solution = solve_ik(&kin, &target, &start, &IkOptions::default()).unwrap();
            assert_reaches(&kin, &solution, &target);
        }
    }

    #[test]
    fn reaches_random_targets_from_home() {
        let kin = kin();
        let mut rng = SeededRng::new(11);
        let n = 40;
        let mut solved = 0;
        for _ in 0..n {
            let target = kin.tcp(&random_q(&mut rng));
            if let Ok(q) = solve_ik(&kin, &target, &HOME, &IkOptions::default()) {
                assert_reaches(&kin, &q, &target);
                solved += 1;
            }
        }
        assert!(solved >= n - 2, "{solved}/{n}");
    }

    #[test]
    fn far_target_is_unreachable() {
        let kin = kin();
        let mut target = kin.tcp(&HOME);
        target.translation = kin.base().translation + Vector3::new(2.0, 0.0, 0.0);
        match solve_ik(&kin, &target, &HOME, &IkOptions::default()) {
            Err(IkError::Unreachable { position_error, .. }) => {
                assert!(position_error > 0.9, "{position_error}");
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn non_finite_target_is_rejected() {
        let kin = kin();
        let mut target = kin.tcp(&HOME);
        target.translation.y = f64::NAN;
        let err = solve_ik(&kin, &target, &HOME, &IkOptions::default()).unwrap_err();
        assert_eq!(err, IkError::NonFinite);
        assert_eq!(err.to_string(), "target pose is not finite");
    }

    #[test]
    fn is_deterministic() {
        let kin = kin();
        let mut rng = SeededRng::new(5);
        for _ in 0..5 {
            let target = kin.tcp(&random_q(&mut rng));
            let a = solve_ik(&kin, &target, &HOME, &IkOptions::default());
            let b = solve_ik(&kin, &target, &HOME, &IkOptions::default());
            match (a, b) {
                (Ok(a), Ok(b)) => assert_eq!(a.map(f64::to_bits), b.map(f64::to_bits)),
                (a, b) => assert_eq!(format!("{a:?}"), format!("{b:?}")),
            }
        }
    }
}
