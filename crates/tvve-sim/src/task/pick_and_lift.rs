//! `pick_and_lift` (RLBench): pick up the block of the named colour (among distractor blocks)
//! and lift it to the target height. Success when that block is held above
//! [`LIFT_HEIGHT`] over the table.

use tvve_geom::SeededRng;

use super::angles::face_yaw;
use super::{
    COLOURS, ExpertAction, Task, action, check_variation, distinct_colours, spawn_positions,
    top_down,
};
use crate::object::{ObjectRole, ObjectShape, ObjectSpec};
use crate::raster::{Material, Texture};
use crate::world::TABLE_TOP_Z;
use crate::{SimError, World};

/// Half side of the blocks.
const HALF: f64 = 0.025;
/// Height above the table the block must reach.
pub const LIFT_HEIGHT: f64 = 0.2;

/// The task.
pub struct PickAndLift;

impl Task for PickAndLift {
    fn name(&self) -> &'static str {
        "pick_and_lift"
    }

    fn variations(&self) -> usize {
        COLOURS.len()
    }

    fn instructions(&self, variation: usize) -> Vec<String> {
        let c = COLOURS[variation % COLOURS.len()].0;
        vec![
            format!("pick up the {c} block and lift it up to the target"),
            format!("grasp the {c} block to the target"),
            format!("lift the {c} block up to the target"),
        ]
    }

    fn init(
        &self,
        world: &mut World,
        rng: &mut SeededRng,
        variation: usize,
    ) -> Result<(), SimError> {
        check_variation(self, variation)?;
        let spots = spawn_positions(rng, 3, (0.05, 0.35), (-0.25, 0.25), 0.12);
        let colours = distinct_colours(rng, variation, spots.len());
        for (k, (p, &colour)) in spots.iter().zip(&colours).enumerate() {
            let yaw = rng.uniform(-0.6, 0.6);
            world.add(ObjectSpec {
                name: if k == 0 {
                    "block".into()
                } else {
                    format!("distractor{k}")
                },
                shape: ObjectShape::Cuboid { half: [HALF; 3] },
                material: Material {
                    base: COLOURS[colour].1,
                    alt: COLOURS[colour].1,
                    texture: Texture::Solid,
                },
                pose: super::pose(
                    [p[0], p[1], TABLE_TOP_Z + HALF + 1e-4],
                    tvve_geom::Quaternion::from_axis_angle(nalgebra::Vector3::z(), yaw),
                ),
                role: ObjectRole::Graspable,
            });
        }
        world.settle(40)
    }

    fn success(&self, world: &World) -> bool {
        let Some(b) = world.find("block") else {
            return false;
        };
        let held = world.arm.held.is_some_and(|(i, _)| i == b);
        held && world.object_pose(b).translation.z > TABLE_TOP_Z + LIFT_HEIGHT
    }

    fn expert(&self, world: &World) -> Vec<ExpertAction> {
        let Some(b) = world.find("block") else {
            return Vec::new();
        };
        let pose = world.object_pose(b);
        let p = pose.translation;
        // Align the fingers with the block's faces: its yaw, folded into (-45, 45] degrees.
        let grip = top_down(face_yaw(&pose.rotation));
        vec![
            action([p.x, p.y, p.z + 0.1], grip, true, false),
            action([p.x, p.y, p.z], grip, false, true),
            action(
                [p.x, p.y, TABLE_TOP_Z + LIFT_HEIGHT + 0.08],
                grip,
                false,
                false,
            ),
        ]
    }
}
