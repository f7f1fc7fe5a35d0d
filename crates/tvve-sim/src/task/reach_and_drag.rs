//! `reach_and_drag` (RLBench): a stick, a cube and a target square of the named colour lie on the
//! table; grasp the stick by one end and use its other end to drag the cube onto the target. As
//! RLBench's, there is one target (the variation is its colour) and success is the cube's centre
//! over the target square. Ours: the stick is a dark handle box with a long shaft box, one rigid
//! body (the grasp closes on the handle), the cube lies farther from the robot than the target, and
//! the held shaft pushes the cube through rapier's contacts as the tool moves (with the world's
//! smooth kinematics, see `World::smooth_kinematics`). The expert: above the handle, down and
//! grasp, lift, over the far side of the cube with the shaft across the drag direction, down to
//! just above the table, and drag it in one straight move.

use nalgebra::Vector2;
use tvve_geom::{Quaternion, SeededRng};

use super::angles::fold;
use super::{COLOURS, ExpertAction, Task, action, check_variation, pose, top_down};
use crate::object::{ObjectRole, ObjectShape, ObjectSpec};
use crate::raster::Material;
use crate::world::TABLE_TOP_Z;
use crate::{SimError, World};

/// Half side of the cube.
pub const CUBE_HALF: f64 = 0.025;
/// Half sides of the flat target square.
pub const TARGET_HALF: [f64; 3] = [0.05, 0.05, 0.001];
/// Half sides of the stick's handle (its length along its x).
const HANDLE: [f64; 3] = [0.025, 0.01, 0.01];
/// Half sides of the stick's shaft (continuing the handle along x).
const SHAFT: [f64; 3] = [0.125, 0.01, 0.01];
/// Distance from the handle's centre to the shaft's point that meets the cube.
const REACH: f64 = 0.17;
/// Distance of the shaft's centre line behind the cube's centre when it comes down: the cube's
/// half diagonal, the shaft's half width and 1.5 cm to spare.
const BEHIND: f64 = 0.06;
/// Height of the shaft's bottom above the table while dragging.
const DRAG_GAP: f64 = 0.004;
/// How far short of the target's centre the drag stops (the cube slides on a little).
const SLIDE_ON: f64 = 0.02;

/// The task.
pub struct ReachAndDrag;

impl Task for ReachAndDrag {
    fn name(&self) -> &'static str {
        "reach_and_drag"
    }

    fn variations(&self) -> usize {
        COLOURS.len()
    }

    fn instructions(&self, variation: usize) -> Vec<String> {
        let c = COLOURS[variation % COLOURS.len()].0;
        vec![
            format!("use the stick to drag the cube onto the {c} target"),
            format!("pick up the stick and use it to push or pull the cube onto the {c} target"),
            format!("drag the block towards the {c} square on the table top"),
            format!(
                "grasping the stick by one end, pick it up and use its other end to move the \
                 block onto the {c} target"
            ),
        ]
    }

    fn init(
        &self,
        world: &mut World,
        rng: &mut SeededRng,
        variation: usize,
    ) -> Result<(), SimError> {
        check_variation(self, variation)?;
        let cube = [rng.uniform(0.25, 0.38), rng.uniform(-0.2, 0.2)];
        let target = [
            cube[0] - rng.uniform(0.17, 0.25),
            cube[1] + rng.uniform(-0.08, 0.08),
        ];
        world.target = Some(world.add(ObjectSpec {
            name: "target".into(),
            shape: ObjectShape::Cuboid { half: TARGET_HALF },
            material: Material::solid(COLOURS[variation].1),
            pose: pose(
                [target[0], target[1], TABLE_TOP_Z + TARGET_HALF[2]],
                Quaternion::IDENTITY,
            ),
            role: ObjectRole::Marker,
        }));
        world.add(ObjectSpec {
            name: "cube".into(),
            shape: ObjectShape::Cuboid {
                half: [CUBE_HALF; 3],
            },
            material: Material::solid([0.85, 0.85, 0.85]),
            pose: pose(
                [cube[0], cube[1], TABLE_TOP_Z + CUBE_HALF + 1e-4],
                Quaternion::from_axis_angle(nalgebra::Vector3::z(), rng.uniform(-0.6, 0.6)),
            ),
            role: ObjectRole::Graspable,
        });
        // The stick lies along x on the other side of the table's middle from the cube, its
        // handle towards or away from the robot.
        let side = if cube[1] > 0.0 { -1.0 } else { 1.0 };
        let (sx, sy) = (
            rng.uniform(0.1, 0.25),
            cube[1] + side * rng.uniform(0.3, 0.36),
        );
        let yaw = if rng.below(2) == 0 {
            0.0
        } else {
            std::f64::consts::PI
        } + rng.uniform(-0.3, 0.3);
        let rotation = Quaternion::from_axis_angle(nalgebra::Vector3::z(), yaw);
        let z = TABLE_TOP_Z + HANDLE[2] + 1e-4;
        let handle = world.add(ObjectSpec {
            name: "stick".into(),
            shape: ObjectShape::Cuboid { half: HANDLE },
            material: Material::solid([0.25, 0.17, 0.1]),
            pose: pose([sx, sy, z], rotation),
            role: ObjectRole::Graspable,
        });
        world.add_part(
            handle,
            ObjectSpec {
                name: "stick_shaft".into(),
                shape: ObjectShape::Cuboid { half: SHAFT },
                material: Material::solid([0.62, 0.45, 0.28]),
                pose: pose(
                    [HANDLE[0] + SHAFT[0] + 0.001, 0.0, 0.0],
                    Quaternion::IDENTITY,
                ),
                role: ObjectRole::Graspable,
            },
        );

        world.settle(40)
    }

    fn success(&self, world: &World) -> bool {
        let (Some(t), Some(c)) = (world.target, world.find("cube")) else {
            return false;
        };
        let (p, t) = (
            world.object_pose(c).translation,
            world.object_pose(t).translation,
        );
        (p.x - t.x).abs() < TARGET_HALF[0]
            && (p.y - t.y).abs() < TARGET_HALF[1]
            && p.z < TABLE_TOP_Z + CUBE_HALF + 0.01
    }

    fn expert(&self, world: &World) -> Vec<ExpertAction> {
        let (Some(t), Some(c), Some(h)) = (world.target, world.find("cube"), world.find("stick"))
        else {
            return Vec::new();
        };
        let (cube, target) = (
            world.object_pose(c).translation.xy(),
            world.object_pose(t).translation.xy(),
        );
        let stick = world.object_pose(h);
        let grip = stick.translation;
        let drag = (target - cube).normalize();
        // The shaft comes down across the drag direction, reaching from the hand towards the
        // table's middle side of the cube (`s`: from the handle along the shaft).
        let perp = Vector2::new(-drag.y, drag.x);
        let s = if (cube - perp * REACH).y.abs() < (cube + perp * REACH).y.abs() {
            perp
        } else {
            -perp
        };
        // At yaw a the direction across the fingers, in the jaws' plane, is (sin a, -cos a);
        // the shaft lies along it in the hand. Take the
        // grasp (one of two yaws across the handle) that keeps both yaws nearest zero.
        let u = stick.rotation.rotate(nalgebra::Vector3::x());
        let phi = u.y.atan2(u.x);
        let (g, yaw) = [1.0, -1.0]
            .map(|a: f64| {
                let g = fold(phi + a * std::f64::consts::FRAC_PI_2, std::f64::consts::TAU);
                (g, (a * s.x).atan2(-a * s.y))
            })
            .into_iter()
            .min_by(|p, q| (p.0.abs() + p.1.abs()).total_cmp(&(q.0.abs() + q.1.abs())))
            .expect("two options");
        let line = cube - drag * BEHIND;
        let start = line - s * REACH;
        let travel = (target - cube).norm() + BEHIND - (CUBE_HALF + SHAFT[1]) - SLIDE_ON;
        let end = start + drag * travel;
        let low = TABLE_TOP_Z + HANDLE[2] + DRAG_GAP;
        let high = low + 0.1;
        let (grasp, dragging) = (top_down(g), top_down(yaw));
        vec![
            action([grip.x, grip.y, grip.z + 0.1], grasp, true, false),
            action([grip.x, grip.y, grip.z], grasp, false, true),
            // Carried with collision checks (the whole stick) up, over and down beside the cube;
            // the drag pushes the cube, so it goes unchecked.
            action([grip.x, grip.y, high], grasp, false, false),
            action([start.x, start.y, high], dragging, false, false),
            action([start.x, start.y, low], dragging, false, false),
            action([end.x, end.y, low], dragging, false, true),
        ]
    }
}
