//! `stack_cups` (RLBench): three cups stand on the table; stack the other two into the cup of
//! the named colour. Ours: a cup is a compound of boxes, square and stepped so that cups nest (a
//! narrow lower part with a bottom, a ledge, and a wider upper part on top): a cup put into
//! another rests its bottom on that cup's lower walls, 4 cm up (RLBench's cups are round and
//! tapered). As in RLBench, the cups stand upright and unturned, and success is both other cups in
//! the named one with nothing grasped; the distractor colours are distinct here. The expert, per
//! cup: above its near rim, down and grasp the rim, lift, over the stack, down and let go, and
//! straight up between the two cups: 16 keyframes per demo (PerAct's RLBench demos: ten on
//! average; RLBench does not stop at every waypoint, our planner does).

use tvve_geom::SeededRng;

use super::angles::yaw;
use super::assembly::compound;
use super::{
    COLOURS, ExpertAction, Task, action, check_variation, distinct_colours, pose, spawn_positions,
    top_down,
};
use crate::object::{ObjectRole, ObjectShape, ObjectSpec};
use crate::raster::Material;
use crate::world::TABLE_TOP_Z;
use crate::{SimError, World};

/// Outer half sides of a cup's lower and upper parts: a cup put into another stands 1.5 cm clear
/// of its upper walls, out of the physics' speculative contact reach when it goes in fast.
const LOWER: f64 = 0.025;
const UPPER: f64 = 0.045;
/// Wall thickness.
const WALL: f64 = 0.005;
/// Height of the lower part (the bottom and its walls): a cup put into another rests its bottom
/// on that cup's lower walls, this far up.
pub const STEP: f64 = 0.04;
/// Height of the upper part, on top of the lower one (short of [`STEP`], so that a nested cup's
/// upper walls stay clear of the rim under them).
const UPPER_H: f64 = 0.035;
/// Outer half side of the ledge from the lower part's top out towards the upper walls (2 mm short
/// of them, so that a nested cup's ledge never touches the walls around it).
const LEDGE: f64 = 0.038;
/// The grasped wall (the upper part's -x wall, the cup's owner) from the cup's base centre.
const RIM_WALL: [f64; 3] = [-(UPPER - WALL / 2.0), 0.0, STEP + UPPER_H / 2.0];
/// The tool grasps this far above the grasped wall's centre: the fingers hold the wall's top
/// 2.25 cm, and the hand stays 2.75 cm above the rim (out of the physics' contact reach).
const GRASP_ABOVE: f64 = 0.0;
/// How far above its rest a cup is let go: more than the cup's last 5 ms of travel, so that the
/// descent never presses on the stack below through the physics' speculative contacts.
const RELEASE_GAP: f64 = 0.006;
/// How far (xy, metres) a stacked cup may stand from the named cup's axis.
const XY_TOLERANCE: f64 = 0.012;

/// The task.
pub struct StackCups;

/// The boxes of a cup as (centre from the base centre, half sides): the bottom, the lower and
/// upper parts' walls, and the ledge between them.
fn cup_boxes() -> Vec<([f64; 3], [f64; 3])> {
    let (l, u, t, s) = (LOWER, UPPER, WALL, STEP);
    let mut boxes = vec![([0.0, 0.0, t / 2.0], [l, l, t / 2.0])];
    // Walls at -x and +x (full width), then at -y and +y between them, of a square ring of
    // outer half side `outer` and thickness `width`.
    let ring = |boxes: &mut Vec<_>, outer: f64, width: f64, z: f64, hz: f64| {
        let c = outer - width / 2.0;
        boxes.extend([
            ([-c, 0.0, z], [width / 2.0, outer, hz]),
            ([c, 0.0, z], [width / 2.0, outer, hz]),
            ([0.0, -c, z], [outer - width, width / 2.0, hz]),
            ([0.0, c, z], [outer - width, width / 2.0, hz]),
        ]);
    };
    ring(&mut boxes, l, t, (s + t) / 2.0, (s - t) / 2.0);
    ring(&mut boxes, LEDGE, LEDGE - l, s - t / 2.0, t / 2.0);
    ring(&mut boxes, u, t, s + UPPER_H / 2.0, UPPER_H / 2.0);
    boxes
}

/// Adds a cup standing at (x, y); returns its owner's index (the grasped rim wall).
fn add_cup(world: &mut World, name: &str, x: f64, y: f64, colour: [f32; 3]) -> usize {
    let boxes = cup_boxes();
    let material = Material::solid(colour);
    let (rim, parts): (Vec<_>, Vec<_>) = boxes
        .into_iter()
        .enumerate()
        .partition(|(_, (c, _))| *c == RIM_WALL);
    let (_, (c, half)) = rim[0];
    let owner = ObjectSpec {
        name: name.into(),
        shape: ObjectShape::Cuboid { half },
        material: material.clone(),
        pose: pose([x + c[0], y + c[1], TABLE_TOP_Z + c[2] + 1e-4], yaw(0.0)),
        role: ObjectRole::Graspable,
    };
    let parts = parts
        .into_iter()
        .map(|(k, (p, half))| {
            (
                format!("{name}_part{k}"),
                ObjectShape::Cuboid { half },
                std::array::from_fn(|j| p[j] - RIM_WALL[j]),
                material.clone(),
            )
        })
        .collect();
    compound(world, owner, parts)
}

/// The base centre of the cup whose owner is `i`.
fn cup_base(world: &World, i: usize) -> nalgebra::Vector3<f64> {
    world
        .object_pose(i)
        .transform_point(nalgebra::Vector3::from(RIM_WALL.map(|v| -v)))
}

impl Task for StackCups {
    fn name(&self) -> &'static str {
        "stack_cups"
    }

    fn variations(&self) -> usize {
        COLOURS.len()
    }

    fn instructions(&self, variation: usize) -> Vec<String> {
        let c = COLOURS[variation % COLOURS.len()].0;
        vec![
            format!("stack the other cups on top of the {c} cup"),
            format!("put the remaining two cups on top of the {c} cup"),
            format!("pick up and set the cups down into the {c} cup"),
            format!("create a stack of cups with the {c} cup as its base"),
            format!("keeping the {c} cup on the table, stack the other two onto it"),
        ]
    }

    fn init(
        &self,
        world: &mut World,
        rng: &mut SeededRng,
        variation: usize,
    ) -> Result<(), SimError> {
        check_variation(self, variation)?;
        let spots = spawn_positions(rng, 3, (0.0, 0.35), (-0.25, 0.25), 0.17);
        let colours = distinct_colours(rng, variation, 3);
        // The named cup first (its owner is the world's target), then the two to stack.
        for (k, (p, &c)) in spots.iter().zip(&colours).enumerate() {
            let name = if k == 0 {
                "cup_named".to_string()
            } else {
                format!("cup{k}")
            };
            let i = add_cup(world, &name, p[0], p[1], COLOURS[c].1);
            if k == 0 {
                world.target = Some(i);
            }
        }
        world.settle(40)
    }

    fn success(&self, world: &World) -> bool {
        let Some(t) = world.target else {
            return false;
        };
        let base = cup_base(world, t);
        world.arm.held.is_none()
            && (1..3).all(|k| {
                world.find(&format!("cup{k}")).is_some_and(|i| {
                    let b = cup_base(world, i);
                    (b.xy() - base.xy()).norm() < XY_TOLERANCE && b.z > base.z + STEP - 0.01
                })
            })
    }

    fn expert(&self, world: &World) -> Vec<ExpertAction> {
        let Some(t) = world.target else {
            return Vec::new();
        };
        let base = cup_base(world, t);
        let grip = top_down(0.0);
        let mut actions = Vec::new();
        for level in 1..3 {
            let Some(i) = world.find(&format!("cup{level}")) else {
                return Vec::new();
            };
            let w = world.object_pose(i).translation;
            // The tool over the grasped wall when the cup's base is `level` steps up the stack
            // ([`RELEASE_GAP`] above its rest).
            let rel = w - cup_base(world, i);
            let (px, py) = (base.x + rel.x, base.y + rel.y);
            let place = base.z + STEP * level as f64 + rel.z + GRASP_ABOVE + RELEASE_GAP;
            // Carried with its bottom 3 cm over the stack's rim (out of the physics' contact
            // reach of the stack as it passes).
            let rim = base.z + STEP * level as f64 + UPPER_H;
            let carry = rim + 0.03 + rel.z + GRASP_ABOVE;
            // Above the rim, down and grasp it, up, over the stack, down to release; then
            // straight up out of the stack before the next cup (a path leaving sideways would
            // drag the open fingers across the rim between them).
            let grasp = [w.x, w.y, w.z + GRASP_ABOVE];
            actions.extend([
                action([grasp[0], grasp[1], carry], grip, true, false),
                action(grasp, grip, false, false),
                action([w.x, w.y, carry], grip, false, true),
                action([px, py, carry], grip, false, false),
                action([px, py, place], grip, true, true),
            ]);
            if level == 1 {
                actions.push(action([px, py, carry], grip, true, true));
            }
        }
        actions
    }
}
