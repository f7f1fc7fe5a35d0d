//! `put_block_in_bin` (after RLBench's `put_rubbish_in_bin` and `basketball_in_hoop`): a bin of
//! fixed walls stands on the table with three blocks of different colours around it; put the
//! block of the named colour into the bin. Success when that block lies (not held) inside the
//! bin's inner footprint, below the top of its walls. The expert grasps the block from above, lifts
//! it clear of the walls, carries it over the bin's centre, lowers it a little and releases it,
//! then retreats up.

use tvve_geom::{Quaternion, SeededRng};

use super::angles::face_yaw;
use super::{
    COLOURS, ExpertAction, Task, action, check_variation, distinct_colours, pose, top_down,
};
use crate::object::{ObjectRole, ObjectShape, ObjectSpec};
use crate::raster::Material;
use crate::world::TABLE_TOP_Z;
use crate::{SimError, World};

/// Half side of the blocks.
pub const BLOCK_HALF: f64 = 0.02;
/// Half of the bin's inner side (the inside is 0.14 x 0.14 m).
pub const BIN_INNER_HALF: f64 = 0.07;
/// Thickness of the bin's walls and floor plate.
pub const WALL_THICKNESS: f64 = 0.01;
/// Height of the bin's walls above the table.
pub const WALL_HEIGHT: f64 = 0.08;
/// Least distance from the bin's centre to a block's centre: the hand (0.1 m either side of the
/// fingers) must clear the walls when it grasps a block.
const BIN_GAP: f64 = 0.23;
/// Clearance of the expert's approach heights.
const CLEARANCE: f64 = 0.1;
/// Colour of the bin.
const BIN_COLOUR: [f32; 3] = [0.35, 0.35, 0.38];

/// The task.
pub struct PutBlockInBin;

/// Block positions in the spawn area, at least 0.1 m apart and [`BIN_GAP`] from the bin.
fn block_spots(rng: &mut SeededRng, bin: [f64; 2], n: usize) -> Vec<[f64; 2]> {
    let mut out: Vec<[f64; 2]> = Vec::new();
    let far = |p: &[f64; 2], q: &[f64; 2], gap: f64| (p[0] - q[0]).hypot(p[1] - q[1]) >= gap;
    for _ in 0..10_000 {
        if out.len() == n {
            break;
        }
        let p = [rng.uniform(0.0, 0.4), rng.uniform(-0.3, 0.3)];
        if far(&p, &bin, BIN_GAP) && out.iter().all(|q| far(&p, q, 0.1)) {
            out.push(p);
        }
    }
    out
}

impl Task for PutBlockInBin {
    fn name(&self) -> &'static str {
        "put_block_in_bin"
    }

    fn variations(&self) -> usize {
        COLOURS.len()
    }

    fn instructions(&self, variation: usize) -> Vec<String> {
        let c = COLOURS[variation % COLOURS.len()].0;
        vec![
            format!("put the {c} block in the bin"),
            format!("drop the {c} cube into the bin"),
            format!("pick up the {c} block and throw it in the trash can"),
            format!("place the {c} block inside the bin"),
        ]
    }

    fn init(
        &self,
        world: &mut World,
        rng: &mut SeededRng,
        variation: usize,
    ) -> Result<(), SimError> {
        check_variation(self, variation)?;
        let bin = [rng.uniform(0.05, 0.35), rng.uniform(-0.25, 0.25)];
        let (h, t) = (BIN_INNER_HALF, WALL_THICKNESS);
        let wall_z = TABLE_TOP_Z + WALL_HEIGHT / 2.0;
        // Floor plate, then walls at -x, +x (between the others), -y, +y.
        let parts: [([f64; 3], [f64; 3]); 5] = [
            ([0.0, 0.0, TABLE_TOP_Z + t / 2.0], [h, h, t / 2.0]),
            ([-h - t / 2.0, 0.0, wall_z], [t / 2.0, h, WALL_HEIGHT / 2.0]),
            ([h + t / 2.0, 0.0, wall_z], [t / 2.0, h, WALL_HEIGHT / 2.0]),
            (
                [0.0, -h - t / 2.0, wall_z],
                [h + t, t / 2.0, WALL_HEIGHT / 2.0],
            ),
            (
                [0.0, h + t / 2.0, wall_z],
                [h + t, t / 2.0, WALL_HEIGHT / 2.0],
            ),
        ];
        for (k, (offset, half)) in parts.into_iter().enumerate() {
            world.add(ObjectSpec {
                name: if k == 0 {
                    "bin".into()
                } else {
                    format!("bin_wall{k}")
                },
                shape: ObjectShape::Cuboid { half },
                material: Material::solid(BIN_COLOUR),
                pose: pose(
                    [bin[0] + offset[0], bin[1] + offset[1], offset[2]],
                    Quaternion::IDENTITY,
                ),
                role: ObjectRole::Fixed,
            });
        }
        let spots = block_spots(rng, bin, 3);
        let colours = distinct_colours(rng, variation, spots.len());
        for (k, (p, &colour)) in spots.iter().zip(&colours).enumerate() {
            let yaw = rng.uniform(-0.6, 0.6);
            let index = world.add(ObjectSpec {
                name: if k == 0 {
                    "block".into()
                } else {
                    format!("distractor{k}")
                },
                shape: ObjectShape::Cuboid {
                    half: [BLOCK_HALF; 3],
                },
                material: Material::solid(COLOURS[colour].1),
                pose: pose(
                    [p[0], p[1], TABLE_TOP_Z + BLOCK_HALF + 1e-4],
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
        let (Some(b), Some(bin)) = (world.find("block"), world.find("bin")) else {
            return false;
        };
        if world.arm.held.is_some_and(|(i, _)| i == b) {
            return false;
        }
        let p = world.object_pose(b).translation;
        let c = world.object_pose(bin).translation;
        (p.x - c.x).abs() < BIN_INNER_HALF
            && (p.y - c.y).abs() < BIN_INNER_HALF
            && p.z < TABLE_TOP_Z + WALL_HEIGHT
    }

    fn expert(&self, world: &World) -> Vec<ExpertAction> {
        let (Some(b), Some(bin)) = (world.find("block"), world.find("bin")) else {
            return Vec::new();
        };
        let block = world.object_pose(b);
        let p = block.translation;
        let c = world.object_pose(bin).translation;
        let grip = top_down(face_yaw(&block.rotation));
        let over = TABLE_TOP_Z + WALL_HEIGHT + CLEARANCE;
        // The block's bottom 2 cm above the walls when released.
        let drop = TABLE_TOP_Z + WALL_HEIGHT + BLOCK_HALF + 0.02;
        vec![
            action([p.x, p.y, p.z + CLEARANCE], grip, true, false),
            action([p.x, p.y, p.z], grip, false, true),
            action([p.x, p.y, over], grip, false, false),
            action([c.x, c.y, over], grip, false, false),
            // Lower, then open (one action: RLBench moves the arm, then the gripper).
            action([c.x, c.y, drop], grip, true, false),
            action([c.x, c.y, over], grip, true, false),
        ]
    }
}
