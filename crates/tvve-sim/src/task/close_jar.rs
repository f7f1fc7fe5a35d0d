//! `close_jar` (RLBench): two jars, one of the named colour and one of another colour, and a lid
//! on the table; screw the lid onto the named jar. As RLBench's, success is the lid resting on
//! that jar's mouth with nothing grasped. Ours: a jar is a fixed box with a narrower neck box on
//! top (RLBench's are dynamic glass jars), the lid a flat graspable box, and the screwing is a
//! quarter turn of the wrist while the lid sits on the neck (there is no thread: the turn is for
//! the demo's look, success does not ask for it). The expert: above the lid, down and grasp, lift,
//! over the jar, down onto the neck turning a quarter turn and release.

use tvve_geom::{Quaternion, SeededRng};

use super::angles::face_yaw;
use super::{
    COLOURS, ExpertAction, Task, action, check_variation, distinct_colours, pose, spawn_positions,
    top_down,
};
use crate::object::{ObjectRole, ObjectShape, ObjectSpec};
use crate::raster::Material;
use crate::world::TABLE_TOP_Z;
use crate::{SimError, World};

/// Half sides of a jar's body.
const BODY: [f64; 3] = [0.035, 0.035, 0.045];
/// Half sides of a jar's neck (on top of the body).
const NECK: [f64; 3] = [0.026, 0.026, 0.006];
/// Half sides of the lid.
pub const LID: [f64; 3] = [0.03, 0.03, 0.01];
/// Height of a jar's mouth (the neck's top) above the table.
pub const MOUTH: f64 = 2.0 * (BODY[2] + NECK[2]);
/// How far (xy) the lid's centre may be from the jar's axis.
pub const XY_TOLERANCE: f64 = 0.015;
/// Least distance between the jars' and the lid's centres: the hand (0.1 m either side of the
/// fingers) clears a jar when it grasps the lid on the table.
const MIN_GAP: f64 = 0.19;
/// Height above the lid's resting height at which the expert releases it.
const PLACE_GAP: f64 = 0.003;

/// The task.
pub struct CloseJar;

/// The lid's centre height when it rests on a jar's mouth.
fn lid_on_jar_z() -> f64 {
    TABLE_TOP_Z + MOUTH + LID[2]
}

impl Task for CloseJar {
    fn name(&self) -> &'static str {
        "close_jar"
    }

    fn variations(&self) -> usize {
        COLOURS.len()
    }

    fn instructions(&self, variation: usize) -> Vec<String> {
        let c = COLOURS[variation % COLOURS.len()].0;
        vec![
            format!("close the {c} jar"),
            format!("screw on the {c} jar lid"),
            format!("grasping the lid, lift it from the table and use it to seal the {c} jar"),
            format!("pick up the lid from the table and put it on the {c} jar"),
        ]
    }

    fn init(
        &self,
        world: &mut World,
        rng: &mut SeededRng,
        variation: usize,
    ) -> Result<(), SimError> {
        check_variation(self, variation)?;
        // The named jar, the other jar, then the lid.
        let spots = spawn_positions(rng, 3, (0.0, 0.4), (-0.3, 0.3), MIN_GAP);
        if spots.len() < 3 {
            return Err(SimError::Task {
                task: self.name().into(),
                problem: format!("found {} of 3 spawn positions", spots.len()),
            });
        }
        let colours = distinct_colours(rng, variation, 2);
        for (k, p) in spots[..2].iter().enumerate() {
            let colour = COLOURS[colours[k]].1;
            let yaw = Quaternion::from_axis_angle(nalgebra::Vector3::z(), rng.uniform(-0.6, 0.6));
            let body = world.add(ObjectSpec {
                name: format!("jar{k}"),
                shape: ObjectShape::Cuboid { half: BODY },
                material: Material::solid(colour),
                pose: pose([p[0], p[1], TABLE_TOP_Z + BODY[2]], yaw),
                role: ObjectRole::Fixed,
            });
            world.add(ObjectSpec {
                name: format!("jar{k}_neck"),
                shape: ObjectShape::Cuboid { half: NECK },
                material: Material::solid(colour.map(|c| 0.75 * c)),
                pose: pose([p[0], p[1], TABLE_TOP_Z + MOUTH - NECK[2]], yaw),
                role: ObjectRole::Fixed,
            });
            if k == 0 {
                world.target = Some(body);
            }
        }
        let yaw = rng.uniform(-0.6, 0.6);
        world.add(ObjectSpec {
            name: "lid".into(),
            shape: ObjectShape::Cuboid { half: LID },
            material: Material::solid([0.75, 0.75, 0.78]),
            pose: pose(
                [spots[2][0], spots[2][1], TABLE_TOP_Z + LID[2] + 1e-4],
                Quaternion::from_axis_angle(nalgebra::Vector3::z(), yaw),
            ),
            role: ObjectRole::Graspable,
        });
        world.settle(40)
    }

    fn success(&self, world: &World) -> bool {
        let (Some(jar), Some(lid)) = (world.target, world.find("lid")) else {
            return false;
        };
        if world.arm.held.is_some() {
            return false;
        }
        let (l, j) = (world.object_pose(lid), world.object_pose(jar).translation);
        let upright = l.rotation.to_matrix()[(2, 2)] > 0.95;
        let p = l.translation;
        upright && (p.xy() - j.xy()).norm() < XY_TOLERANCE && (p.z - lid_on_jar_z()).abs() < 0.01
    }

    fn expert(&self, world: &World) -> Vec<ExpertAction> {
        let (Some(jar), Some(lid)) = (world.target, world.find("lid")) else {
            return Vec::new();
        };
        let l = world.object_pose(lid);
        let (p, j) = (l.translation, world.object_pose(jar).translation);
        let yaw = face_yaw(&l.rotation);
        let grip = top_down(yaw);
        // The lid keeps its pose in the hand, so the tool over the jar is the tool over the lid.
        let on = lid_on_jar_z() + PLACE_GAP;
        let over = TABLE_TOP_Z + MOUTH + 0.12;
        // Clockwise seen from above: a right-hand thread closes.
        let screwed = top_down(yaw - std::f64::consts::FRAC_PI_2);
        vec![
            action([p.x, p.y, p.z + 0.1], grip, true, false),
            action([p.x, p.y, p.z], grip, false, true),
            action([p.x, p.y, over], grip, false, false),
            action([j.x, j.y, over], grip, false, false),
            // Down onto the neck turning a quarter turn, then open (one action: RLBench moves
            // the arm, then the gripper).
            action([j.x, j.y, on], screwed, true, true),
        ]
    }
}
