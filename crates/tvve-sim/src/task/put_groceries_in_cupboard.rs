//! `put_groceries_in_cupboard` (RLBench): put the named grocery item in the cupboard. Ours is a
//! cupboard of fixed thin boards (a raised floor block, a ceiling, a back and two side walls) with
//! its open front facing the robot, and three standing grocery boxes in a row on the table in
//! front of it; the variation names the item (RLBench's has nine items and a wall-mounted
//! cupboard). Success when the named item rests, not held, inside the cupboard's interior. The
//! expert grasps the item from the front, the gripper horizontal (a top-down hand cannot pass
//! under the cupboard's ceiling), lifts it to the cupboard floor's height, carries it in front of
//! the opening, moves it in, lowers and releases it, and backs out.

use nalgebra::Vector3;
use tvve_geom::{Quaternion, SeededRng};

use super::{
    COLOURS, ExpertAction, Task, action, check_variation, facing_forward_fingers_level, pose,
};
use crate::object::{ObjectRole, ObjectShape, ObjectSpec};
use crate::raster::Material;
use crate::robot::{HOME, IkOptions, solve_ik};
use crate::world::TABLE_TOP_Z;
use crate::{SimError, World, in_collision, plan_motion};

/// The grocery items by variation: name (colour first) and half sides (standing, height on z).
pub const ITEMS: [(&str, [f64; 3]); 3] = [
    ("red soup can", [0.022, 0.022, 0.045]),
    ("yellow mustard bottle", [0.02, 0.025, 0.05]),
    ("blue sugar box", [0.025, 0.03, 0.048]),
];
/// Colours of the items (indices into [`COLOURS`]).
const ITEM_COLOURS: [usize; 3] = [0, 3, 2];
/// Interior of the cupboard: depth (x), half width (y), height (z).
pub const INTERIOR: [f64; 3] = [0.2, 0.125, 0.18];
/// Height of the cupboard's floor above the table.
pub const FLOOR_HEIGHT: f64 = 0.1;
/// Thickness of the boards.
const BOARD: f64 = 0.01;
/// Spacing of the items along y: the hand reaches 0.1 m either side of the fingers.
const ITEM_SPACING: f64 = 0.17;
/// The expert grasps this far above an item's centre: with the gripper horizontal, the wrist's
/// links then clear the table (hence items about 0.1 m tall).
const GRASP_ABOVE_CENTRE: f64 = 0.015;
/// Gap under a carried item when it moves into the cupboard.
const CARRY_GAP: f64 = 0.012;

/// The task.
pub struct PutGroceriesInCupboard;

/// The cupboard's interior as (min, max) corners, from the floor board's pose.
fn interior(world: &World) -> Option<(Vector3<f64>, Vector3<f64>)> {
    let floor = world.object_pose(world.find("cupboard")?).translation;
    let front = floor.x - (INTERIOR[0] + BOARD) / 2.0;
    let z = TABLE_TOP_Z + FLOOR_HEIGHT;
    Some((
        Vector3::new(front, floor.y - INTERIOR[1], z),
        Vector3::new(front + INTERIOR[0], floor.y + INTERIOR[1], z + INTERIOR[2]),
    ))
}

impl Task for PutGroceriesInCupboard {
    fn name(&self) -> &'static str {
        "put_groceries_in_cupboard"
    }

    fn variations(&self) -> usize {
        ITEMS.len()
    }

    fn instructions(&self, variation: usize) -> Vec<String> {
        let item = ITEMS[variation % ITEMS.len()].0;
        vec![
            format!("put the {item} in the cupboard"),
            format!("pick up the {item} and place it in the cupboard"),
            format!("move the {item} to the cupboard"),
            format!("put away the {item} in the cupboard"),
        ]
    }

    fn init(
        &self,
        world: &mut World,
        rng: &mut SeededRng,
        variation: usize,
    ) -> Result<(), SimError> {
        check_variation(self, variation)?;
        let (front, cy) = (rng.uniform(0.25, 0.31), rng.uniform(-0.1, 0.1));
        let [d, w, h] = INTERIOR;
        let (t, f) = (BOARD, TABLE_TOP_Z + FLOOR_HEIGHT);
        let top = f + h;
        let (x0, x1, y0, y1) = (front, front + d, cy - w, cy + w);
        // The floor block (from the table up), the back, right and left walls and the ceiling,
        // by their (min, max) corners.
        let boards = [
            ("cupboard", [x0, y0 - t, TABLE_TOP_Z], [x1 + t, y1 + t, f]),
            ("cupboard_back", [x1, y0 - t, f], [x1 + t, y1 + t, top]),
            ("cupboard_right", [x0, y0 - t, f], [x1, y0, top]),
            ("cupboard_left", [x0, y1, f], [x1, y1 + t, top]),
            ("cupboard_top", [x0, y0 - t, top], [x1 + t, y1 + t, top + t]),
        ];
        for (name, min, max) in boards {
            world.add(ObjectSpec {
                name: name.into(),
                shape: ObjectShape::Cuboid {
                    half: std::array::from_fn(|j| (max[j] - min[j]) / 2.0),
                },
                material: Material::solid([0.6, 0.45, 0.32]),
                pose: pose(
                    std::array::from_fn(|j| (max[j] + min[j]) / 2.0),
                    Quaternion::IDENTITY,
                ),
                role: ObjectRole::Fixed,
            });
        }
        // The items stand in a row across y, in a seeded order, a little jittered.
        let row = rng.uniform(-0.08, 0.08);
        let mut slots = vec![-1.0, 0.0, 1.0];
        for (k, (name, half)) in ITEMS.iter().enumerate() {
            let s = slots.remove(rng.below(slots.len()));
            let y = row + s * ITEM_SPACING + rng.uniform(-0.01, 0.01);
            let index = world.add(ObjectSpec {
                name: name.replace(' ', "_"),
                shape: ObjectShape::Cuboid { half: *half },
                material: Material::solid(COLOURS[ITEM_COLOURS[k]].1),
                pose: pose(
                    [rng.uniform(0.11, 0.15), y, TABLE_TOP_Z + half[2] + 1e-4],
                    Quaternion::from_axis_angle(Vector3::z(), rng.uniform(-0.15, 0.15)),
                ),
                role: ObjectRole::Graspable,
            });
            if k == variation {
                world.target = Some(index);
            }
        }
        world.settle(40)
    }

    fn success(&self, world: &World) -> bool {
        let (Some(i), Some((lo, hi))) = (world.target, interior(world)) else {
            return false;
        };
        if world.arm.held.is_some_and(|(h, _)| h == i) {
            return false;
        }
        let p = world.object_pose(i).translation;
        (0..3).all(|k| p[k] > lo[k] && p[k] < hi[k])
    }

    fn expert(&self, world: &World) -> Vec<ExpertAction> {
        let (Some(i), Some((lo, hi))) = (world.target, interior(world)) else {
            return Vec::new();
        };
        let ObjectShape::Cuboid { half } = world.objects[i].spec.shape else {
            return Vec::new();
        };
        let p = world.object_pose(i).translation;
        let grasp = [p.x, p.y, p.z + GRASP_ABOVE_CENTRE];
        // Tool height that carries the item's bottom just above the cupboard's floor.
        let z_in = lo.z + half[2] + GRASP_ABOVE_CENTRE + CARRY_GAP;
        let (cx, cy) = ((lo.x + hi.x) / 2.0, (lo.y + hi.y) / 2.0);
        // Behind and above the item, on it, lifted clear of the other items, in front of the
        // opening, in, down (to release), back out.
        let points = [
            [p.x - 0.08, p.y, grasp[2] + 0.08],
            grasp,
            [p.x, p.y, z_in + 0.05],
            [lo.x - 0.08, cy, z_in],
            [cx, cy, z_in],
            [cx, cy, z_in - CARRY_GAP + 0.004],
            [lo.x - 0.12, cy, z_in],
        ];
        // Take the roll the arm reaches at every keyframe in turn (each solve starting where the
        // last one ended, as the planner's do), clear of the scene at the pre-grasp.
        let usable = |up: &bool| {
            let rotation = facing_forward_fingers_level(*up);
            let ik = IkOptions {
                restarts: 48,
                max_iterations: 400,
                ..IkOptions::default()
            };
            let mut q = HOME;
            // The planner finds a collision-free way from the arm's start to the pre-grasp.
            plan_motion(world, &pose(points[0], rotation), false).is_ok()
                && points.iter().enumerate().all(|(k, t)| {
                    solve_ik(&world.kinematics, &pose(*t, rotation), &q, &ik)
                        .inspect(|next| q = *next)
                        .is_ok_and(|next| k != 0 || !in_collision(world, &next))
                })
        };
        let rotation =
            facing_forward_fingers_level([true, false].into_iter().find(usable).unwrap_or(true));
        points
            .iter()
            .enumerate()
            .map(|(k, t)| {
                // Open to approach, closed on the item, open once it is down inside.
                let open = k == 0 || k >= 5;
                // Collisions count only on the way to the item and to the opening (the item
                // rests on the table when lifted, and the hand works close to the walls).
                let ignore = !matches!(k, 0 | 3);
                action(*t, rotation, open, ignore)
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Env, EnvOptions};

    #[test]
    fn unknown_variation_is_an_error() {
        assert!(
            Env::new(
                Box::new(PutGroceriesInCupboard),
                0,
                ITEMS.len(),
                EnvOptions::blind()
            )
            .is_err()
        );
        for (v, (name, _)) in ITEMS.iter().enumerate() {
            let instructions = PutGroceriesInCupboard.instructions(v);
            assert!(instructions.len() >= 3 && instructions.iter().all(|s| s.contains(name)));
        }
    }

    #[test]
    fn an_item_released_in_front_of_the_cupboard_does_not_count() {
        for seed in 0..6 {
            let variation = seed as usize % ITEMS.len();
            let mut env = Env::new(
                Box::new(PutGroceriesInCupboard),
                seed,
                variation,
                EnvOptions::blind(),
            )
            .unwrap();
            let mut actions = env.task().expert(&env.world);
            // Up to the pose in front of the opening, then open there instead of going in.
            actions.truncate(4);
            let mut drop = actions[3];
            drop[7] = 1.0;
            actions.push(drop);
            for a in &actions {
                assert!(!env.step(a).unwrap(), "seed {seed}: solved early");
            }
            let item = env.world.target.unwrap();
            assert!(env.world.arm.held.is_none(), "seed {seed}: still held");
            let (lo, _) = interior(&env.world).unwrap();
            let p = env.world.object_pose(item).translation;
            assert!(p.x < lo.x && p.z < lo.z, "seed {seed}: item at {p:?}");
        }
    }
}
