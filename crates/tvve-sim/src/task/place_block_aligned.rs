//! `place_block_aligned`: stands in for the rotation precision of RLBench's
//! `insert_onto_square_peg` (no peg here: a flat square pad the block must cover squarely). A
//! blue block and a square pad of the named colour lie on the table at different yaws; put the
//! block on the pad with its faces along the pad's edges. Success when the block rests (not held,
//! one face down) on the table with its centre within [`XY_TOLERANCE`] of the pad's and its yaw
//! equal to the pad's modulo 90 degrees within [`YAW_TOLERANCE`]. The expert: above the block,
//! down and grasp (fingers on its faces), lift, over the pad turned to the pad's yaw (the smallest
//! wrist turn that does it), down and release, then a retreat up.

use tvve_geom::{Pose, Quaternion, SeededRng};

use super::angles::fold_towards;
use super::{ExpertAction, Task, action, check_variation, pose, spawn_positions, top_down};
use crate::object::{ObjectRole, ObjectShape, ObjectSpec};
use crate::raster::Material;
use crate::world::TABLE_TOP_Z;
use crate::{SimError, World};

/// Half side of the block.
pub const BLOCK_HALF: f64 = 0.025;
/// Half sides of the flat square pad.
pub const PAD_HALF: [f64; 3] = [0.03, 0.03, 0.001];
/// The pad's colours, one per variation.
pub const PAD_COLOURS: [(&str, [f32; 3]); 3] = [
    ("orange", [0.95, 0.5, 0.1]),
    ("purple", [0.5, 0.15, 0.75]),
    ("white", [0.95, 0.95, 0.95]),
];
/// How far (xy, metres) the block's centre may lie from the pad's centre.
pub const XY_TOLERANCE: f64 = 0.01;
/// How far (radians, modulo a quarter turn) the block's yaw may differ from the pad's: 5 degrees.
pub const YAW_TOLERANCE: f64 = 5f64.to_radians();
/// Least yaw difference (modulo a quarter turn) between block and pad at spawn: 15 degrees.
const MIN_YAW_GAP: f64 = 15f64.to_radians();
/// Colour of the block (blue).
const BLOCK_COLOUR: [f32; 3] = [0.1, 0.2, 0.9];
/// Height above the resting height at which the expert releases the block.
const PLACE_GAP: f64 = 0.003;
/// Clearance of the expert's approach and carry heights.
const CLEARANCE: f64 = 0.1;

/// The task.
pub struct PlaceBlockAligned;

/// The yaw about world z of a cuboid's side faces, folded into [-45, 45] degrees; `None` unless
/// one of its faces is down (its axis within 10 degrees of vertical).
fn face_yaw(rotation: &Quaternion) -> Option<f64> {
    let r = rotation.to_matrix();
    let up = (0..3).max_by(|&a, &b| r[(2, a)].abs().total_cmp(&r[(2, b)].abs()))?;
    let side = (up + 1) % 3;
    (r[(2, up)].abs() > 10f64.to_radians().cos())
        .then(|| fold_towards(r[(1, side)].atan2(r[(0, side)]), 0.0))
}

/// The block's and the pad's poses and face yaws (the block must lie on a face).
fn block_and_pad(world: &World) -> Option<(Pose, f64, Pose, f64)> {
    let block = world.object_pose(world.find("block")?);
    let pad = world.object_pose(world.find("pad")?);
    let yaws = (face_yaw(&block.rotation)?, face_yaw(&pad.rotation)?);
    Some((block, yaws.0, pad, yaws.1))
}

impl PlaceBlockAligned {
    /// The expert's actions, with the block's final yaw offset by `yaw_offset` radians from the
    /// pad's (0 for the expert).
    fn actions(&self, world: &World, yaw_offset: f64) -> Vec<ExpertAction> {
        let Some((block, block_yaw, pad, pad_yaw)) = block_and_pad(world) else {
            return Vec::new();
        };
        let (p, c) = (block.translation, pad.translation);
        // Gripped along its faces, the block's yaw in the tool is 0 (modulo 90 degrees), so the
        // tool turns to the pad's yaw: the quarter-turn equivalent nearest the grip's (the
        // smallest wrist turn).
        let grip_yaw = block_yaw;
        let place_yaw = fold_towards(pad_yaw, grip_yaw) + yaw_offset;
        let (grip, place) = (top_down(grip_yaw), top_down(place_yaw));
        let rest = TABLE_TOP_Z + BLOCK_HALF;
        vec![
            action([p.x, p.y, p.z + CLEARANCE], grip, true, false),
            action([p.x, p.y, p.z], grip, false, true),
            action([p.x, p.y, rest + CLEARANCE], grip, false, false),
            action([c.x, c.y, rest + CLEARANCE], place, false, false),
            // Lower, then open (one action: RLBench moves the arm, then the gripper).
            action([c.x, c.y, rest + PLACE_GAP], place, true, true),
            action([c.x, c.y, rest + CLEARANCE], place, true, false),
        ]
    }
}

impl Task for PlaceBlockAligned {
    fn name(&self) -> &'static str {
        "place_block_aligned"
    }

    fn variations(&self) -> usize {
        PAD_COLOURS.len()
    }

    fn instructions(&self, variation: usize) -> Vec<String> {
        let c = PAD_COLOURS[variation % PAD_COLOURS.len()].0;
        vec![
            format!("place the blue block on the {c} pad, aligned with it"),
            format!("put the blue cube squarely onto the {c} square"),
            format!("set the block down on the {c} pad with its edges lined up"),
            format!("align the blue block with the {c} square and place it there"),
        ]
    }

    fn init(
        &self,
        world: &mut World,
        rng: &mut SeededRng,
        variation: usize,
    ) -> Result<(), SimError> {
        check_variation(self, variation)?;
        let spots = spawn_positions(rng, 2, (0.0, 0.4), (-0.3, 0.3), 0.14);
        let block_yaw = rng.uniform(-0.8, 0.8);
        let mut pad_yaw = rng.uniform(-0.8, 0.8);
        while (fold_towards(pad_yaw, block_yaw) - block_yaw).abs() < MIN_YAW_GAP {
            pad_yaw = rng.uniform(-0.8, 0.8);
        }
        let yawed = |yaw| Quaternion::from_axis_angle(nalgebra::Vector3::z(), yaw);
        world.add(ObjectSpec {
            name: "block".into(),
            shape: ObjectShape::Cuboid {
                half: [BLOCK_HALF; 3],
            },
            material: Material::solid(BLOCK_COLOUR),
            pose: pose(
                [spots[0][0], spots[0][1], TABLE_TOP_Z + BLOCK_HALF + 1e-4],
                yawed(block_yaw),
            ),
            role: ObjectRole::Graspable,
        });
        // The instruction names the pad (its colour is the variation).
        world.target = Some(world.add(ObjectSpec {
            name: "pad".into(),
            shape: ObjectShape::Cuboid { half: PAD_HALF },
            material: Material::solid(PAD_COLOURS[variation].1),
            pose: pose(
                [spots[1][0], spots[1][1], TABLE_TOP_Z + PAD_HALF[2]],
                yawed(pad_yaw),
            ),
            role: ObjectRole::Marker,
        }));
        world.settle(40)
    }

    fn success(&self, world: &World) -> bool {
        let Some((block, block_yaw, pad, pad_yaw)) = block_and_pad(world) else {
            return false;
        };
        // The block is the only graspable object.
        if world.arm.held.is_some() {
            return false;
        }
        let (p, c) = (block.translation, pad.translation);
        (p.xy() - c.xy()).norm() < XY_TOLERANCE
            && (p.z - (TABLE_TOP_Z + BLOCK_HALF)).abs() < 0.01
            && (fold_towards(block_yaw, pad_yaw) - pad_yaw).abs() < YAW_TOLERANCE
    }

    fn expert(&self, world: &World) -> Vec<ExpertAction> {
        self.actions(world, 0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Env, EnvOptions};

    #[test]
    fn unknown_variation_is_an_error() {
        let task = PlaceBlockAligned;
        assert!(
            Env::new(
                Box::new(PlaceBlockAligned),
                0,
                task.variations(),
                EnvOptions::blind()
            )
            .is_err()
        );
        for (v, (colour, _)) in PAD_COLOURS.iter().enumerate() {
            let phrasings = task.instructions(v);
            assert!(phrasings.len() >= 3 && phrasings.iter().all(|s| s.contains(colour)));
        }
    }

    /// The expert's motions with the final yaw 20 degrees off put the block on the pad, but
    /// misaligned: not a success.
    #[test]
    fn misaligned_placement_fails() {
        for seed in 0..10 {
            let variation = seed as usize % PAD_COLOURS.len();
            let mut env = Env::new(
                Box::new(PlaceBlockAligned),
                seed,
                variation,
                EnvOptions::blind(),
            )
            .unwrap();
            let actions = PlaceBlockAligned.actions(&env.world, 20f64.to_radians());
            for a in &actions {
                env.step(a).unwrap();
            }
            let w = &env.world;
            let (b, t) = (w.find("block").unwrap(), w.find("pad").unwrap());
            let gap =
                (w.object_pose(b).translation.xy() - w.object_pose(t).translation.xy()).norm();
            // On the pad (so only the yaw is wrong), yet not solved.
            assert!(
                gap < XY_TOLERANCE && !env.success(),
                "seed {seed}: gap {gap:.3} m"
            );
        }
    }
}
