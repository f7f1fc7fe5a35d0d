//! Forward kinematics and the geometric Jacobian of the Franka Emika Panda arm.
//!
//! The chain uses the modified (Craig) Denavit-Hartenberg parameters that Franka Emika publishes
//! for the Panda ("Robot and interface specifications", Franka Control Interface documentation,
//! frankaemika.github.io/docs/control_parameters.html), which franka_description's URDF also
//! encodes: link `i` is `RotX(alpha_{i-1}) TransX(a_{i-1}) RotZ(q_i) TransZ(d_i)`, then the flange
//! sits 0.107 m along the last z axis. The joint limits are the same document's. The tool centre
//! point follows franka_description's `panda_hand_tcp` (and RLBench's `Panda_tip`): the hand is
//! mounted on the flange turned by -pi/4 about the flange z axis, and the TCP is 0.1034 m further
//! along that axis, between the fingertips.

use std::f64::consts::{FRAC_PI_2, FRAC_PI_4};

use nalgebra::{Matrix3, SMatrix, Vector3};
use tvve_geom::{Pose, Quaternion};

/// The number of joints of the arm.
pub const JOINTS: usize = 7;

/// One value per joint, in radians.
pub type JointVector = [f64; JOINTS];

/// Modified-DH `a_{i-1}` of joints 1..=7 (metres).
pub const DH_A: JointVector = [0.0, 0.0, 0.0, 0.0825, -0.0825, 0.0, 0.088];

/// Modified-DH `d_i` of joints 1..=7 (metres).
pub const DH_D: JointVector = [0.333, 0.0, 0.316, 0.0, 0.384, 0.0, 0.0];

/// Modified-DH `alpha_{i-1}` of joints 1..=7 (radians).
pub const DH_ALPHA: JointVector = [
    0.0, -FRAC_PI_2, FRAC_PI_2, FRAC_PI_2, -FRAC_PI_2, FRAC_PI_2, FRAC_PI_2,
];

/// The flange's offset along the z axis of link frame 7 (metres).
pub const FLANGE_OFFSET: f64 = 0.107;

/// The rotation of the hand about the flange z axis (radians).
pub const HAND_ROTATION: f64 = -FRAC_PI_4;

/// The TCP's offset from the flange along the flange z axis (metres).
pub const TCP_OFFSET: f64 = 0.1034;

/// Lower and upper limit of each joint (radians), as Franka Emika publishes them.
pub const JOINT_LIMITS: [(f64, f64); JOINTS] = [
    (-2.8973, 2.8973),
    (-1.7628, 1.7628),
    (-2.8973, 2.8973),
    (-3.0718, -0.0698),
    (-2.8973, 2.8973),
    (-0.0175, 3.7525),
    (-2.8973, 2.8973),
];

/// The "ready" configuration (like RLBench's initial pose): the gripper points straight down;
/// with the base at the identity the TCP is at about (0.307, 0, 0.487), its z axis is world -z
/// and its x axis world +x.
pub const HOME: JointVector = [
    0.0,
    -FRAC_PI_4,
    0.0,
    -3.0 * FRAC_PI_4,
    0.0,
    FRAC_PI_2,
    FRAC_PI_4,
];

// cos/sin of DH_ALPHA, exact (cos(pi/2) in floating point is 6e-17, not 0).
const COS_ALPHA: JointVector = [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
const SIN_ALPHA: JointVector = [0.0, -1.0, 1.0, 1.0, -1.0, 1.0, 1.0];

/// The world frames of the chain as matrices: links 1..=7 (indices 0..7), the flange (7), the TCP (8).
pub(super) struct Chain {
    pub(super) rotations: [Matrix3<f64>; 9],
    pub(super) origins: [Vector3<f64>; 9],
}

/// Kinematics of one Panda arm placed in the world.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PandaKinematics {
    base: Pose,
}

impl PandaKinematics {
    /// An arm whose base (link 0) has world pose `base`.
    pub fn new(base: Pose) -> Self {
        PandaKinematics { base }
    }

    /// The world pose of the arm base (link 0).
    pub fn base(&self) -> &Pose {
        &self.base
    }

    /// World poses of link frames 1..=7 (after each joint's rotation) and the flange: 8 poses.
    pub fn link_frames(&self, q: &JointVector) -> [Pose; 8] {
        let chain = self.chain(q);
        std::array::from_fn(|i| Pose::from_rotation_matrix(&chain.rotations[i], chain.origins[i]))
    }

    /// World pose of the TCP (z axis = approach direction, pointing out of the hand; y axis along
    /// the finger opening direction, as on the Franka hand and RLBench's `Panda_tip`).
    ///
    /// Its orientation is franka_description's `panda_hand_tcp` (hand turned by -pi/4 on the
    /// flange).
    pub fn tcp(&self, q: &JointVector) -> Pose {
        let chain = self.chain(q);
        Pose::from_rotation_matrix(&chain.rotations[8], chain.origins[8])
    }

    /// 6x7 geometric Jacobian of the TCP in the world frame: rows 0-2 linear, 3-5 angular.
    pub fn jacobian(&self, q: &JointVector) -> SMatrix<f64, 6, 7> {
        jacobian_of(&self.chain(q))
    }

    /// Whether every joint is within its limits (inclusive); false for non-finite values.
    pub fn within_limits(q: &JointVector) -> bool {
        q.iter()
            .zip(JOINT_LIMITS)
            .all(|(v, (lo, hi))| (lo..=hi).contains(v))
    }

    /// Clamps every joint into its limits (a NaN joint becomes the middle of its range).
    pub fn clamp_to_limits(q: &mut JointVector) {
        for (v, (lo, hi)) in q.iter_mut().zip(JOINT_LIMITS) {
            *v = if v.is_nan() {
                0.5 * (lo + hi)
            } else {
                v.clamp(lo, hi)
            };
        }
    }

    /// Forward kinematics of every frame, as rotation matrices and origins in the world.
    pub(super) fn chain(&self, q: &JointVector) -> Chain {
        let mut rotations = [Matrix3::identity(); 9];
        let mut origins = [Vector3::zeros(); 9];
        let mut r = self.base.rotation.to_matrix();
        let mut p = self.base.translation;
        for i in 0..JOINTS {
            let (s, c) = q[i].sin_cos();
            let (ca, sa) = (COS_ALPHA[i], SIN_ALPHA[i]);
            #[rustfmt::skip]
            let local = Matrix3::new(
                c, -s, 0.0,
                ca * s, ca * c, -sa,
                sa * s, sa * c, ca,
            );
            p += r * Vector3::new(DH_A[i], -sa * DH_D[i], ca * DH_D[i]);
            r *= local;
            rotations[i] = r;
            origins[i] = p;
        }
        let flange = p + r.column(2) * FLANGE_OFFSET;
        rotations[7] = r;
        origins[7] = flange;
        let (s, c) = HAND_ROTATION.sin_cos();
        #[rustfmt::skip]
        let hand = Matrix3::new(
            c, -s, 0.0,
            s, c, 0.0,
            0.0, 0.0, 1.0,
        );
        rotations[8] = r * hand;
        origins[8] = flange + r.column(2) * TCP_OFFSET;
        Chain { rotations, origins }
    }
}

/// The geometric Jacobian of the TCP of a computed chain.
pub(super) fn jacobian_of(chain: &Chain) -> SMatrix<f64, 6, 7> {
    let tcp = chain.origins[8];
    let mut j = SMatrix::<f64, 6, 7>::zeros();
    for i in 0..JOINTS {
        let axis: Vector3<f64> = chain.rotations[i].column(2).into_owned();
        let linear = axis.cross(&(tcp - chain.origins[i]));
        j.fixed_view_mut::<3, 1>(0, i).copy_from(&linear);
        j.fixed_view_mut::<3, 1>(3, i).copy_from(&axis);
    }
    j
}

/// The rotation vector (axis times angle in `[0, pi]`) of a unit quaternion.
pub(super) fn rotation_vector(q: Quaternion) -> Vector3<f64> {
    let [x, y, z, w] = q.to_xyzw();
    let v = Vector3::new(x, y, z);
    let s = v.norm();
    if s < 1e-300 {
        return Vector3::zeros();
    }
    // w >= 0 for canonical quaternions, so the angle is at most pi.
    v * (2.0 * s.atan2(w) / s)
}

#[cfg(test)]
mod tests {
    use super::*;
    use tvve_geom::SeededRng;

    fn random_q(rng: &mut SeededRng) -> JointVector {
        std::array::from_fn(|i| rng.uniform(JOINT_LIMITS[i].0, JOINT_LIMITS[i].1))
    }

    #[test]
    fn flange_at_zero_is_the_published_value() {
        let base = Pose::from_position_xyzw([0.5, -0.2, 0.75], [0.0, 0.0, 0.3, 0.95]).unwrap();
        for kin in [
            PandaKinematics::new(Pose::IDENTITY),
            PandaKinematics::new(base),
        ] {
            let frames = kin.link_frames(&[0.0; JOINTS]);
            let local = kin.base().inverse().compose(&frames[7]);
            let expected = Vector3::new(0.088, 0.0, 0.926);
            assert!((local.translation - expected).norm() < 1e-12, "{local:?}");
            // At q = 0 the flange looks down: its z axis is the base's -z.
            let z = local.rotation.rotate(Vector3::z());
            assert!((z + Vector3::z()).norm() < 1e-12, "{z:?}");
        }
    }

    #[test]
    fn home_points_the_gripper_down() {
        let kin = PandaKinematics::new(Pose::IDENTITY);
        assert!(PandaKinematics::within_limits(&HOME));
        let tcp = kin.tcp(&HOME);
        let r = tcp.rotation.to_matrix();
        assert!((r.column(2) + Vector3::z()).norm() < 1e-12, "{r}");
        assert!((r.column(0) - Vector3::x()).norm() < 1e-12, "{r}");
        // In front of the base, above the table, like the ready pose (0.307, 0, 0.487 at the TCP).
        let expected = Vector3::new(0.3069, 0.0, 0.4866);
        assert!(
            (tcp.translation - expected).norm() < 1e-3,
            "{:?}",
            tcp.translation
        );
    }

    #[test]
    fn jacobian_matches_finite_differences() {
        let base = Pose::from_position_xyzw([-0.3, 0.1, 0.8], [0.1, -0.2, 0.3, 0.9]).unwrap();
        let kin = PandaKinematics::new(base);
        let mut rng = SeededRng::new(7);
        let h = 1e-6;
        for _ in 0..20 {
            let q = random_q(&mut rng);
            let j = kin.jacobian(&q);
            for i in 0..JOINTS {
                let (mut plus, mut minus) = (q, q);
                plus[i] += h;
                minus[i] -= h;
                let (a, b) = (kin.tcp(&plus), kin.tcp(&minus));
                let linear = (a.translation - b.translation) / (2.0 * h);
                let angular = rotation_vector(a.rotation * b.rotation.inverse()) / (2.0 * h);
                let col = j.column(i);
                assert!((col.fixed_rows::<3>(0) - linear).norm() < 1e-6, "joint {i}");
                assert!(
                    (col.fixed_rows::<3>(3) - angular).norm() < 1e-6,
                    "joint {i}"
                );
            }
        }
    }

    #[test]
    fn link_frames_end_at_the_tcp() {
        let kin = PandaKinematics::new(Pose::IDENTITY);
        let mut rng = SeededRng::new(3);
        let q = random_q(&mut rng);
        let frames = kin.link_frames(&q);
        let hand = Pose {
            rotation: Quaternion::from_axis_angle(Vector3::z(), HAND_ROTATION),
            translation: Vector3::new(0.0, 0.0, TCP_OFFSET),
        };
        let tcp = frames[7].compose(&hand);
        let direct = kin.tcp(&q);
        assert!((tcp.translation - direct.translation).norm() < 1e-12);
        assert!(tcp.rotation.angle_to(direct.rotation) < 1e-9);
        // The first joint only turns about the base z axis at 0.333 m.
        assert!((frames[0].translation - Vector3::new(0.0, 0.0, 0.333)).norm() < 1e-12);
    }

    #[test]
    fn limits_check_and_clamp() {
        assert!(PandaKinematics::within_limits(&HOME));
        let mut q = [0.0; JOINTS];
        assert!(!PandaKinematics::within_limits(&q)); // q4 = 0 is above its upper limit
        q[0] = 10.0;
        q[5] = f64::NAN;
        PandaKinematics::clamp_to_limits(&mut q);
        assert_eq!(q[0], JOINT_LIMITS[0].1);
        assert_eq!(q[3], JOINT_LIMITS[3].1);
        assert_eq!(q[5], 0.5 * (JOINT_LIMITS[5].0 + JOINT_LIMITS[5].1));
        assert!(PandaKinematics::within_limits(&q));
        q[2] = f64::NAN;
        assert!(!PandaKinematics::within_limits(&q));
    }
}
