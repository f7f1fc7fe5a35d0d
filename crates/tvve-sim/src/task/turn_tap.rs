//! `turn_tap` (RLBench): a tap with a left and a right handle on a revolute joint; the variation
//! names the handle. The expert grasps the handle's end from above and carries it a quarter turn
//! along its arc, turning the gripper with it. Success when that handle has turned at least
//! [`TURNED_ENOUGH`].

use tvve_geom::{Quaternion, SeededRng};

use super::{ExpertAction, Task, action, check_variation, pose, top_down};
use crate::object::{ObjectRole, ObjectShape, ObjectSpec};
use crate::raster::Material;
use crate::world::TABLE_TOP_Z;
use crate::{SimError, World};

/// Handle names by variation.
const HANDLES: [&str; 2] = ["left", "right"];
/// Half sides of a handle bar (its length runs along its x).
const BAR: [f64; 3] = [0.05, 0.012, 0.012];
/// Height of the handles' top above the table.
const HANDLE_Z: f64 = 0.12;
/// Full quarter turn allowed by the joint.
const TRAVEL: f64 = std::f64::consts::FRAC_PI_2;
/// Rotation that counts as turned.
pub const TURNED_ENOUGH: f64 = 1.0;

/// The task.
pub struct TurnTap;

impl Task for TurnTap {
    fn name(&self) -> &'static str {
        "turn_tap"
    }

    fn variations(&self) -> usize {
        HANDLES.len()
    }

    fn instructions(&self, variation: usize) -> Vec<String> {
        let h = HANDLES[variation % HANDLES.len()];
        vec![
            format!("turn the {h} tap"),
            format!("rotate the {h} tap handle"),
            format!("grasp the {h} handle and turn it"),
        ]
    }

    fn init(
        &self,
        world: &mut World,
        rng: &mut SeededRng,
        variation: usize,
    ) -> Result<(), SimError> {
        check_variation(self, variation)?;
        let (x, y) = (rng.uniform(0.1, 0.3), rng.uniform(-0.15, 0.15));
        let metal = Material::solid([0.7, 0.72, 0.75]);
        world.add(ObjectSpec {
            name: "tap_body".into(),
            shape: ObjectShape::Cuboid {
                half: [0.03, 0.16, HANDLE_Z / 2.0 - BAR[2]],
            },
            material: metal.clone(),
            pose: pose(
                [x, y, TABLE_TOP_Z + HANDLE_Z / 2.0 - BAR[2]],
                Quaternion::IDENTITY,
            ),
            role: ObjectRole::Fixed,
        });
        for (k, name) in HANDLES.iter().enumerate() {
            // The handles sit on the body's ends; each bar points towards the robot (-x) from
            // its pivot, and turns counter-clockwise about world z.
            let side = if k == 0 { 1.0 } else { -1.0 };
            let pivot = [x, y + side * 0.12, TABLE_TOP_Z + HANDLE_Z];
            let index = world.add(ObjectSpec {
                name: format!("handle_{name}"),
                shape: ObjectShape::Cuboid { half: BAR },
                material: Material::solid([0.75, 0.15, 0.15]),
                pose: pose(
                    [pivot[0] - BAR[0], pivot[1], pivot[2]],
                    Quaternion::IDENTITY,
                ),
                role: ObjectRole::Revolute {
                    axis: [0.0, 0.0, 1.0],
                    pivot,
                    travel: TRAVEL,
                    grip: [-BAR[0] + 0.015, 0.0, 0.0],
                },
            });
            if k == variation {
                world.target = Some(index);
            }
        }
        Ok(())
    }

    fn success(&self, world: &World) -> bool {
        world
            .target
            .is_some_and(|i| world.angle(i) >= TURNED_ENOUGH)
    }

    fn expert(&self, world: &World) -> Vec<ExpertAction> {
        let Some(i) = world.target else {
            return Vec::new();
        };
        let ObjectRole::Revolute { pivot, grip, .. } = world.objects[i].spec.role else {
            return Vec::new();
        };
        let g = world.object_pose(i).transform_point(grip.into());
        let (px, py) = (pivot[0], pivot[1]);
        let (r, a0) = (
            ((g.x - px).powi(2) + (g.y - py).powi(2)).sqrt(),
            (g.y - py).atan2(g.x - px),
        );
        // Fingers across the bar: the bar runs along the arc's radius, so the finger axis is
        // tangential; [`top_down`]'s yaw is the finger axis's, so yaw = a0 + pi/2 puts it tangential.
        let at = |a: f64, dz: f64| [px + r * a.cos(), py + r * a.sin(), g.z + dz];
        let mut actions = vec![
            action(
                at(a0, 0.08),
                top_down(a0 + std::f64::consts::FRAC_PI_2),
                true,
                false,
            ),
            action(
                at(a0, 0.0),
                top_down(a0 + std::f64::consts::FRAC_PI_2),
                false,
                true,
            ),
        ];
        for step in 1..=3 {
            let a = a0 + TRAVEL * step as f64 / 3.0;
            actions.push(action(
                at(a, 0.0),
                top_down(a + std::f64::consts::FRAC_PI_2),
                false,
                true,
            ));
        }
        actions.push(action(
            at(a0 + TRAVEL, 0.08),
            top_down(a0 + TRAVEL + std::f64::consts::FRAC_PI_2),
            true,
            true,
        ));
        actions
    }
}
