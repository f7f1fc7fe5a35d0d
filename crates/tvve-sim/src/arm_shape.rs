//! The arm's shape, from primitives: a capsule per link between consecutive joint frames, a box
//! for the hand and one per finger. The same shapes are drawn by the cameras and checked for
//! collisions, so what the policy sees is what the planner avoids.

use nalgebra::{Matrix3, Vector3};
use tvve_geom::{Pose, Quaternion};

use crate::robot::{JointVector, PandaKinematics};

/// Radius of the link capsules.
pub const LINK_RADIUS: f64 = 0.055;

/// One primitive of the arm in the world.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ArmPart {
    /// A capsule along its local z.
    Capsule {
        /// Centre pose (local z = axis).
        pose: Pose,
        /// Half length of the segment between the two sphere centres.
        half_height: f64,
        /// Radius.
        radius: f64,
    },
    /// A box.
    Cuboid {
        /// Centre pose.
        pose: Pose,
        /// Half sides.
        half: [f64; 3],
    },
}

impl ArmPart {
    /// The part's centre pose.
    pub fn pose(&self) -> Pose {
        match *self {
            ArmPart::Capsule { pose, .. } | ArmPart::Cuboid { pose, .. } => pose,
        }
    }
}

/// The arm's parts for joint positions `q` and finger opening `finger`. The first part (the base
/// link) stands on the table and is left out of collision checks against it.
pub fn arm_parts(kinematics: &PandaKinematics, q: &JointVector, finger: f64) -> Vec<ArmPart> {
    let frames = kinematics.link_frames(q);
    let mut points: Vec<Vector3<f64>> = vec![kinematics.base().translation];
    points.extend(frames.iter().map(|f| f.translation));
    let mut parts = Vec::new();
    for w in points.windows(2) {
        let (a, b) = (w[0], w[1]);
        let d = b - a;
        if d.norm() < 1e-3 {
            continue;
        }
        parts.push(ArmPart::Capsule {
            pose: Pose {
                rotation: rotation_z_to(d),
                translation: (a + b) / 2.0,
            },
            half_height: d.norm() / 2.0,
            radius: LINK_RADIUS,
        });
    }
    let tcp = kinematics.tcp(q);
    let at = |x: f64, y: f64, z: f64| {
        tcp.compose(&Pose {
            rotation: Quaternion::IDENTITY,
            translation: Vector3::new(x, y, z),
        })
    };
    // Hand: a box along the finger axis (tool y, as on the Franka hand) behind the fingers.
    parts.push(ArmPart::Cuboid {
        pose: at(0.0, 0.0, -0.065),
        half: [0.025, 0.1, 0.02],
    });
    for side in [-1.0, 1.0] {
        parts.push(ArmPart::Cuboid {
            pose: at(0.0, side * (finger + 0.006), -0.02),
            half: [0.01, 0.006, 0.025],
        });
    }
    parts
}

/// A rotation taking local z onto direction `d`.
fn rotation_z_to(d: Vector3<f64>) -> Quaternion {
    let z = d.normalize();
    let helper = if z.x.abs() < 0.9 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    let x = helper.cross(&z).normalize();
    let y = z.cross(&x);
    Quaternion::from_matrix(&Matrix3::from_columns(&[x, y, z]))
}
