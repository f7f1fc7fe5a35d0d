//! Extrinsic "xyz" Euler angles in degrees, exactly as scipy's `Rotation.as_euler("xyz",
//! degrees=True)` returns them (RVT-2 `mvt/aug_utils.py` calls it with the lowercase, extrinsic
//! sequence), and RVT-2's `sensitive_gimble_fix`.
//!
//! Extrinsic xyz means R = Rz(c) * Ry(b) * Rx(a) for angles `[a, b, c]`; scipy returns
//! a, c in [-180, 180] and b in [-90, 90]. At gimbal lock (|b| = 90) only a -/+ c is defined and
//! scipy sets c = 0; we do the same.

use nalgebra::{Matrix3, Vector3};

use super::Quaternion;

/// scipy's gimbal-lock tolerance on the middle angle, in radians (`_compute_euler_from_quat`).
const GIMBAL_EPS_RAD: f64 = 1e-7;

/// Extrinsic xyz Euler angles `[a, b, c]` in degrees of `q`, as scipy `as_euler("xyz", degrees=True)`.
pub fn euler_xyz_degrees(q: Quaternion) -> [f64; 3] {
    let m = q.to_matrix();
    // b from atan2 rather than asin keeps full precision near +-90 degrees.
    let b = (-m[(2, 0)]).atan2(m[(0, 0)].hypot(m[(1, 0)]));
    let (a, c) = if (b - std::f64::consts::FRAC_PI_2).abs() <= GIMBAL_EPS_RAD {
        // R = Ry(90) Rx(a - c): only a - c is observable, take c = 0.
        (m[(0, 1)].atan2(m[(1, 1)]), 0.0)
    } else if (b + std::f64::consts::FRAC_PI_2).abs() <= GIMBAL_EPS_RAD {
        // R = Ry(-90) Rx(a + c).
        ((-m[(0, 1)]).atan2(m[(1, 1)]), 0.0)
    } else {
        (m[(2, 1)].atan2(m[(2, 2)]), m[(1, 0)].atan2(m[(0, 0)]))
    };
    [a.to_degrees(), b.to_degrees(), c.to_degrees()]
}

/// The rotation of extrinsic xyz Euler angles in degrees, as scipy `from_euler("xyz", e, degrees=True)`.
pub fn quat_from_euler_xyz_degrees(euler: [f64; 3]) -> Quaternion {
    let [a, b, c] = euler.map(f64::to_radians);
    let rx = Quaternion::from_axis_angle(Vector3::x(), a);
    let ry = Quaternion::from_axis_angle(Vector3::y(), b);
    let rz = Quaternion::from_axis_angle(Vector3::z(), c);
    rz * (ry * rx)
}

/// The rotation matrix of extrinsic xyz Euler angles in degrees.
pub fn matrix_from_euler_xyz_degrees(euler: [f64; 3]) -> Matrix3<f64> {
    quat_from_euler_xyz_degrees(euler).to_matrix()
}

/// RVT-2's `sensitive_gimble_fix`: a middle angle within 1 degree of +-90 is snapped to +-90 and
/// the angles are re-derived, so the first angle absorbs the unobservable third one (which
/// becomes 0). Without it, tiny noise near gimbal lock scatters the x and z bins.
pub fn gimbal_fix(euler: [f64; 3]) -> [f64; 3] {
    let b = euler[1];
    let snapped = if 89.0 < b && b < 91.0 {
        90.0
    } else if -91.0 < b && b < -89.0 {
        -90.0
    } else {
        return euler;
    };
    euler_xyz_degrees(quat_from_euler_xyz_degrees([euler[0], snapped, euler[2]]))
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn assert_close(a: [f64; 3], b: [f64; 3], tol: f64) {
        for i in 0..3 {
            assert!((a[i] - b[i]).abs() < tol, "{a:?} vs {b:?}");
        }
    }

    /// Expected values from scipy 1.17.1:
    /// ```python
    /// from scipy.spatial.transform import Rotation as R
    /// R.from_euler('xyz', [30, 90, 20], degrees=True).as_euler('xyz', degrees=True)   # [10, 90, 0]
    /// R.from_euler('xyz', [30, -90, 20], degrees=True).as_euler('xyz', degrees=True)  # [50, -90, 0]
    /// R.from_euler('xyz', [10, 20, 30], degrees=True).as_matrix()
    /// ```
    #[test]
    fn matches_scipy_at_and_away_from_gimbal_lock() {
        let q = quat_from_euler_xyz_degrees([30.0, 90.0, 20.0]);
        assert_close(euler_xyz_degrees(q), [10.0, 90.0, 0.0], 1e-9);
        let q = quat_from_euler_xyz_degrees([30.0, -90.0, 20.0]);
        assert_close(euler_xyz_degrees(q), [50.0, -90.0, 0.0], 1e-9);
        let m = matrix_from_euler_xyz_degrees([10.0, 20.0, 30.0]);
        let scipy = Matrix3::new(
            0.81379768,
            -0.44096961,
            0.37852231,
            0.46984631,
            0.88256412,
            0.01802831,
            -0.34202014,
            0.16317591,
            0.92541658,
        );
        assert!((m - scipy).norm() < 1e-7, "{m}");
    }

    /// Random rotations against scipy 1.17.1:
    /// ```python
    /// rng = np.random.default_rng(7)
    /// for _ in range(8):
    ///     q = rng.normal(size=4); q /= np.linalg.norm(q)
    ///     print(q, R.from_quat(q).as_euler("xyz", degrees=True))
    /// ```
    #[test]
    fn matches_scipy_on_random_rotations() {
        let cases = [
            (
                [
                    0.001257121377,
                    0.305294782303,
                    -0.280147638595,
                    -0.910115825669,
                ],
                [-12.027637211, -33.710912224, 37.874603706],
            ),
            (
                [
                    -0.262948067776,
                    -0.573495271869,
                    0.034782626480,
                    0.775081709042,
                ],
                [-65.501917754, -60.542339576, 46.296075839],
            ),
            (
                [
                    -0.493548343873,
                    -0.622166403083,
                    0.491177429629,
                    0.357859933155,
                ],
                [-105.163037685, 2.266224055, 104.885814288],
            ),
            (
                [
                    0.090352613281,
                    -0.797522348381,
                    -0.025072308800,
                    0.595957958616,
                ],
                [152.884760055, -71.093549275, -147.520416804],
            ),
            (
                [
                    -0.497724789423,
                    -0.169442228371,
                    -0.703969235957,
                    -0.477479507482,
                ],
                [57.939857205, -32.612563202, 93.305352349],
            ),
            (
                [
                    -0.813363069004,
                    -0.103822992962,
                    -0.559740754664,
                    0.119798128870,
                ],
                [-167.145944293, -69.296188861, 5.645697456],
            ),
            (
                [
                    0.060631647792,
                    -0.072305279921,
                    -0.973487914190,
                    -0.208367537557,
                ],
                [6.707383183, 8.521498505, 156.337440266],
            ),
            (
                [
                    -0.030167583166,
                    0.070478177908,
                    -0.951744292386,
                    -0.297162489685,
                ],
                [-6.707599917, -5.699472682, 145.654483245],
            ),
        ];
        for (xyzw, scipy) in cases {
            let q = Quaternion::from_xyzw(xyzw).unwrap();
            assert_close(euler_xyz_degrees(q), scipy, 1e-7);
        }
    }

    #[test]
    fn gimbal_fix_snaps_within_one_degree() {
        let fixed = gimbal_fix([30.0, 89.5, 20.0]);
        assert_close(fixed, [10.0, 90.0, 0.0], 1e-9);
        let untouched = gimbal_fix([30.0, 88.0, 20.0]);
        assert_close(untouched, [30.0, 88.0, 20.0], 0.0 + 1e-12);
    }

    proptest! {
        #[test]
        fn euler_round_trip(a in -179.9f64..179.9, b in -89.0f64..89.0, c in -179.9f64..179.9) {
            let q = quat_from_euler_xyz_degrees([a, b, c]);
            let e = euler_xyz_degrees(q);
            prop_assert!((e[0] - a).abs() < 1e-6 && (e[1] - b).abs() < 1e-6 && (e[2] - c).abs() < 1e-6,
                "{:?} vs {:?}", e, [a, b, c]);
            prop_assert!(quat_from_euler_xyz_degrees(e).angle_to(q) < 1e-9);
        }
    }
}
