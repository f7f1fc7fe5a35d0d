//! `reach_target` (RLBench): touch the sphere of the named colour among two distractor spheres.
//! The spheres are markers (nothing collides with them); success when the tool centre is within
//! the target's radius.

use tvve_geom::SeededRng;

use super::{
    COLOURS, ExpertAction, Task, action, check_variation, distinct_colours, spawn_positions,
    top_down,
};
use crate::object::{ObjectRole, ObjectShape, ObjectSpec};
use crate::raster::{Material, Texture};
use crate::world::TABLE_TOP_Z;
use crate::{SimError, World};

/// Radius of the spheres.
const RADIUS: f64 = 0.05;

/// The task.
pub struct ReachTarget;

impl Task for ReachTarget {
    fn name(&self) -> &'static str {
        "reach_target"
    }

    fn variations(&self) -> usize {
        COLOURS.len()
    }

    fn instructions(&self, variation: usize) -> Vec<String> {
        let c = COLOURS[variation % COLOURS.len()].0;
        vec![
            format!("reach the {c} target"),
            format!("touch the {c} ball with the panda gripper"),
            format!("reach the {c} sphere"),
        ]
    }

    fn init(
        &self,
        world: &mut World,
        rng: &mut SeededRng,
        variation: usize,
    ) -> Result<(), SimError> {
        check_variation(self, variation)?;
        let spots = spawn_positions(rng, 3, (0.0, 0.4), (-0.3, 0.3), 0.15);
        let colours = distinct_colours(rng, variation, spots.len());
        for (k, (p, &colour)) in spots.iter().zip(&colours).enumerate() {
            let z = TABLE_TOP_Z + rng.uniform(0.1, 0.4);
            world.add(ObjectSpec {
                name: if k == 0 {
                    "target".into()
                } else {
                    format!("distractor{k}")
                },
                shape: ObjectShape::Sphere { radius: RADIUS },
                material: Material {
                    base: COLOURS[colour].1,
                    alt: COLOURS[colour].1,
                    texture: Texture::Solid,
                },
                pose: super::pose([p[0], p[1], z], tvve_geom::Quaternion::IDENTITY),
                role: ObjectRole::Marker,
            });
        }
        Ok(())
    }

    fn success(&self, world: &World) -> bool {
        let Some(t) = world.find("target") else {
            return false;
        };
        (world.tcp().translation - world.object_pose(t).translation).norm() < RADIUS
    }

    fn expert(&self, world: &World) -> Vec<ExpertAction> {
        let Some(t) = world.find("target") else {
            return Vec::new();
        };
        let p = world.object_pose(t).translation;
        vec![action([p.x, p.y, p.z], top_down(0.0), true, true)]
    }
}
