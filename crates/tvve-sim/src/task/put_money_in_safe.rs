//! `put_money_in_safe` (RLBench): put the stack of bank notes on the named shelf (bottom, middle
//! or top) of a safe. Ours is a safe of fixed boards (a base block, two shelf boards, a ceiling,
//! a back and two side walls) with its open front facing the robot, and the notes as one flat
//! graspable box. Unlike RLBench, the safe has no door and is not rotated, and the notes lie on
//! a stand beside it rather than on the table: the hand enters a shelf horizontally (a top-down
//! hand does not fit between shelves), and a horizontal hand cannot reach an object flat on the
//! table without its wrist hitting the table. Success as in RLBench: the notes rest inside the
//! named shelf and nothing is grasped. The expert comes in behind the notes, grasps them, carries
//! them in front of the shelf, slides them in and lets go: six keyframes per demo (PerAct's
//! RLBench demos: five on average).

use tvve_geom::{Quaternion, SeededRng};

use super::assembly::fixed_box;
use super::{ExpertAction, Task, action, check_variation, facing_forward_fingers_level, pose};
use crate::object::{ObjectRole, ObjectShape, ObjectSpec};
use crate::raster::Material;
use crate::robot::{HOME, IkOptions, solve_ik};
use crate::world::TABLE_TOP_Z;
use crate::{SimError, World, in_collision, plan_motion};

/// Shelf names by variation (RLBench's `index_dic`).
const SHELVES: [&str; 3] = ["bottom", "middle", "top"];
/// Half sides of the stack of notes (depth along x, width along y, thickness).
pub const MONEY: [f64; 3] = [0.035, 0.02, 0.008];
/// Height of the bottom shelf's surface (and of the stand's top) above the table: a horizontal
/// hand's wrist clears the table from here up.
const SHELF0: f64 = 0.075;
/// Vertical distance between shelf surfaces.
pub const PITCH: f64 = 0.075;
/// Inside depth (x) and half width (y) of the safe.
const INSIDE: [f64; 2] = [0.14, 0.08];
/// Thickness of the boards.
const BOARD: f64 = 0.01;
/// The expert grasps the notes this far behind their centre (the fingers hold their back half).
const GRASP_BEHIND: f64 = 0.02;
/// How far past the safe's front face the tool goes to put the notes down.
const INSERT: f64 = 0.04;

/// The task.
pub struct PutMoneyInSafe;

/// The safe's front face x and centre y, from its base block.
fn safe_frame(world: &World) -> Option<(f64, f64)> {
    let base = world.object_pose(world.find("safe")?).translation;
    Some((base.x - (INSIDE[0] + BOARD) / 2.0, base.y))
}

/// The surface height of shelf `k` (world z).
fn shelf_z(k: usize) -> f64 {
    TABLE_TOP_Z + SHELF0 + PITCH * k as f64
}

impl Task for PutMoneyInSafe {
    fn name(&self) -> &'static str {
        "put_money_in_safe"
    }

    fn variations(&self) -> usize {
        SHELVES.len()
    }

    fn instructions(&self, variation: usize) -> Vec<String> {
        let s = SHELVES[variation % SHELVES.len()];
        vec![
            format!("put the money away in the safe on the {s} shelf"),
            format!("leave the money on the {s} shelf on the safe"),
            format!("place the stack of bank notes on the {s} shelf of the safe"),
        ]
    }

    fn init(
        &self,
        world: &mut World,
        rng: &mut SeededRng,
        variation: usize,
    ) -> Result<(), SimError> {
        check_variation(self, variation)?;
        let (front, cy) = (rng.uniform(0.22, 0.27), rng.uniform(-0.12, 0.12));
        let steel = Material::solid([0.42, 0.44, 0.47]);
        let (d, w, t) = (INSIDE[0], INSIDE[1], BOARD);
        let (x0, x1, y0, y1) = (front, front + d, cy - w, cy + w);
        let top = shelf_z(SHELVES.len());
        // The base block (from the table to the bottom shelf), the shelf boards, the ceiling,
        // the back and the side walls, by their (min, max) corners.
        fixed_box(
            world,
            "safe",
            [x0, y0 - t, TABLE_TOP_Z],
            [x1 + t, y1 + t, shelf_z(0)],
            &steel,
        );
        for k in 1..SHELVES.len() {
            let z = shelf_z(k);
            fixed_box(
                world,
                format!("safe_shelf{k}"),
                [x0, y0, z - t],
                [x1, y1, z],
                &steel,
            );
        }
        let boards = [
            ("safe_top", [x0, y0 - t, top], [x1 + t, y1 + t, top + t]),
            ("safe_back", [x1, y0 - t, shelf_z(0)], [x1 + t, y1 + t, top]),
            ("safe_right", [x0, y0 - t, shelf_z(0)], [x1, y0, top]),
            ("safe_left", [x0, y1, shelf_z(0)], [x1, y1 + t, top]),
        ];
        for (name, min, max) in boards {
            fixed_box(world, name, min, max, &steel);
        }
        // The notes on a stand narrower than them (the fingers pass beside it), beside the safe
        // on the side with room.
        let side = if cy > 0.0 { -1.0 } else { 1.0 };
        let (mx, my) = (rng.uniform(0.1, 0.18), cy + side * rng.uniform(0.2, 0.27));
        fixed_box(
            world,
            "money_stand",
            [mx - 0.03, my - 0.012, TABLE_TOP_Z],
            [mx + 0.03, my + 0.012, shelf_z(0)],
            &Material::solid([0.3, 0.22, 0.16]),
        );
        let money = world.add(ObjectSpec {
            name: "money".into(),
            shape: ObjectShape::Cuboid { half: MONEY },
            material: Material::solid([0.45, 0.7, 0.45]),
            pose: pose([mx, my, shelf_z(0) + MONEY[2] + 1e-4], Quaternion::IDENTITY),
            role: ObjectRole::Graspable,
        });
        world.target = Some(money);
        world.settle(40)
    }

    fn success(&self, world: &World) -> bool {
        let (Some(m), Some((front, cy))) = (world.target, safe_frame(world)) else {
            return false;
        };
        let p = world.object_pose(m).translation;
        let z = shelf_z(world.variation % SHELVES.len());
        world.arm.held.is_none()
            && p.x > front + 0.02
            && p.x < front + INSIDE[0]
            && (p.y - cy).abs() < INSIDE[1]
            && p.z > z
            && p.z < z + 2.0 * MONEY[2] + 0.01
    }

    fn expert(&self, world: &World) -> Vec<ExpertAction> {
        let (Some(m), Some((front, cy))) = (world.target, safe_frame(world)) else {
            return Vec::new();
        };
        let p = world.object_pose(m).translation;
        let grasp = [p.x - GRASP_BEHIND, p.y, p.z];
        // The notes 4 mm above the shelf when they go in.
        let z_in = shelf_z(world.variation % SHELVES.len()) + MONEY[2] + 0.004;
        // Behind the notes, on them, in front of the shelf, in (to release).
        let points = [
            [grasp[0] - 0.1, grasp[1], grasp[2]],
            grasp,
            [front - 0.07, cy, z_in],
            [front + INSERT, cy, z_in],
        ];
        // The roll the arm reaches collision-free from where it starts, and then at every
        // keyframe in turn, each solve starting from the last.
        let usable = |up: &bool| {
            if plan_motion(
                world,
                &pose(points[0], facing_forward_fingers_level(*up)),
                false,
            )
            .is_err()
            {
                return false;
            }
            let ik = IkOptions {
                restarts: 48,
                max_iterations: 400,
                ..IkOptions::default()
            };
            let mut q = HOME;
            points.iter().enumerate().all(|(k, t)| {
                solve_ik(
                    &world.kinematics,
                    &pose(*t, facing_forward_fingers_level(*up)),
                    &q,
                    &ik,
                )
                .inspect(|next| q = *next)
                .is_ok_and(|next| k > 1 || !in_collision(world, &next))
            })
        };
        let rotation =
            facing_forward_fingers_level([true, false].into_iter().find(usable).unwrap_or(true));
        points
            .iter()
            .enumerate()
            .map(|(k, t)| {
                // Open to approach, closed on the notes, open once they are in. Collisions count
                // on the way to the notes only (they leave the stand touching it, and the hand
                // works at the safe's front face).
                action(*t, rotation, k == 0 || k == 3, k >= 2)
            })
            .collect()
    }
}
