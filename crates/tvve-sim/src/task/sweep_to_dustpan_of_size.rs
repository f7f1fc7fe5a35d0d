//! `sweep_to_dustpan_of_size` (PerAct's RLBench task): sweep the dirt into the tall or the short
//! dustpan with a broom. Ours: five small dirt cubes in a pile; two dustpans beyond it, one on
//! each side (which side is drawn per seed), each a flat floor with a back and two side walls
//! open towards the pile, the tall one with higher walls and a tall handle; and a broom lying
//! behind the pile, a compound of a handle and a wide head with a short guard at each end, both
//! on the table (RLBench's broom stands upright and is swept with the hand tilted). The dirt is
//! damped like a granular heap, so that the broom, at the planner's 0.5 m/s, pushes it rather
//! than kicks it. Success as in RLBench: every dirt cube lies in the named dustpan. The expert
//! grasps the handle from above, turns the broom to face the named dustpan from behind the pile,
//! and pushes the dirt in: four keyframes per demo (PerAct's RLBench demos: 4.6 on average).

use nalgebra::Vector3;
use tvve_geom::{Pose, SeededRng};

use super::angles::{yaw, yaw_of};
use super::assembly::{box_in, compound};
use super::wrist::wrist_friendly;
use super::{ExpertAction, Task, action, check_variation, pose, spawn_positions, top_down};
use crate::object::{ObjectRole, ObjectShape, ObjectSpec};
use crate::raster::Material;
use crate::world::TABLE_TOP_Z;
use crate::{SimError, World};

/// Dustpan names by variation, with their wall and handle heights.
const PANS: [(&str, f64, f64); 2] = [("tall", 0.05, 0.22), ("short", 0.04, 0.07)];
/// Number of dirt cubes, and their half side.
const DIRT: (usize, f64) = (5, 0.006);
/// Linear and angular damping of the dirt (1/s).
const DIRT_DAMPING: f32 = 20.0;
/// A dustpan's inside: depth (along its axis) and half width.
const PAN_INSIDE: [f64; 2] = [0.1, 0.11];
/// Distance from the pile's centre to a dustpan's centre, and the angle off +x of each side.
const PAN_DISTANCE: f64 = 0.2;
const PAN_ANGLE: f64 = 0.75;
/// The broom's head (depth along the broom, half width, half height).
const HEAD: [f64; 3] = [0.015, 0.07, 0.015];
/// The guards at the ends of the head (forward extent, half width, half height).
const GUARD: [f64; 3] = [0.012, 0.005, 0.015];
/// The broom's handle (half length along the broom, half width, half height).
const HANDLE: [f64; 3] = [0.11, 0.008, 0.008];
/// Height of the broom's bottom above the table top while it sweeps: a little below, so that no
/// dirt is pressed under the head (the held broom is kinematic; the table is not moved).
const SWEEP_GAP: f64 = -0.004;

/// The task.
pub struct SweepToDustpanOfSize;

/// The handle's centre from the head's centre, in the broom's frame (+x points out of the head).
const HANDLE_FROM_HEAD: [f64; 3] = [-(HEAD[0] + HANDLE[0]), 0.0, HANDLE[2] - HEAD[2]];

/// The frame of dustpan `k`: at its inside's centre on the table, +x pointing away from the pile.
fn pan_frame(world: &World, k: usize) -> Option<Pose> {
    world.find(&format!("dustpan_{}", PANS[k].0)).map(|i| {
        let p = world.object_pose(i);
        Pose {
            rotation: p.rotation,
            translation: Vector3::new(p.translation.x, p.translation.y, TABLE_TOP_Z),
        }
    })
}

/// Adds dustpan `k` with its frame at `frame`.
fn add_pan(world: &mut World, k: usize, frame: &Pose) {
    let (name, wall, handle) = PANS[k];
    let [d, w] = PAN_INSIDE;
    // Walls thick enough that a dirt cube hitting them fast does not pass through.
    let t = 0.02;
    let plastic = Material::solid([[0.2, 0.3, 0.7], [0.75, 0.45, 0.15]][k]);
    // The floor: a flat marker the dirt slides onto (named after the pan).
    world.add(box_in(
        format!("dustpan_{name}"),
        frame,
        [0.0, 0.0, 0.0005],
        [d / 2.0, w, 0.0005],
        &plastic,
        ObjectRole::Marker,
    ));
    let walls = [
        (
            [d / 2.0 + t / 2.0, 0.0, wall / 2.0],
            [t / 2.0, w + t, wall / 2.0],
        ),
        (
            [0.0, w + t / 2.0, wall / 2.0],
            [d / 2.0, t / 2.0, wall / 2.0],
        ),
        (
            [0.0, -w - t / 2.0, wall / 2.0],
            [d / 2.0, t / 2.0, wall / 2.0],
        ),
        (
            [d / 2.0 + t + 0.01, 0.0, handle / 2.0],
            [0.01, 0.01, handle / 2.0],
        ),
    ];
    for (j, (c, half)) in walls.into_iter().enumerate() {
        world.add(box_in(
            format!("dustpan_{name}_wall{j}"),
            frame,
            c,
            half,
            &plastic,
            ObjectRole::Fixed,
        ));
    }
}

/// The broom's heading (the yaw of its +x, out of the head) and its handle's centre.
fn broom(world: &World) -> Option<(f64, Vector3<f64>)> {
    let handle = world.object_pose(world.find("broom")?);
    Some((yaw_of(&handle.rotation), handle.translation))
}

impl Task for SweepToDustpanOfSize {
    fn name(&self) -> &'static str {
        "sweep_to_dustpan_of_size"
    }

    fn variations(&self) -> usize {
        PANS.len()
    }

    fn instructions(&self, variation: usize) -> Vec<String> {
        let s = PANS[variation % PANS.len()].0;
        vec![
            format!("sweep dirt to the {s} dustpan"),
            format!("sweep the dirt up into the {s} dustpan"),
            format!("use the broom to brush the dirt into the {s} dustpan"),
            format!("clean up the dirt with the {s} pan"),
        ]
    }

    fn init(
        &self,
        world: &mut World,
        rng: &mut SeededRng,
        variation: usize,
    ) -> Result<(), SimError> {
        check_variation(self, variation)?;
        let d = [rng.uniform(0.2, 0.26), rng.uniform(-0.05, 0.05)];
        // The tall dustpan on a seeded side, the short one on the other.
        let tall_side = if rng.below(2) == 0 { 1.0 } else { -1.0 };
        for k in 0..PANS.len() {
            let a = PAN_ANGLE * if k == 0 { tall_side } else { -tall_side };
            let frame = pose(
                [
                    d[0] + PAN_DISTANCE * a.cos(),
                    d[1] + PAN_DISTANCE * a.sin(),
                    TABLE_TOP_Z,
                ],
                yaw(a),
            );
            add_pan(world, k, &frame);
        }
        // The broom behind the pile, its head towards it, a little turned.
        let heading = rng.uniform(-0.15, 0.15);
        let back = rng.uniform(0.1, 0.115);
        let head = [
            d[0] - back * heading.cos(),
            d[1] - back * heading.sin() + rng.uniform(-0.02, 0.02),
        ];
        let wood = Material::solid([0.6, 0.42, 0.25]);
        let at = yaw(heading).rotate(Vector3::from(HANDLE_FROM_HEAD));
        let handle = ObjectSpec {
            name: "broom".into(),
            shape: ObjectShape::Cuboid { half: HANDLE },
            material: wood,
            pose: pose(
                [
                    head[0] + at.x,
                    head[1] + at.y,
                    TABLE_TOP_Z + HANDLE[2] + 1e-4,
                ],
                yaw(heading),
            ),
            role: ObjectRole::Graspable,
        };
        // The head, and a short guard at each of its ends (forward, along +x) that keeps the
        // dirt in front of it.
        let h = HANDLE_FROM_HEAD.map(|v| -v);
        let bristles = Material::solid([0.2, 0.2, 0.22]);
        let mut head_part = vec![(
            "broom_head".to_string(),
            ObjectShape::Cuboid { half: HEAD },
            h,
            bristles.clone(),
        )];
        for side in [-1.0, 1.0] {
            head_part.push((
                format!("broom_guard{}", if side < 0.0 { 0 } else { 1 }),
                ObjectShape::Cuboid { half: GUARD },
                [
                    h[0] + HEAD[0] + GUARD[0],
                    h[1] + side * (HEAD[1] - GUARD[1]),
                    h[2],
                ],
                bristles.clone(),
            ));
        }
        let b = compound(world, handle, head_part);
        world.target = Some(b);
        // The dirt in a pile about 5 cm across.
        let spots = spawn_positions(
            rng,
            DIRT.0,
            (d[0] - 0.02, d[0] + 0.02),
            (d[1] - 0.02, d[1] + 0.02),
            2.0 * DIRT.1 + 0.003,
        );
        for (k, p) in spots.iter().enumerate() {
            let i = world.add(ObjectSpec {
                name: format!("dirt{k}"),
                shape: ObjectShape::Cuboid { half: [DIRT.1; 3] },
                material: Material::solid([0.3, 0.25, 0.2]),
                pose: pose(
                    [p[0], p[1], TABLE_TOP_Z + DIRT.1 + 1e-4],
                    yaw(rng.uniform(-0.8, 0.8)),
                ),
                role: ObjectRole::Graspable,
            });
            // Dirt is damped like a granular heap: pushed along by the broom (0.5 m/s, the
            // planner's speed), not kicked ahead of it.
            let body = &mut world.physics.bodies[world.objects[i].body];
            body.set_linear_damping(DIRT_DAMPING);
            body.set_angular_damping(DIRT_DAMPING);
        }
        world.settle(40)
    }

    fn success(&self, world: &World) -> bool {
        let Some(frame) = pan_frame(world, world.variation % PANS.len()) else {
            return false;
        };
        let inverse = frame.inverse();
        let wall = PANS[world.variation % PANS.len()].1;
        (0..DIRT.0).all(|k| {
            world.find(&format!("dirt{k}")).is_some_and(|i| {
                let p = inverse.transform_point(world.object_pose(i).translation);
                p.x.abs() < PAN_INSIDE[0] / 2.0 && p.y.abs() < PAN_INSIDE[1] && p.z < wall
            })
        })
    }

    fn expert(&self, world: &World) -> Vec<ExpertAction> {
        let (Some((heading, g)), Some(frame)) =
            (broom(world), pan_frame(world, world.variation % PANS.len()))
        else {
            return Vec::new();
        };
        let pile = (0..DIRT.0)
            .filter_map(|k| world.find(&format!("dirt{k}")))
            .map(|i| world.object_pose(i).translation)
            .sum::<Vector3<f64>>()
            / DIRT.0 as f64;
        let pan = frame.translation;
        let a = (pan.y - pile.y).atan2(pan.x - pile.x);
        let u = Vector3::new(a.cos(), a.sin(), 0.0);
        // The fingers across the handle, in whichever of the two grasps leaves the smaller
        // wrist turn once the broom faces the dustpan.
        let quarter = std::f64::consts::FRAC_PI_2;
        let grip = if a - heading > 0.0 {
            heading - quarter
        } else {
            heading + quarter
        };
        let sweep_yaw = grip + (a - heading);
        let reach = -HANDLE_FROM_HEAD[0];
        let z = TABLE_TOP_Z + SWEEP_GAP + HANDLE[2];
        // The guards' tips 5.5 cm behind the pile's centre (clear of it), then inside the
        // dustpan, 1.5 cm short of its back wall.
        let start = pile - u * (0.055 + HEAD[0] + 2.0 * GUARD[0]) - u * reach;
        let end = pan + u * (PAN_INSIDE[0] / 2.0 - 0.015 - 2.0 * GUARD[0] - HEAD[0]) - u * reach;
        // On the handle, the head turned to face the dustpan behind the pile (sliding on the
        // table), then the sweep.
        let keyframes = [
            ([g.x, g.y, g.z], top_down(grip), false),
            ([start.x, start.y, z], top_down(sweep_yaw), false),
            ([end.x, end.y, z], top_down(sweep_yaw), false),
        ];
        let rotations = wrist_friendly(world, &keyframes);
        vec![
            action(keyframes[0].0, rotations[0], false, false),
            action(keyframes[1].0, rotations[1], false, true),
            action(keyframes[2].0, rotations[2], false, true),
        ]
    }
}
