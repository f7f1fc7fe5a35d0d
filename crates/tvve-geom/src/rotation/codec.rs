//! The 72-bin rotation codec of RVT-2 and ARP (`quaternion_to_discrete_euler` /
//! `discrete_euler_to_quaternion` in RVT-2 `mvt/aug_utils.py`): each extrinsic xyz Euler angle
//! (degrees, optionally gimbal-fixed) is shifted by +180, divided by the 5 degree resolution and
//! rounded half-to-even (NumPy's `np.around`); bin 72 (= +180) wraps to bin 0 (= -180).

use super::{Quaternion, euler_xyz_degrees, gimbal_fix, quat_from_euler_xyz_degrees};
use crate::GeomError;

/// Degrees per rotation bin.
pub const ROTATION_RESOLUTION_DEG: f64 = 5.0;
/// Bins per Euler axis (360 / 5).
pub const ROTATION_BINS: usize = 72;

/// One rotation as three bin indices in `0..72`, for the x, y, z Euler angles.
pub type RotationBins = [usize; 3];

/// Discretises a rotation into Euler bins (RVT-2 uses `gimbal_fix = true` for its labels).
pub fn quat_to_bins(q: Quaternion, apply_gimbal_fix: bool) -> RotationBins {
    let mut euler = euler_xyz_degrees(q);
    if apply_gimbal_fix {
        euler = gimbal_fix(euler);
    }
    euler.map(|angle| {
        let bin = ((angle + 180.0) / ROTATION_RESOLUTION_DEG).round_ties_even() as i64;
        bin.rem_euclid(ROTATION_BINS as i64) as usize
    })
}

/// The rotation at the centre of the given bins (angles `bin * 5 - 180`), canonical xyzw.
pub fn bins_to_quat(bins: [i64; 3]) -> Result<Quaternion, GeomError> {
    let mut euler = [0.0; 3];
    for (axis, &bin) in bins.iter().enumerate() {
        if !(0..ROTATION_BINS as i64).contains(&bin) {
            return Err(GeomError::BinOutOfRange {
                axis,
                bin,
                bins: ROTATION_BINS as i64,
            });
        }
        euler[axis] = bin as f64 * ROTATION_RESOLUTION_DEG - 180.0;
    }
    Ok(quat_from_euler_xyz_degrees(euler))
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn to_i64(b: RotationBins) -> [i64; 3] {
        b.map(|v| v as i64)
    }

    /// Expected bins from RVT-2's `quaternion_to_discrete_euler(q, 5, gimble_fix=True)` with
    /// scipy 1.17.1 (`euler = R.from_quat(q).as_euler("xyz", degrees=True)`, fix, `+ 180`,
    /// `np.around(euler / 5)`, `disc[disc == 72] = 0`):
    /// ```python
    /// for e in ([0, 0, 0], [180, 0, 0], [12.4, -37.6, 97.7], [30, 89.5, 20], [-177.6, 2.6, 7.4]):
    ///     q = R.from_euler("xyz", e, degrees=True).as_quat()
    ///     print(quaternion_to_discrete_euler(q, 5, gimble_fix=True))
    /// # [36 36 36] [0 36 36] [38 28 56] [38 54 36] [0 37 37]
    /// ```
    #[test]
    fn matches_rvt2_bins() {
        let cases = [
            ([0.0, 0.0, 0.0], [36, 36, 36]),
            ([180.0, 0.0, 0.0], [0, 36, 36]),
            ([12.4, -37.6, 97.7], [38, 28, 56]),
            ([30.0, 89.5, 20.0], [38, 54, 36]),
            ([-177.6, 2.6, 7.4], [0, 37, 37]),
        ];
        for (euler, expected) in cases {
            let q = quat_from_euler_xyz_degrees(euler);
            assert_eq!(quat_to_bins(q, true), expected, "euler {euler:?}");
        }
    }

    #[test]
    fn rejects_out_of_range_bins() {
        let err = bins_to_quat([0, 72, 3]).unwrap_err();
        assert!(err.to_string().contains("72"), "{err}");
        assert!(bins_to_quat([-1, 0, 0]).is_err());
    }

    proptest! {
        /// Away from gimbal lock every axis comes back within half a bin (2.5 degrees).
        #[test]
        fn round_trip_within_half_a_bin(a in -180.0f64..180.0, b in -85.0f64..85.0, c in -180.0f64..180.0) {
            let q = quat_from_euler_xyz_degrees([a, b, c]);
            let back = bins_to_quat(to_i64(quat_to_bins(q, true))).unwrap();
            let e0 = euler_xyz_degrees(q);
            let e1 = euler_xyz_degrees(back);
            for axis in 0..3 {
                let d = (e0[axis] - e1[axis]).rem_euclid(360.0);
                let d = d.min(360.0 - d);
                prop_assert!(d <= 2.5 + 1e-9, "axis {} {:?} -> {:?}", axis, e0, e1);
            }
        }

        /// Bin centres are fixed points of the codec.
        #[test]
        fn bin_centres_are_fixed_points(x in 0i64..72, y in 20i64..53, z in 0i64..72) {
            let q = bins_to_quat([x, y, z]).unwrap();
            prop_assert_eq!(to_i64(quat_to_bins(q, true)), [x, y, z]);
        }
    }
}
