//! Conversions between tvve's f64 poses (nalgebra) and rapier's f32 ones (glam).

use nalgebra::Vector3;
use rapier3d::prelude::{Pose as RPose, Rotation, Vector};
use tvve_geom::{Pose, Quaternion};

/// A tvve pose as a rapier pose.
pub(crate) fn to_rapier(p: &Pose) -> RPose {
    let [x, y, z, w] = p.rotation.to_xyzw();
    let t = p.translation;
    RPose::from_parts(
        Vector::new(t.x as f32, t.y as f32, t.z as f32),
        Rotation::from_xyzw(x as f32, y as f32, z as f32, w as f32).normalize(),
    )
}

/// A rapier pose as a tvve pose (a degenerate rotation becomes the identity).
pub(crate) fn from_rapier(p: &RPose) -> Pose {
    let q = p.rotation;
    let rotation = Quaternion::from_xyzw([q.x as f64, q.y as f64, q.z as f64, q.w as f64])
        .unwrap_or(Quaternion::IDENTITY);
    let t = p.translation;
    Pose {
        rotation,
        translation: Vector3::new(t.x as f64, t.y as f64, t.z as f64),
    }
}
