//! `place_wine_at_rack_location` (RLBench): put the bottle upright into the named slot (left,
//! middle or right) of a rack whose slots are separated by fixed dividers. Success when the
//! bottle stands (not held) inside that slot.

use tvve_geom::{Quaternion, SeededRng};

use super::{ExpertAction, Task, action, check_variation, pose, top_down};
use crate::object::{ObjectRole, ObjectShape, ObjectSpec};
use crate::raster::Material;
use crate::world::TABLE_TOP_Z;
use crate::{SimError, World};

/// Slot names by variation.
const SLOTS: [&str; 3] = ["left", "middle", "right"];
/// Half sides of the bottle.
const BOTTLE: [f64; 3] = [0.02, 0.02, 0.06];
/// Distance between slot centres (along y).
const PITCH: f64 = 0.1;
/// Height of the dividers.
const DIVIDER_H: f64 = 0.09;
/// The expert grasps the bottle this far above its centre: the hand's body (4.5 cm behind the
/// tool centre) then stays above the bottle's top, which it would otherwise push once released.
const GRASP_ABOVE: f64 = 0.02;

/// The task.
pub struct PlaceWineAtRackLocation;

/// The centre of slot `k` of a rack centred at (x, y).
fn slot_centre(x: f64, y: f64, k: usize) -> [f64; 2] {
    [x, y + PITCH * (1.0 - k as f64)]
}

impl Task for PlaceWineAtRackLocation {
    fn name(&self) -> &'static str {
        "place_wine_at_rack_location"
    }

    fn variations(&self) -> usize {
        SLOTS.len()
    }

    fn instructions(&self, variation: usize) -> Vec<String> {
        let s = SLOTS[variation % SLOTS.len()];
        vec![
            format!("put the wine bottle in the {s} slot of the rack"),
            format!("stack the wine bottle at the {s} of the shelf"),
            format!("place the bottle in the {s} rack location"),
        ]
    }

    fn init(
        &self,
        world: &mut World,
        rng: &mut SeededRng,
        _variation: usize,
    ) -> Result<(), SimError> {
        check_variation(self, world.variation)?;
        let (x, y) = (rng.uniform(0.25, 0.35), rng.uniform(-0.1, 0.1));
        let wood = Material::solid([0.55, 0.38, 0.25]);
        for k in 0..=SLOTS.len() {
            let dy = y + PITCH * (1.5 - k as f64);
            world.add(ObjectSpec {
                name: format!("divider{k}"),
                shape: ObjectShape::Cuboid {
                    half: [0.06, 0.005, DIVIDER_H / 2.0],
                },
                material: wood.clone(),
                pose: pose([x, dy, TABLE_TOP_Z + DIVIDER_H / 2.0], Quaternion::IDENTITY),
                role: ObjectRole::Fixed,
            });
        }
        world.add(ObjectSpec {
            name: "rack".into(),
            shape: ObjectShape::Cuboid {
                half: [0.06, 0.16, 0.002],
            },
            material: wood,
            pose: pose([x, y, TABLE_TOP_Z + 0.002], Quaternion::IDENTITY),
            role: ObjectRole::Marker,
        });
        let bottle = world.add(ObjectSpec {
            name: "bottle".into(),
            shape: ObjectShape::Cuboid { half: BOTTLE },
            material: Material::solid([0.1, 0.35, 0.15]),
            pose: pose(
                [
                    rng.uniform(-0.05, 0.1),
                    y + rng.uniform(-0.25, 0.25),
                    TABLE_TOP_Z + BOTTLE[2] + 1e-4,
                ],
                Quaternion::IDENTITY,
            ),
            role: ObjectRole::Graspable,
        });
        world.target = Some(bottle);
        world.settle(40)
    }

    fn success(&self, world: &World) -> bool {
        let (Some(b), Some(r)) = (world.target, world.find("rack")) else {
            return false;
        };
        let (p, c) = (world.object_pose(b), world.object_pose(r).translation);
        let s = slot_centre(c.x, c.y, world.variation % SLOTS.len());
        let upright = p.rotation.to_matrix()[(2, 2)] > 0.97;
        world.arm.held.is_none()
            && upright
            && (p.translation.x - s[0]).abs() < 0.04
            && (p.translation.y - s[1]).abs() < 0.03
            && p.translation.z < TABLE_TOP_Z + BOTTLE[2] + 0.01
    }

    fn expert(&self, world: &World) -> Vec<ExpertAction> {
        let (Some(b), Some(r)) = (world.target, world.find("rack")) else {
            return Vec::new();
        };
        let (p, c) = (
            world.object_pose(b).translation,
            world.object_pose(r).translation,
        );
        let s = slot_centre(c.x, c.y, world.variation % SLOTS.len());
        // Fingers along x (yaw 0) close across the bottle; the slot's dividers run along x too.
        // The grasp is above the bottle's middle, so that the hand's body clears its top.
        let grip = top_down(0.0);
        let over = TABLE_TOP_Z + 2.0 * BOTTLE[2] + DIVIDER_H + 0.03 + GRASP_ABOVE;
        vec![
            action([p.x, p.y, p.z + GRASP_ABOVE + 0.1], grip, true, false),
            action([p.x, p.y, p.z + GRASP_ABOVE], grip, false, true),
            action([p.x, p.y, over], grip, false, false),
            action([s[0], s[1], over], grip, false, false),
            action(
                [s[0], s[1], TABLE_TOP_Z + BOTTLE[2] + 0.006 + GRASP_ABOVE],
                grip,
                true,
                true,
            ),
            action([s[0], s[1], over], grip, true, true),
        ]
    }
}
