//! `stack_blocks` (RLBench): stack the two blocks of the named colour on the green target square,
//! among two distractor blocks of other colours. Success when both blocks rest (not held) over
//! the target, one on the table and one on top of it. The expert, per block: above it, down and
//! grasp (fingers on its faces), lift, over the target at the stack's height, down and release
//! (turning the block onto the target's faces); then a retreat up. Keeping the release in the
//! place action keeps the recorded demo at 15 discovered keyframes.

use tvve_geom::{Quaternion, SeededRng};

use super::angles::{fold_towards, yaw_of};
use super::{
    COLOURS, ExpertAction, Task, action, check_variation, distinct_colours, pose, spawn_positions,
    top_down,
};
use crate::object::{ObjectRole, ObjectShape, ObjectSpec};
use crate::raster::Material;
use crate::world::TABLE_TOP_Z;
use crate::{SimError, World};

/// Half side of the blocks.
pub const BLOCK_HALF: f64 = 0.025;
/// Half sides of the flat target square.
pub const TARGET_HALF: [f64; 3] = [0.04, 0.04, 0.001];
/// Number of blocks to stack.
pub const STACK: usize = 2;
/// How far (xy, metres) a stacked block's centre may lie from the target's centre.
pub const XY_TOLERANCE: f64 = 0.03;
/// Colour of the target square.
const TARGET_COLOUR: [f32; 3] = [0.1, 0.8, 0.1];
/// Height above the resting height at which the expert releases a block.
const PLACE_GAP: f64 = 0.005;
/// Clearance of the expert's approach and lift heights.
const CLEARANCE: f64 = 0.1;

/// The task.
pub struct StackBlocks;

/// The resting height of the centre of the `level`-th block of a stack (0: on the table).
fn stack_z(level: usize) -> f64 {
    TABLE_TOP_Z + BLOCK_HALF * (2 * level + 1) as f64
}

impl Task for StackBlocks {
    fn name(&self) -> &'static str {
        "stack_blocks"
    }

    fn variations(&self) -> usize {
        COLOURS.len()
    }

    fn instructions(&self, variation: usize) -> Vec<String> {
        let c = COLOURS[variation % COLOURS.len()].0;
        vec![
            format!("stack {STACK} {c} blocks on the green target"),
            format!("place {STACK} of the {c} cubes on top of each other on the green square"),
            format!("pick up and set down {STACK} {c} blocks on top of each other"),
            format!("build a tall tower out of {STACK} {c} cubes on the green target"),
        ]
    }

    fn init(
        &self,
        world: &mut World,
        rng: &mut SeededRng,
        variation: usize,
    ) -> Result<(), SimError> {
        check_variation(self, variation)?;
        // The target first, then the blocks of the colour, then the distractors.
        let spots = spawn_positions(rng, 5, (0.0, 0.4), (-0.3, 0.3), 0.1);
        let distractors = distinct_colours(rng, variation, 3);
        let target_yaw = rng.uniform(-0.6, 0.6);
        world.add(ObjectSpec {
            name: "target".into(),
            shape: ObjectShape::Cuboid { half: TARGET_HALF },
            material: Material::solid(TARGET_COLOUR),
            pose: pose(
                [spots[0][0], spots[0][1], TABLE_TOP_Z + TARGET_HALF[2]],
                Quaternion::from_axis_angle(nalgebra::Vector3::z(), target_yaw),
            ),
            role: ObjectRole::Marker,
        });
        for (k, p) in spots.iter().skip(1).enumerate() {
            let (name, colour) = if k < STACK {
                (format!("block{k}"), variation)
            } else {
                (
                    format!("distractor{}", k - STACK),
                    distractors[1 + k - STACK],
                )
            };
            let yaw = rng.uniform(-0.6, 0.6);
            let index = world.add(ObjectSpec {
                name,
                shape: ObjectShape::Cuboid {
                    half: [BLOCK_HALF; 3],
                },
                material: Material::solid(COLOURS[colour].1),
                pose: pose(
                    [p[0], p[1], stack_z(0) + 1e-4],
                    Quaternion::from_axis_angle(nalgebra::Vector3::z(), yaw),
                ),
                role: ObjectRole::Graspable,
            });
            if k == 0 {
                world.target = Some(index);
            }
        }
        world.settle(40)
    }

    fn success(&self, world: &World) -> bool {
        let Some(t) = world.find("target") else {
            return false;
        };
        let target = world.object_pose(t).translation;
        let mut levels = [false; STACK];
        for k in 0..STACK {
            let Some(b) = world.find(&format!("block{k}")) else {
                return false;
            };
            if world.arm.held.is_some_and(|(i, _)| i == b) {
                return false;
            }
            let p = world.object_pose(b).translation;
            if (p.xy() - target.xy()).norm() > XY_TOLERANCE {
                return false;
            }
            let on_table = (p.z - stack_z(0)).abs() < 0.01;
            let on_block = (p.z - stack_z(1)).abs() < 0.015;
            levels[0] |= on_table;
            levels[1] |= on_block;
            if !(on_table || on_block) {
                return false;
            }
        }
        levels.iter().all(|&l| l)
    }

    fn expert(&self, world: &World) -> Vec<ExpertAction> {
        let Some(t) = world.find("target") else {
            return Vec::new();
        };
        let target = world.object_pose(t);
        let (tx, ty) = (target.translation.x, target.translation.y);
        let target_yaw = yaw_of(&target.rotation);
        let mut actions = Vec::new();
        for level in 0..STACK {
            let Some(b) = world.find(&format!("block{level}")) else {
                return Vec::new();
            };
            let block = world.object_pose(b);
            let p = block.translation;
            // Fingers on the block's faces (its yaw, folded into (-45, 45] degrees), then the
            // block turned onto the target's faces by the smallest quarter-turn-equivalent yaw.
            let grip_yaw = fold_towards(yaw_of(&block.rotation), 0.0);
            let grip = top_down(grip_yaw);
            let place = top_down(fold_towards(target_yaw, grip_yaw));
            let place_z = stack_z(level) + PLACE_GAP;
            let carry_z = stack_z(STACK - 1) + CLEARANCE;
            // Down to just above the resting height, then open (one action: RLBench moves the
            // arm, then the gripper), then straight up: a sideways move from there would drag
            // the block with the open fingers.
            actions.extend([
                action([p.x, p.y, p.z + CLEARANCE], grip, true, false),
                action([p.x, p.y, p.z], grip, false, true),
                action([p.x, p.y, carry_z], grip, false, false),
                action([tx, ty, place_z + CLEARANCE], place, false, false),
                action([tx, ty, place_z], place, true, true),
                action([tx, ty, place_z + CLEARANCE], place, true, false),
            ]);
        }
        actions
    }
}
