//! `put_item_in_drawer` (RLBench): a chest of three drawers (bottom, middle, top) with a block on
//! top of it; open the named drawer and put the block inside. As RLBench's, success is the block
//! inside that drawer. Ours: the chest is hollow (fixed boards), each drawer a front panel on a
//! prismatic rail (the grasped part; it slides with the tool along the rail) with a floor, sides
//! and a back as parts of its body, so a drawer is an open box that carries what lies in it. The
//! chest faces the robot (the front camera sees its back). The expert: in front of the handle,
//! grasp it, pull and let go, up turning the hand to point down, above the block, grasp it, lift,
//! over the open drawer, down and release, and up.

use nalgebra::Vector3;
use tvve_geom::{Quaternion, SeededRng};

use super::angles::{face_yaw, fold};
use super::open_drawer::handle_roll;
use super::wrist::wrist_friendly;
use super::{
    ExpertAction, Task, action, check_variation, facing_forward_fingers_vertical, pose, top_down,
};
use crate::object::{ObjectRole, ObjectShape, ObjectSpec};
use crate::raster::Material;
use crate::world::TABLE_TOP_Z;
use crate::{SimError, World};

/// Drawer names by variation.
pub const DRAWERS: [&str; 3] = ["bottom", "middle", "top"];
/// Half width (y) and half height of a drawer.
const HALF_W: f64 = 0.14;
const HALF_H: f64 = 0.025;
/// Depth of a drawer behind its front panel.
const DEPTH: f64 = 0.23;
/// Height of each drawer's centre above the table.
const DRAWER_Z: [f64; 3] = [0.12, 0.175, 0.23];
/// Thickness of the front panel, and of the other boards.
const PANEL: f64 = 0.012;
const BOARD: f64 = 0.008;
/// How far a drawer slides, and how far the expert pulls it.
const TRAVEL: f64 = 0.2;
const PULL: f64 = 0.16;
/// Height of the chest.
const CHEST_H: f64 = 0.27;
/// Half side of the block.
pub const ITEM_HALF: f64 = 0.02;

/// The task.
pub struct PutItemInDrawer;

/// The hand pitched down from the roll `up` of [`super::facing_forward_fingers_vertical`]: its long side stays along x
/// (yaw 0 or pi), so it clears the drawer's panel while it turns.
fn pitched(up: bool) -> Quaternion {
    top_down(if up { 0.0 } else { std::f64::consts::PI })
}

/// Where the hand pitches down to after letting go of the handle at `p`: above the height from
/// which it comes down on the block, so it never passes low in front of the block.
fn lifted(p: &[f64; 3]) -> [f64; 3] {
    [p[0], p[1], TABLE_TOP_Z + CHEST_H + 0.12]
}

/// A fixed box by its world (min, max) corners, axis-aligned.
fn board(name: String, min: [f64; 3], max: [f64; 3], colour: [f32; 3]) -> ObjectSpec {
    ObjectSpec {
        name,
        shape: ObjectShape::Cuboid {
            half: std::array::from_fn(|j| (max[j] - min[j]) / 2.0),
        },
        material: Material::solid(colour),
        pose: pose(
            std::array::from_fn(|j| (max[j] + min[j]) / 2.0),
            Quaternion::IDENTITY,
        ),
        role: ObjectRole::Fixed,
    }
}

/// The inside of the named drawer as (min, max) corners, from its front panel's current pose.
fn inside(world: &World) -> Option<(Vector3<f64>, Vector3<f64>)> {
    let panel = world.object_pose(world.target?).translation;
    let x0 = panel.x + PANEL / 2.0 + 0.001;
    Some((
        Vector3::new(x0, panel.y - HALF_W + BOARD, panel.z - HALF_H + BOARD),
        Vector3::new(
            x0 + DEPTH - BOARD,
            panel.y + HALF_W - BOARD,
            panel.z + HALF_H,
        ),
    ))
}

impl Task for PutItemInDrawer {
    fn name(&self) -> &'static str {
        "put_item_in_drawer"
    }

    fn variations(&self) -> usize {
        DRAWERS.len()
    }

    fn instructions(&self, variation: usize) -> Vec<String> {
        let d = DRAWERS[variation % DRAWERS.len()];
        vec![
            format!("put item in {d} drawer"),
            format!("put the block away in the {d} drawer"),
            format!("open the {d} drawer and place the block inside of it"),
            format!("leave the block in the {d} drawer"),
        ]
    }

    fn init(
        &self,
        world: &mut World,
        rng: &mut SeededRng,
        variation: usize,
    ) -> Result<(), SimError> {
        check_variation(self, variation)?;
        // The drawers' fronts stick out of the chest's front at `front` by their panel.
        let (front, y) = (rng.uniform(0.33, 0.37), rng.uniform(-0.1, 0.1));
        let wood = [0.55, 0.4, 0.3];
        let (t, z0) = (BOARD, TABLE_TOP_Z);
        let (x1, side) = (front + DEPTH + 0.012, HALF_W + 0.005);
        // Sides, back, top and the plinth under the bottom drawer.
        let boards = [
            ([front, y - side - t, z0], [x1, y - side, z0 + CHEST_H]),
            ([front, y + side, z0], [x1, y + side + t, z0 + CHEST_H]),
            ([x1, y - side - t, z0], [x1 + t, y + side + t, z0 + CHEST_H]),
            (
                [front, y - side - t, z0 + CHEST_H - t],
                [x1, y + side + t, z0 + CHEST_H],
            ),
            (
                [front, y - side, z0],
                [x1, y + side, z0 + DRAWER_Z[0] - HALF_H - 0.005],
            ),
        ];
        for (k, (min, max)) in boards.into_iter().enumerate() {
            world.add(board(format!("chest{k}"), min, max, wood));
        }
        for (k, name) in DRAWERS.iter().enumerate() {
            let zc = z0 + DRAWER_Z[k];
            let (p0, p1) = (front - PANEL, front);
            let panel = world.add(ObjectSpec {
                name: format!("drawer_{name}"),
                shape: ObjectShape::Cuboid {
                    half: [PANEL / 2.0, HALF_W, HALF_H],
                },
                material: Material::solid([0.7, 0.55, 0.42]),
                pose: pose([(p0 + p1) / 2.0, y, zc], Quaternion::IDENTITY),
                role: ObjectRole::Sliding {
                    axis: [-1.0, 0.0, 0.0],
                    travel: TRAVEL,
                    handle: [-PANEL / 2.0 - 0.03, 0.0, 0.0],
                },
            });
            // Floor, sides and back behind the panel, 1 mm apart.
            let (a, b) = (p1 + 0.001, p1 + 0.001 + DEPTH - BOARD - 0.001);
            let (lo, hi) = (zc - HALF_H, zc + HALF_H);
            let parts = [
                ([a, y - HALF_W, lo], [b, y + HALF_W, lo + BOARD]),
                (
                    [a, y - HALF_W, lo + BOARD + 0.001],
                    [b, y - HALF_W + BOARD, hi],
                ),
                (
                    [a, y + HALF_W - BOARD, lo + BOARD + 0.001],
                    [b, y + HALF_W, hi],
                ),
                (
                    [b + 0.001, y - HALF_W, lo],
                    [b + 0.001 + BOARD, y + HALF_W, hi],
                ),
            ];
            for (j, (min, max)) in parts.into_iter().enumerate() {
                let part = board(format!("drawer_{name}_{j}"), min, max, [0.62, 0.48, 0.36]);
                world.add_part_at(panel, part);
            }
            if k == variation {
                world.target = Some(panel);
            }
        }
        let item = [
            front + rng.uniform(0.03, 0.07),
            y + rng.uniform(-0.08, 0.08),
        ];
        world.add(ObjectSpec {
            name: "item".into(),
            shape: ObjectShape::Cuboid {
                half: [ITEM_HALF; 3],
            },
            material: Material::solid([0.15, 0.45, 0.85]),
            pose: pose(
                [item[0], item[1], z0 + CHEST_H + ITEM_HALF + 1e-4],
                Quaternion::from_axis_angle(Vector3::z(), rng.uniform(-0.6, 0.6)),
            ),
            role: ObjectRole::Graspable,
        });
        world.settle(40)
    }

    fn success(&self, world: &World) -> bool {
        let (Some(item), Some((lo, hi))) = (world.find("item"), inside(world)) else {
            return false;
        };
        if world.arm.held.is_some_and(|(h, _)| h == item) {
            return false;
        }
        let p = world.object_pose(item).translation;
        (0..3).all(|k| p[k] > lo[k] && p[k] < hi[k])
    }

    fn expert(&self, world: &World) -> Vec<ExpertAction> {
        let (Some(d), Some(item)) = (world.target, world.find("item")) else {
            return Vec::new();
        };
        let ObjectRole::Sliding { handle, .. } = world.objects[d].spec.role else {
            return Vec::new();
        };
        let h = world.object_pose(d).transform_point(handle.into());
        let handle_points = [
            [h.x - 0.1, h.y, h.z],
            [h.x, h.y, h.z],
            [h.x - PULL, h.y, h.z],
        ];
        // The roll the arm reaches at the handle's points (as `open_drawer`'s expert).
        let up = handle_roll(world, &handle_points);
        let pull = facing_forward_fingers_vertical(up);
        let pitched = pitched(up);
        let block = world.object_pose(item);
        let b = block.translation;
        // Hand across y over the block (it then fits between the drawer's sides): the block's
        // face yaw nearest 90 degrees.
        let quarter = std::f64::consts::FRAC_PI_2;
        let yaw = face_yaw(&block.rotation) + quarter;
        let grip = top_down(fold(yaw, std::f64::consts::TAU));
        // Over the middle of the open drawer's part outside the chest.
        let panel = world.object_pose(d).translation;
        let (dx, dy) = (panel.x + (PANEL - PULL) / 2.0, panel.y);
        let floor = h.z - HALF_H + BOARD;
        let over = TABLE_TOP_Z + CHEST_H + 0.07;
        // Back off the let-go panel before turning the hand down, so that no path of the
        // turn sweeps the hand through it.
        let clear = [handle_points[2][0] - 0.06, h.y, h.z];
        // (position, rotation, open at the end); the hand may take its other half turn on the
        // way to the block (above the chest, empty).
        let keyframes = [
            (handle_points[0], pull, true),
            (handle_points[1], pull, false),
            // Pull, then let go (one action: RLBench moves the arm, then the gripper).
            (handle_points[2], pull, true),
            (clear, pull, true),
            // Up, turning the hand to point down.
            (lifted(&clear), pitched, true),
            ([b.x, b.y, b.z + 0.08], grip, true),
            ([b.x, b.y, b.z], grip, false),
            ([b.x, b.y, over], grip, false),
            ([dx, dy, over], grip, false),
            ([dx, dy, floor + ITEM_HALF + 0.005], grip, true),
            ([dx, dy, floor + ITEM_HALF + 0.12], grip, true),
        ];
        let turns: Vec<_> = keyframes
            .iter()
            .enumerate()
            .map(|(k, (p, r, _))| (*p, *r, k == 5))
            .collect();
        // Collision checks on the way to the handle, on the way to the block, and carrying it
        // over. The pull goes unchecked: the fingers close on the handle and drag the drawer's
        // box with them, so the planner, which sees the drawer where it stands, finds the hand in
        // it on some seeds.
        let checked = [0, 5, 7, 8];
        keyframes
            .iter()
            .zip(wrist_friendly(world, &turns))
            .enumerate()
            .map(|(k, ((p, _, open), r))| action(*p, r, *open, !checked.contains(&k)))
            .collect()
    }
}
