//! Building blocks for objects made of several primitives: fixed furniture from boxes (a safe, a
//! shape sorter, a dustpan) and rigid compound objects (a cup, a broom, a bulb; see
//! [`World::add_part`]).

use tvve_geom::{Pose, Quaternion};

use super::pose;
use crate::World;
use crate::object::{ObjectRole, ObjectShape, ObjectSpec};
use crate::raster::Material;

/// A fixed box between world corners `min` and `max` (axis-aligned).
pub(super) fn fixed_box(
    world: &mut World,
    name: impl Into<String>,
    min: [f64; 3],
    max: [f64; 3],
    material: &Material,
) -> usize {
    world.add(ObjectSpec {
        name: name.into(),
        shape: ObjectShape::Cuboid {
            half: std::array::from_fn(|j| (max[j] - min[j]) / 2.0),
        },
        material: material.clone(),
        pose: pose(
            std::array::from_fn(|j| (max[j] + min[j]) / 2.0),
            Quaternion::IDENTITY,
        ),
        role: ObjectRole::Fixed,
    })
}

/// A box with half sides `half` centred at `frame` * `centre` (a point in `frame`), turned with
/// the frame.
pub(super) fn box_in(
    name: impl Into<String>,
    frame: &Pose,
    centre: [f64; 3],
    half: [f64; 3],
    material: &Material,
    role: ObjectRole,
) -> ObjectSpec {
    ObjectSpec {
        name: name.into(),
        shape: ObjectShape::Cuboid { half },
        material: material.clone(),
        pose: frame.compose(&pose(centre, Quaternion::IDENTITY)),
        role,
    }
}

/// A graspable compound object: `owner` (its world pose), then `parts` given as (name, shape,
/// centre in the owner's frame, material). Returns the owner's index.
pub(super) fn compound(
    world: &mut World,
    owner: ObjectSpec,
    parts: Vec<(String, ObjectShape, [f64; 3], Material)>,
) -> usize {
    let role = owner.role;
    let index = world.add(owner);
    for (name, shape, centre, material) in parts {
        world.add_part(
            index,
            ObjectSpec {
                name,
                shape,
                material,
                pose: pose(centre, Quaternion::IDENTITY),
                role,
            },
        );
    }
    index
}
