//! `slide_block_to_color_target` (RLBench): move the red block onto the target square of the
//! named colour, among four flat targets of different colours. RLBench's arm pushes the block
//! along the table; ours is kinematic and pushes nothing, so the expert drags the block while it
//! is grasped, 1 cm above the table. Success when the block rests (not held) on the table with its
//! centre inside the named target square. The expert: above the block, down and grasp (fingers on
//! its faces), a 1 cm lift, across to above the target's centre at that height, down and release,
//! then a retreat up.

use tvve_geom::{Quaternion, SeededRng};

use super::angles::face_yaw;
use super::{
    COLOURS, ExpertAction, Task, action, check_variation, pose, spawn_positions, top_down,
};
use crate::object::{ObjectRole, ObjectShape, ObjectSpec};
use crate::raster::Material;
use crate::world::TABLE_TOP_Z;
use crate::{SimError, World};

/// Half side of the block.
pub const BLOCK_HALF: f64 = 0.025;
/// Half sides of each flat target square.
pub const TARGET_HALF: [f64; 3] = [0.05, 0.05, 0.001];
/// The targets' colours, indices into [`COLOURS`] (green, blue, yellow, cyan); variation `v`
/// names the `v`-th.
pub const TARGET_COLOURS: [usize; 4] = [1, 2, 3, 4];
/// Least distance between the centres of any two objects at spawn.
pub const MIN_GAP: f64 = 0.14;
/// Height of the block's bottom above the table while it is dragged.
pub const SLIDE_HEIGHT: f64 = 0.01;
/// Index into [`COLOURS`] of the block's colour (red).
const BLOCK_COLOUR: usize = 0;
/// Height above the resting height at which the expert releases the block.
const PLACE_GAP: f64 = 0.003;
/// Clearance of the expert's approach and retreat heights.
const CLEARANCE: f64 = 0.1;

/// The task.
pub struct SlideBlockToColorTarget;

/// The name of the target of `TARGET_COLOURS[k]`, e.g. `target_green`.
fn target_name(k: usize) -> String {
    format!("target_{}", COLOURS[TARGET_COLOURS[k]].0)
}

impl Task for SlideBlockToColorTarget {
    fn name(&self) -> &'static str {
        "slide_block_to_color_target"
    }

    fn variations(&self) -> usize {
        TARGET_COLOURS.len()
    }

    fn instructions(&self, variation: usize) -> Vec<String> {
        let c = COLOURS[TARGET_COLOURS[variation % TARGET_COLOURS.len()]].0;
        vec![
            format!("slide the block to the {c} target"),
            format!("slide the red block onto the {c} square"),
            format!("drag the block over to the {c} target"),
            format!("move the red cube until it sits on the {c} square"),
        ]
    }

    fn init(
        &self,
        world: &mut World,
        rng: &mut SeededRng,
        variation: usize,
    ) -> Result<(), SimError> {
        check_variation(self, variation)?;
        // The block first, then one target per colour.
        let n = 1 + TARGET_COLOURS.len();
        let spots = spawn_positions(rng, n, (0.0, 0.4), (-0.3, 0.3), MIN_GAP);
        if spots.len() < n {
            return Err(SimError::Task {
                task: self.name().into(),
                problem: format!("found {} of {n} spawn positions", spots.len()),
            });
        }
        let yaw = rng.uniform(-0.6, 0.6);
        world.add(ObjectSpec {
            name: "block".into(),
            shape: ObjectShape::Cuboid {
                half: [BLOCK_HALF; 3],
            },
            material: Material::solid(COLOURS[BLOCK_COLOUR].1),
            pose: pose(
                [spots[0][0], spots[0][1], TABLE_TOP_Z + BLOCK_HALF + 1e-4],
                Quaternion::from_axis_angle(nalgebra::Vector3::z(), yaw),
            ),
            role: ObjectRole::Graspable,
        });
        for (k, p) in spots[1..].iter().enumerate() {
            let index = world.add(ObjectSpec {
                name: target_name(k),
                shape: ObjectShape::Cuboid { half: TARGET_HALF },
                material: Material::solid(COLOURS[TARGET_COLOURS[k]].1),
                pose: pose(
                    [p[0], p[1], TABLE_TOP_Z + TARGET_HALF[2]],
                    Quaternion::IDENTITY,
                ),
                role: ObjectRole::Marker,
            });
            // The instruction names the target (the block is always the red one).
            if k == variation {
                world.target = Some(index);
            }
        }
        world.settle(40)
    }

    fn success(&self, world: &World) -> bool {
        let v = world.variation % TARGET_COLOURS.len();
        let (Some(b), Some(t)) = (world.find("block"), world.find(&target_name(v))) else {
            return false;
        };
        if world.arm.held.is_some_and(|(i, _)| i == b) {
            return false;
        }
        let p = world.object_pose(b).translation;
        let target = world.object_pose(t);
        let local = target.inverse().transform_point(p);
        local.x.abs() < TARGET_HALF[0]
            && local.y.abs() < TARGET_HALF[1]
            && (p.z - (TABLE_TOP_Z + BLOCK_HALF)).abs() < 0.01
    }

    fn expert(&self, world: &World) -> Vec<ExpertAction> {
        let v = world.variation % TARGET_COLOURS.len();
        let (Some(b), Some(t)) = (world.find("block"), world.find(&target_name(v))) else {
            return Vec::new();
        };
        let block = world.object_pose(b);
        let p = block.translation;
        let c = world.object_pose(t).translation;
        let grip = top_down(face_yaw(&block.rotation));
        let rest = TABLE_TOP_Z + BLOCK_HALF;
        let slide = rest + SLIDE_HEIGHT;
        vec![
            action([p.x, p.y, p.z + CLEARANCE], grip, true, false),
            action([p.x, p.y, p.z], grip, false, true),
            action([p.x, p.y, slide], grip, false, false),
            action([c.x, c.y, slide], grip, false, false),
            // Lower, then open (one action: RLBench moves the arm, then the gripper).
            action([c.x, c.y, rest + PLACE_GAP], grip, true, true),
            action([c.x, c.y, rest + CLEARANCE], grip, true, false),
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Env, EnvOptions};

    #[test]
    fn unknown_variation_is_an_error() {
        let task = SlideBlockToColorTarget;
        assert!(
            Env::new(
                Box::new(SlideBlockToColorTarget),
                0,
                task.variations(),
                EnvOptions::blind()
            )
            .is_err()
        );
        for v in 0..task.variations() {
            let phrasings = task.instructions(v);
            let colour = COLOURS[TARGET_COLOURS[v]].0;
            assert!(phrasings.len() >= 3 && phrasings.iter().all(|s| s.contains(colour)));
        }
    }
}
