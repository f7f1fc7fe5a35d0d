//! `toilet_seat_down` (RLBench): put the toilet seat down. Ours is a box toilet (a bowl block and
//! a cistern behind it) with a flat seat standing upright on a hinge at the bowl's back edge; the
//! hinge is a revolute joint about the world y axis, and the seat lies flat on the bowl after a
//! quarter turn. RLBench has one variation; ours has two, the seat's colour (white or beige),
//! named in the instructions. The expert grasps the seat's top edge from above, carries it down
//! along the hinge arc in three steps (turning the gripper with it), releases it flat and
//! retreats towards the robot. Success when the seat has turned at least [`DOWN_ENOUGH`].

use nalgebra::Vector3;
use tvve_geom::{Quaternion, SeededRng};

use super::wrist::wrist_friendly;
use super::{ExpertAction, Task, action, check_variation, pose, top_down};
use crate::object::{ObjectRole, ObjectShape, ObjectSpec};
use crate::raster::Material;
use crate::world::TABLE_TOP_Z;
use crate::{SimError, World};

/// Seat colours by variation.
pub const SEATS: [(&str, [f32; 3]); 2] =
    [("white", [0.95, 0.95, 0.93]), ("beige", [0.86, 0.76, 0.58])];
/// Half sides of the seat (its length runs along its x, its thickness along its z).
pub const SEAT_HALF: [f64; 3] = [0.1, 0.08, 0.008];
/// Half sides of the bowl block.
const BOWL_HALF: [f64; 3] = [0.11, 0.09, 0.06];
/// Half sides of the cistern behind the seat.
const TANK_HALF: [f64; 3] = [0.04, 0.1, 0.1];
/// The quarter turn the hinge allows: from upright to flat on the bowl.
const TRAVEL: f64 = std::f64::consts::FRAC_PI_2;
/// Turn that counts as down: 80 of the 90 degrees.
pub const DOWN_ENOUGH: f64 = 80.0 * std::f64::consts::PI / 180.0;
/// Hinge axis (world): counter-clockwise about -y turns an upright seat towards the robot (-x).
const AXIS: [f64; 3] = [0.0, -1.0, 0.0];
/// Height of the expert's pre-grasp above the grasp point.
const APPROACH: f64 = 0.08;

/// The task.
pub struct ToiletSeatDown;

/// A turn by `a` about the hinge axis.
fn hinge_turn(a: f64) -> Quaternion {
    Quaternion::from_axis_angle(Vector3::from(AXIS), a)
}

impl Task for ToiletSeatDown {
    fn name(&self) -> &'static str {
        "toilet_seat_down"
    }

    fn variations(&self) -> usize {
        SEATS.len()
    }

    fn instructions(&self, variation: usize) -> Vec<String> {
        let c = SEATS[variation % SEATS.len()].0;
        vec![
            format!("put the {c} toilet seat down"),
            format!("lower the {c} seat of the toilet"),
            format!("close the {c} toilet lid"),
            format!("grasp the {c} toilet seat and put it down"),
        ]
    }

    fn init(
        &self,
        world: &mut World,
        rng: &mut SeededRng,
        variation: usize,
    ) -> Result<(), SimError> {
        check_variation(self, variation)?;
        let (x, y) = (rng.uniform(0.2, 0.32), rng.uniform(-0.2, 0.2));
        let ceramic = Material::solid([0.8, 0.82, 0.85]);
        world.add(ObjectSpec {
            name: "toilet".into(),
            shape: ObjectShape::Cuboid { half: BOWL_HALF },
            material: ceramic.clone(),
            pose: pose([x, y, TABLE_TOP_Z + BOWL_HALF[2]], Quaternion::IDENTITY),
            role: ObjectRole::Fixed,
        });
        // The hinge runs along the bowl's back edge, one seat thickness above its top, so that
        // the turned seat lies on the bowl; the cistern stands just behind the upright seat.
        let hinge_x = x + BOWL_HALF[0] - 0.02;
        let pivot = [hinge_x, y, TABLE_TOP_Z + 2.0 * BOWL_HALF[2] + SEAT_HALF[2]];
        world.add(ObjectSpec {
            name: "toilet_tank".into(),
            shape: ObjectShape::Cuboid { half: TANK_HALF },
            material: ceramic,
            pose: pose(
                [
                    hinge_x + SEAT_HALF[2] + 0.012 + TANK_HALF[0],
                    y,
                    TABLE_TOP_Z + TANK_HALF[2],
                ],
                Quaternion::IDENTITY,
            ),
            role: ObjectRole::Fixed,
        });
        // Upright: the seat's x (its length) points up and its z (its face) towards the robot.
        let index = world.add(ObjectSpec {
            name: "toilet_seat".into(),
            shape: ObjectShape::Cuboid { half: SEAT_HALF },
            material: Material::solid(SEATS[variation].1),
            pose: pose(
                [pivot[0], pivot[1], pivot[2] + SEAT_HALF[0]],
                hinge_turn(TRAVEL),
            ),
            role: ObjectRole::Revolute {
                axis: AXIS,
                pivot,
                travel: TRAVEL,
                grip: [SEAT_HALF[0] - 0.02, 0.0, 0.0],
            },
        });
        world.target = Some(index);
        Ok(())
    }

    fn success(&self, world: &World) -> bool {
        world.target.is_some_and(|i| world.angle(i) >= DOWN_ENOUGH)
    }

    fn expert(&self, world: &World) -> Vec<ExpertAction> {
        let Some(i) = world.target else {
            return Vec::new();
        };
        let ObjectRole::Revolute { pivot, grip, .. } = world.objects[i].spec.role else {
            return Vec::new();
        };
        let g = world.object_pose(i).transform_point(grip.into());
        let p = Vector3::from(pivot);
        // The grasp point at hinge angle `a` (0: as now), with the gripper turned with the seat;
        // fingers across the seat's thickness (the finger axis along world x when upright).
        let at = |a: f64| p + hinge_turn(a).rotate(g - p);
        let grip_at = |yaw: f64, a: f64| hinge_turn(a) * top_down(yaw);
        let keyframes = |yaw: f64| {
            let mut poses = vec![
                (
                    at(0.0) + Vector3::new(0.0, 0.0, APPROACH),
                    grip_at(yaw, 0.0),
                ),
                (at(0.0), grip_at(yaw, 0.0)),
            ];
            for step in 1..=3 {
                let a = TRAVEL * step as f64 / 3.0;
                poses.push((at(a), grip_at(yaw, a)));
            }
            // Back out towards the robot (the tool points along +x there), off the seat's edge.
            poses.push((
                at(TRAVEL) + Vector3::new(-0.08, 0.0, 0.06),
                grip_at(yaw, TRAVEL),
            ));
            poses
        };
        // Of the two rolls, the one that keeps the wrist inside its range at every keyframe.
        // Open before the grasp; close on the seat; open once it lies flat (step 4).
        let open = |k: usize| k == 0 || k >= 4;
        let poses: Vec<([f64; 3], Quaternion, bool)> = keyframes(0.0)
            .into_iter()
            .map(|(t, r)| (t.into(), r, false))
            .collect();
        let rotations = wrist_friendly(world, &poses);
        poses
            .into_iter()
            .zip(rotations)
            .enumerate()
            .map(|(k, ((t, _, _), r))| action(t, r, open(k), k > 0))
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
                Box::new(ToiletSeatDown),
                0,
                SEATS.len(),
                EnvOptions::blind()
            )
            .is_err()
        );
        for (v, (colour, _)) in SEATS.iter().enumerate() {
            let instructions = ToiletSeatDown.instructions(v);
            assert!(instructions.len() >= 3 && instructions.iter().all(|s| s.contains(colour)));
        }
    }

    #[test]
    fn a_seat_let_go_part_way_down_does_not_count() {
        for seed in 0..4 {
            let mut env = Env::new(
                Box::new(ToiletSeatDown),
                seed,
                seed as usize % 2,
                EnvOptions::blind(),
            )
            .unwrap();
            let mut actions = env.task().expert(&env.world);
            // Two of the three steps along the arc (60 degrees), then open there.
            actions.truncate(4);
            actions[3][7] = 1.0;
            for a in &actions {
                assert!(!env.step(a).unwrap(), "seed {seed}: solved early");
            }
            let turned = env.world.angle(env.world.target.unwrap());
            assert!(
                (turned - 2.0 * TRAVEL / 3.0).abs() < 0.05,
                "seed {seed}: {turned}"
            );
        }
    }
}
