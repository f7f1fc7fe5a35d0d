//! `take_plug_out` (after RLBench's `take_usb_out_of_computer`): a plug sits in one of three
//! sockets of a fixed power strip, on a rail; pull the plug of the named socket out. Success when
//! it has come out by [`OUT_ENOUGH`]. The expert grasps the plug from above and pulls it along
//! the socket's axis (towards the robot).

use tvve_geom::{Quaternion, SeededRng};

use super::{ExpertAction, Task, action, check_variation, pose, top_down};
use crate::object::{ObjectRole, ObjectShape, ObjectSpec};
use crate::raster::Material;
use crate::world::TABLE_TOP_Z;
use crate::{SimError, World};

/// Socket names by variation.
const SOCKETS: [&str; 3] = ["left", "middle", "right"];
/// Half sides of a plug.
const PLUG: [f64; 3] = [0.03, 0.012, 0.012];
/// How far a plug can be pulled, and how far counts as out.
const TRAVEL: f64 = 0.12;
/// Pull that counts as out.
pub const OUT_ENOUGH: f64 = 0.06;

/// The task.
pub struct TakePlugOut;

impl Task for TakePlugOut {
    fn name(&self) -> &'static str {
        "take_plug_out"
    }

    fn variations(&self) -> usize {
        SOCKETS.len()
    }

    fn instructions(&self, variation: usize) -> Vec<String> {
        let s = SOCKETS[variation % SOCKETS.len()];
        vec![
            format!("take the {s} plug out of the socket"),
            format!("unplug the {s} plug"),
            format!("pull the {s} plug out"),
        ]
    }

    fn init(
        &self,
        world: &mut World,
        rng: &mut SeededRng,
        variation: usize,
    ) -> Result<(), SimError> {
        check_variation(self, variation)?;
        let (x, y) = (rng.uniform(0.15, 0.35), rng.uniform(-0.2, 0.2));
        // The strip: a box whose -x face holds the sockets; plugs stick out of it towards -x.
        world.add(ObjectSpec {
            name: "power_strip".into(),
            shape: ObjectShape::Cuboid {
                half: [0.04, 0.14, 0.025],
            },
            material: Material::solid([0.92, 0.92, 0.9]),
            pose: pose([x, y, TABLE_TOP_Z + 0.025], Quaternion::IDENTITY),
            role: ObjectRole::Fixed,
        });
        for (k, name) in SOCKETS.iter().enumerate() {
            let sy = y + 0.09 * (1.0 - k as f64);
            let index = world.add(ObjectSpec {
                name: format!("plug_{name}"),
                shape: ObjectShape::Cuboid { half: PLUG },
                material: Material::solid([0.15, 0.15, 0.17]),
                pose: pose(
                    [x - 0.04 - PLUG[0] + 0.005, sy, TABLE_TOP_Z + 0.025],
                    Quaternion::IDENTITY,
                ),
                role: ObjectRole::Sliding {
                    axis: [-1.0, 0.0, 0.0],
                    travel: TRAVEL,
                    handle: [-PLUG[0] * 0.4, 0.0, 0.0],
                },
            });
            if k == variation {
                world.target = Some(index);
            }
        }
        Ok(())
    }

    fn success(&self, world: &World) -> bool {
        world.target.is_some_and(|i| world.opening(i) >= OUT_ENOUGH)
    }

    fn expert(&self, world: &World) -> Vec<ExpertAction> {
        let Some(i) = world.target else {
            return Vec::new();
        };
        let ObjectRole::Sliding { handle, .. } = world.objects[i].spec.role else {
            return Vec::new();
        };
        let h = world.object_pose(i).transform_point(handle.into());
        // Fingers across the plug (along world y): yaw 90 degrees.
        let grip = top_down(std::f64::consts::FRAC_PI_2);
        vec![
            action([h.x, h.y, h.z + 0.1], grip, true, false),
            action([h.x, h.y, h.z], grip, false, true),
            action([h.x - 0.09, h.y, h.z], grip, false, true),
            action([h.x - 0.09, h.y, h.z + 0.1], grip, true, true),
        ]
    }
}
