//! `meat_off_grill` (RLBench): two items (a "chicken" and a "steak": blocks of different colour
//! and shape) lie on a raised grill; take the named one off and put it on the serving area beside
//! the grill. Success when it rests on the table inside the serving area.

use tvve_geom::{Quaternion, SeededRng};

use super::angles::face_yaw;
use super::{ExpertAction, Task, action, check_variation, pose, top_down};
use crate::object::{ObjectRole, ObjectShape, ObjectSpec};
use crate::raster::{Material, Texture};
use crate::world::TABLE_TOP_Z;
use crate::{SimError, World};

/// Items by variation: name, half sides, colour.
const ITEMS: [(&str, [f64; 3], [f32; 3]); 2] = [
    ("chicken", [0.025, 0.02, 0.018], [0.85, 0.7, 0.45]),
    ("steak", [0.03, 0.022, 0.012], [0.55, 0.12, 0.1]),
];
/// Height of the grill's top above the table.
const GRILL_TOP: f64 = 0.08;
/// Half sides of the serving area marker.
const AREA: [f64; 3] = [0.07, 0.07, 0.001];

/// The task.
pub struct MeatOffGrill;

impl Task for MeatOffGrill {
    fn name(&self) -> &'static str {
        "meat_off_grill"
    }

    fn variations(&self) -> usize {
        ITEMS.len()
    }

    fn instructions(&self, variation: usize) -> Vec<String> {
        let m = ITEMS[variation % ITEMS.len()].0;
        vec![
            format!("take the {m} off the grill"),
            format!("pick the {m} up from the grill and put it down on the side"),
            format!("remove the {m} from the grill"),
        ]
    }

    fn init(
        &self,
        world: &mut World,
        rng: &mut SeededRng,
        variation: usize,
    ) -> Result<(), SimError> {
        check_variation(self, variation)?;
        let (x, y) = (rng.uniform(0.1, 0.3), rng.uniform(-0.2, 0.05));
        world.add(ObjectSpec {
            name: "grill".into(),
            shape: ObjectShape::Cuboid {
                half: [0.09, 0.12, GRILL_TOP / 2.0],
            },
            material: Material {
                base: [0.15, 0.15, 0.15],
                alt: [0.3, 0.3, 0.3],
                texture: Texture::Stripes {
                    width: 0.015,
                    axis: 0,
                },
            },
            pose: pose([x, y, TABLE_TOP_Z + GRILL_TOP / 2.0], Quaternion::IDENTITY),
            role: ObjectRole::Fixed,
        });
        world.add(ObjectSpec {
            name: "serving_area".into(),
            shape: ObjectShape::Cuboid { half: AREA },
            material: Material::solid([0.9, 0.9, 0.85]),
            pose: pose(
                [
                    x + rng.uniform(-0.05, 0.05),
                    y + 0.25,
                    TABLE_TOP_Z + AREA[2],
                ],
                Quaternion::IDENTITY,
            ),
            role: ObjectRole::Marker,
        });
        for (k, (name, half, colour)) in ITEMS.iter().enumerate() {
            let iy = y + if k == 0 { -0.05 } else { 0.05 };
            let yaw = rng.uniform(-0.5, 0.5);
            let index = world.add(ObjectSpec {
                name: (*name).into(),
                shape: ObjectShape::Cuboid { half: *half },
                material: Material::solid(*colour),
                pose: pose(
                    [
                        x + rng.uniform(-0.03, 0.03),
                        iy,
                        TABLE_TOP_Z + GRILL_TOP + half[2] + 1e-4,
                    ],
                    Quaternion::from_axis_angle(nalgebra::Vector3::z(), yaw),
                ),
                role: ObjectRole::Graspable,
            });
            if k == variation {
                world.target = Some(index);
            }
        }
        world.settle(40)
    }

    fn success(&self, world: &World) -> bool {
        let (Some(i), Some(a)) = (world.target, world.find("serving_area")) else {
            return false;
        };
        let (p, c) = (
            world.object_pose(i).translation,
            world.object_pose(a).translation,
        );
        let half = ITEMS[world.variation % ITEMS.len()].1;
        world.arm.held.is_none()
            && (p.x - c.x).abs() < AREA[0]
            && (p.y - c.y).abs() < AREA[1]
            && (p.z - (TABLE_TOP_Z + half[2])).abs() < 0.01
    }

    fn expert(&self, world: &World) -> Vec<ExpertAction> {
        let (Some(i), Some(a)) = (world.target, world.find("serving_area")) else {
            return Vec::new();
        };
        let item = world.object_pose(i);
        let (p, c) = (item.translation, world.object_pose(a).translation);
        let grip = top_down(face_yaw(&item.rotation));
        let half = ITEMS[world.variation % ITEMS.len()].1;
        let over = TABLE_TOP_Z + GRILL_TOP + 0.12;
        vec![
            action([p.x, p.y, p.z + 0.1], grip, true, false),
            action([p.x, p.y, p.z], grip, false, true),
            action([p.x, p.y, over], grip, false, false),
            action([c.x, c.y, over], grip, false, false),
            action([c.x, c.y, TABLE_TOP_Z + half[2] + 0.01], grip, true, false),
            action([c.x, c.y, over], grip, true, false),
        ]
    }
}
