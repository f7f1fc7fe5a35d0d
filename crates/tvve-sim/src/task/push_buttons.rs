//! `push_buttons` (RLBench): three coloured buttons on the table; press the named ones in the
//! named order (one to three of them, depending on the variation). The gripper stays closed;
//! success when the world's press log starts with the named sequence.

use tvve_geom::{Quaternion, SeededRng};

use super::{
    COLOURS, ExpertAction, Task, action, check_variation, pose, spawn_positions, top_down,
};
use crate::object::{ObjectRole, ObjectShape, ObjectSpec};
use crate::raster::Material;
use crate::world::TABLE_TOP_Z;
use crate::{SimError, World};

/// Half sides of a button cap.
const CAP: [f64; 3] = [0.02, 0.02, 0.008];
/// Button colours (indices into [`COLOURS`]).
const BUTTON_COLOURS: [usize; 3] = [0, 1, 2];
/// The two orders variations draw from.
const ORDERS: [[usize; 3]; 2] = [[0, 1, 2], [2, 0, 1]];

/// The task.
pub struct PushButtons;

/// The colour indices to press, in order, for a variation: 1, 2 or 3 buttons.
fn sequence(variation: usize) -> Vec<usize> {
    let order = ORDERS[variation / 3 % ORDERS.len()];
    order[..variation % 3 + 1]
        .iter()
        .map(|&k| BUTTON_COLOURS[k])
        .collect()
}

impl Task for PushButtons {
    fn name(&self) -> &'static str {
        "push_buttons"
    }

    fn variations(&self) -> usize {
        3 * ORDERS.len()
    }

    fn instructions(&self, variation: usize) -> Vec<String> {
        let names: Vec<&str> = sequence(variation).iter().map(|&c| COLOURS[c].0).collect();
        let then = names
            .iter()
            .map(|n| format!("the {n} button"))
            .collect::<Vec<_>>()
            .join(", then ");
        vec![
            format!("push {then}"),
            format!("press {then}"),
            format!(
                "push down {}",
                names
                    .iter()
                    .map(|n| format!("the {n} button"))
                    .collect::<Vec<_>>()
                    .join(" and then ")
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
        let spots = spawn_positions(rng, BUTTON_COLOURS.len(), (0.0, 0.35), (-0.25, 0.25), 0.12);
        for (&c, p) in BUTTON_COLOURS.iter().zip(&spots) {
            world.add(ObjectSpec {
                name: format!("button_base_{}", COLOURS[c].0),
                shape: ObjectShape::Cuboid {
                    half: [0.035, 0.035, 0.01],
                },
                material: Material::solid([0.3, 0.3, 0.32]),
                pose: pose([p[0], p[1], TABLE_TOP_Z + 0.01], Quaternion::IDENTITY),
                role: ObjectRole::Fixed,
            });
            world.add(ObjectSpec {
                name: format!("button_{}", COLOURS[c].0),
                shape: ObjectShape::Cuboid { half: CAP },
                material: Material::solid(COLOURS[c].1),
                pose: pose(
                    [p[0], p[1], TABLE_TOP_Z + 0.02 + CAP[2]],
                    Quaternion::IDENTITY,
                ),
                role: ObjectRole::Button,
            });
        }
        Ok(())
    }

    fn success(&self, world: &World) -> bool {
        let wanted: Vec<Option<usize>> = sequence(world.variation)
            .iter()
            .map(|&c| world.find(&format!("button_{}", COLOURS[c].0)))
            .collect();
        world.pressed.len() >= wanted.len()
            && world
                .pressed
                .iter()
                .zip(&wanted)
                .all(|(p, w)| Some(*p) == *w)
    }

    fn expert(&self, world: &World) -> Vec<ExpertAction> {
        let grip = top_down(0.0);
        let mut actions = Vec::new();
        for &c in &sequence(world.variation) {
            let Some(i) = world.find(&format!("button_{}", COLOURS[c].0)) else {
                return Vec::new();
            };
            let b = world.object_pose(i).translation;
            let top = b.z + CAP[2];
            actions.push(action([b.x, b.y, top + 0.08], grip, false, false));
            actions.push(action([b.x, b.y, top + 0.002], grip, false, true));
            actions.push(action([b.x, b.y, top + 0.08], grip, false, true));
        }
        actions
    }
}
