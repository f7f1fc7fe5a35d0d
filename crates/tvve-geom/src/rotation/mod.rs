//! Rotations: canonical xyzw quaternions, scipy-compatible extrinsic xyz Euler angles with
//! RVT-2's gimbal fix, and the 72-bin discrete rotation codec the action head predicts.

mod codec;
mod euler;
mod quaternion;

pub use codec::{ROTATION_BINS, ROTATION_RESOLUTION_DEG, RotationBins, bins_to_quat, quat_to_bins};
pub use euler::{
    euler_xyz_degrees, gimbal_fix, matrix_from_euler_xyz_degrees, quat_from_euler_xyz_degrees,
};
pub use quaternion::Quaternion;
