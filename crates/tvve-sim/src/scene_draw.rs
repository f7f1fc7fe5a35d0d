//! What the cameras see: the table (checker texture), floor and back wall, the task objects and
//! the arm's primitives, as draw items for the rasteriser. Meshes are built once per scene and
//! reused every frame.

use tvve_geom::Pose;

use crate::arm_shape::{ArmPart, arm_parts};
use crate::object::ObjectRole;
use crate::perturb::SceneLook;
use crate::raster::{DrawItem, Material, Mesh};
use crate::world::{TABLE_CENTRE, TABLE_HALF, TABLE_TOP_Z, World};

/// Mask ids of the scene (objects start at 10, see [`crate::World::add`]).
pub const MASK_ARM: u32 = 1;
/// Mask id of the table.
pub const MASK_TABLE: u32 = 2;
/// Mask id of floor and walls.
pub const MASK_ROOM: u32 = 3;

/// Meshes and materials of a world, built once.
pub struct SceneMeshes {
    table: (Mesh, Material, Pose),
    floor: (Mesh, Material, Pose),
    wall: (Mesh, Material, Pose),
    objects: Vec<(Mesh, Material)>,
    handle: (Mesh, Material),
    arm_material: Material,
    /// Capsule meshes per arm part index (links are rigid, so their lengths never change).
    arm_meshes: Vec<Mesh>,
}

impl SceneMeshes {
    /// Meshes for the current objects of `world`.
    pub fn new(world: &World, look: &SceneLook) -> Self {
        let at = |x: f64, y: f64, z: f64| {
            Pose::from_position_xyzw([x, y, z], [0.0, 0.0, 0.0, 1.0]).expect("constant")
        };
        let table = (
            Mesh::cuboid(TABLE_HALF.map(|h| h as f32)),
            look.table.clone(),
            at(
                TABLE_CENTRE[0],
                TABLE_CENTRE[1],
                TABLE_TOP_Z - TABLE_HALF[2],
            ),
        );
        let floor = (
            Mesh::plane(4.0, 4.0),
            Material::solid([0.35, 0.33, 0.32]),
            at(0.0, 0.0, 0.0),
        );
        // The back wall behind the arm, facing +x.
        let wall_pose = Pose::from_position_xyzw(
            [-1.2, 0.0, 1.5],
            [
                0.0,
                std::f64::consts::FRAC_1_SQRT_2,
                0.0,
                std::f64::consts::FRAC_1_SQRT_2,
            ],
        )
        .expect("constant");
        let wall = (Mesh::plane(1.5, 4.0), look.wall.clone(), wall_pose);
        let objects = world
            .objects
            .iter()
            .map(|o| (o.spec.shape.mesh(), o.spec.material.clone()))
            .collect();
        let arm_meshes = arm_parts(&world.kinematics, &world.arm.q, world.arm.finger)
            .iter()
            .map(|p| match *p {
                ArmPart::Capsule {
                    half_height,
                    radius,
                    ..
                } => Mesh::capsule(radius as f32, half_height as f32, 4, 12),
                ArmPart::Cuboid { half, .. } => Mesh::cuboid(half.map(|h| h as f32)),
            })
            .collect();
        SceneMeshes {
            table,
            floor,
            wall,
            objects,
            handle: (
                Mesh::cuboid([0.012, 0.06, 0.012]),
                Material::solid([0.25, 0.25, 0.28]),
            ),
            arm_material: Material::solid([0.92, 0.92, 0.92]),
            arm_meshes,
        }
    }

    /// Draw items for the world's current state (the arm only if `with_arm`).
    pub fn items<'a>(&'a self, world: &World, with_arm: bool) -> Vec<DrawItem<'a>> {
        let mut items = vec![
            DrawItem {
                mesh: &self.table.0,
                pose: self.table.2,
                material: &self.table.1,
                object_id: MASK_TABLE,
            },
            DrawItem {
                mesh: &self.floor.0,
                pose: self.floor.2,
                material: &self.floor.1,
                object_id: MASK_ROOM,
            },
            DrawItem {
                mesh: &self.wall.0,
                pose: self.wall.2,
                material: &self.wall.1,
                object_id: MASK_ROOM,
            },
        ];
        for (i, (mesh, material)) in self.objects.iter().enumerate() {
            let pose = world.object_pose(i);
            let object_id = world.objects[i].mask_id;
            items.push(DrawItem {
                mesh,
                pose,
                material,
                object_id,
            });
            if let ObjectRole::Sliding { handle, .. } = world.objects[i].spec.role {
                let at = Pose {
                    rotation: pose.rotation,
                    translation: pose.transform_point(handle.into()),
                };
                items.push(DrawItem {
                    mesh: &self.handle.0,
                    pose: at,
                    material: &self.handle.1,
                    object_id,
                });
            }
        }
        if with_arm {
            for (part, mesh) in arm_parts(&world.kinematics, &world.arm.q, world.arm.finger)
                .iter()
                .zip(&self.arm_meshes)
            {
                let pose = match *part {
                    ArmPart::Capsule { pose, .. } | ArmPart::Cuboid { pose, .. } => pose,
                };
                items.push(DrawItem {
                    mesh,
                    pose,
                    material: &self.arm_material,
                    object_id: MASK_ARM,
                });
            }
        }
        items
    }
}
