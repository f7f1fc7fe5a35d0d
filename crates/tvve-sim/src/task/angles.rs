//! Yaw arithmetic of the tasks and their experts: a rotation about world z and back, and angles
//! folded by a shape's symmetry (a cube looks the same after a quarter turn, a bar after a half
//! turn, anything after a full turn).

use tvve_geom::Quaternion;

/// A rotation about world z.
pub(super) fn yaw(angle: f64) -> Quaternion {
    Quaternion::from_axis_angle(nalgebra::Vector3::z(), angle)
}

/// The yaw of a rotation about world z (the heading of its x axis).
pub(super) fn yaw_of(rotation: &Quaternion) -> f64 {
    let r = rotation.to_matrix();
    r[(1, 0)].atan2(r[(0, 0)])
}

/// `angle` shifted by a multiple of `period` into `[-period / 2, period / 2]` (a shape that
/// looks the same after a turn of `period`; `TAU` wraps any angle to the nearest turn).
pub(super) fn fold(angle: f64, period: f64) -> f64 {
    angle - period * (angle / period).round()
}

/// `yaw` shifted by a multiple of 90 degrees to lie within 45 degrees of `near` (a block looks the
/// same after a quarter turn).
pub(super) fn fold_towards(yaw: f64, near: f64) -> f64 {
    let quarter = std::f64::consts::FRAC_PI_2;
    yaw + quarter * ((near - yaw) / quarter).round()
}

/// The yaw of a block's side faces about world z, folded into [-45, 45] degrees (a block looks
/// the same after a quarter turn): the yaw the fingers take to close across two of its faces.
pub(super) fn face_yaw(rotation: &Quaternion) -> f64 {
    fold(yaw_of(rotation), std::f64::consts::FRAC_PI_2)
}
