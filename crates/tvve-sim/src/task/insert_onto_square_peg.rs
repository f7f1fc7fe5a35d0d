//! `insert_onto_square_peg` (RLBench): a square ring lies on the table beside a base with three
//! square spokes, one of the named colour and two of other colours; put the ring onto the named
//! spoke. As RLBench's, success is the ring around that spoke, down on it, and the variation is the
//! colour (the named spoke's place on the base is seeded). Ours: the ring is four bars, one rigid
//! body around a square hole (any bar can be grasped), and the expert lets it go just above the
//! spoke's top, so it drops down the spoke rather than being slid all the way (held lower, the
//! finger in the hole would open into the spoke). The expert: above the ring's root bar, down and
//! grasp, lift, over the spoke with the hole centred on it, down to just above its top and release.

use nalgebra::Vector3;
use tvve_geom::{Quaternion, SeededRng};

use super::angles::{fold, yaw_of};
use super::{
    COLOURS, ExpertAction, Task, action, check_variation, distinct_colours, pose, top_down,
};
use crate::object::{ObjectRole, ObjectShape, ObjectSpec};
use crate::raster::Material;
use crate::world::TABLE_TOP_Z;
use crate::{SimError, World};

/// Half of the ring's outer side.
pub const RING_OUTER: f64 = 0.055;
/// Half width of a bar of the ring (the hole's half side is `RING_OUTER - 2 * BAR`).
const BAR: f64 = 0.01;
/// Half thickness of the ring.
const RING_HALF_Z: f64 = 0.008;
/// Half sides of a spoke.
pub const SPOKE: [f64; 3] = [0.012, 0.012, 0.035];
/// Half sides of the base the spokes stand on.
const BASE: [f64; 3] = [0.04, 0.16, 0.01];
/// Distance between the spokes along the base.
const PITCH: f64 = 0.11;
/// Least distance from the ring's centre to any spoke: the hand clears the spokes when it grasps
/// the ring on the table.
const RING_GAP: f64 = 0.22;
/// Gap between the ring's bottom and the spoke's top when the expert lets go.
const DROP_GAP: f64 = 0.003;

/// Damping of the ring: a dropped ring comes to rest quickly rather than rattling on.
const DAMPING: f32 = 3.0;

/// The task.
pub struct InsertOntoSquarePeg;

/// Height of the spokes' tops above the table.
fn spoke_top() -> f64 {
    TABLE_TOP_Z + 2.0 * BASE[2] + 2.0 * SPOKE[2]
}

/// The ring's centre from its root bar's pose (the root bar lies along the ring's +x side).
fn ring_centre(world: &World, root: usize) -> Vector3<f64> {
    world
        .object_pose(root)
        .transform_point(Vector3::new(-(RING_OUTER - BAR), 0.0, 0.0))
}

impl Task for InsertOntoSquarePeg {
    fn name(&self) -> &'static str {
        "insert_onto_square_peg"
    }

    fn variations(&self) -> usize {
        COLOURS.len()
    }

    fn instructions(&self, variation: usize) -> Vec<String> {
        let c = COLOURS[variation % COLOURS.len()].0;
        vec![
            format!("put the ring on the {c} spoke"),
            format!("slide the ring onto the {c} colored spoke"),
            format!("place the ring onto the {c} spoke"),
        ]
    }

    fn init(
        &self,
        world: &mut World,
        rng: &mut SeededRng,
        variation: usize,
    ) -> Result<(), SimError> {
        check_variation(self, variation)?;
        let (bx, by) = (rng.uniform(0.22, 0.32), rng.uniform(-0.15, 0.15));
        let base_rot = Quaternion::from_axis_angle(Vector3::z(), rng.uniform(-0.4, 0.4));
        world.add(ObjectSpec {
            name: "spoke_base".into(),
            shape: ObjectShape::Cuboid { half: BASE },
            material: Material::solid([0.45, 0.32, 0.22]),
            pose: pose([bx, by, TABLE_TOP_Z + BASE[2]], base_rot),
            role: ObjectRole::Fixed,
        });
        // The named spoke's place on the base is seeded; the others get distinct other colours.
        let named = rng.below(3);
        let others = distinct_colours(rng, variation, 3);
        let mut spokes = Vec::new();
        let mut rest = others[1..].iter().copied();
        for k in 0..3 {
            let colour = if k == named {
                variation
            } else {
                rest.next().unwrap_or(variation)
            };
            let at = base_rot.rotate(Vector3::new(0.0, PITCH * (k as f64 - 1.0), 0.0));
            let c = [bx + at.x, by + at.y, spoke_top() - SPOKE[2]];
            spokes.push(c);
            let index = world.add(ObjectSpec {
                name: format!("spoke{k}"),
                shape: ObjectShape::Cuboid { half: SPOKE },
                material: Material::solid(COLOURS[colour].1),
                pose: pose(c, base_rot),
                role: ObjectRole::Fixed,
            });
            if k == named {
                world.target = Some(index);
            }
        }
        // The ring: somewhere nearer the robot or to the side, clear of the spokes.
        let clear = |c: &[f64; 2]| {
            spokes
                .iter()
                .all(|s| (s[0] - c[0]).hypot(s[1] - c[1]) >= RING_GAP)
        };
        let centre = (0..1000)
            .map(|_| [rng.uniform(0.0, 0.35), rng.uniform(-0.3, 0.3)])
            .find(clear)
            .ok_or_else(|| SimError::Task {
                task: self.name().into(),
                problem: "no place for the ring clear of the spokes".into(),
            })?;
        let rot = Quaternion::from_axis_angle(Vector3::z(), rng.uniform(-0.7, 0.7));
        let z = TABLE_TOP_Z + RING_HALF_Z + 1e-4;
        let (side, inner) = (RING_OUTER - BAR, RING_OUTER - 2.0 * BAR - 0.001);
        // The root bar (+x side) and the opposite one run the full side; the two others fit
        // between them with 1 mm to spare.
        let bars = [
            ([side, 0.0], [BAR, RING_OUTER, RING_HALF_Z]),
            ([-side, 0.0], [BAR, RING_OUTER, RING_HALF_Z]),
            ([0.0, side], [inner, BAR, RING_HALF_Z]),
            ([0.0, -side], [inner, BAR, RING_HALF_Z]),
        ];
        let bar = |k: usize| {
            let (offset, half) = bars[k];
            let o = rot.rotate(Vector3::new(offset[0], offset[1], 0.0));
            ObjectSpec {
                name: if k == 0 {
                    "ring".into()
                } else {
                    format!("ring_bar{k}")
                },
                shape: ObjectShape::Cuboid { half },
                material: Material::solid([0.55, 0.55, 0.6]),
                pose: pose([centre[0] + o.x, centre[1] + o.y, z], rot),
                role: ObjectRole::Graspable,
            }
        };
        let root = world.add(bar(0));
        for k in 1..bars.len() {
            world.add_part_at(root, bar(k));
        }
        let body = &mut world.physics.bodies[world.objects[root].body];
        body.set_linear_damping(DAMPING);
        body.set_angular_damping(DAMPING);
        world.settle(40)
    }

    fn success(&self, world: &World) -> bool {
        let (Some(s), Some(r)) = (world.target, world.find("ring")) else {
            return false;
        };
        if world.arm.held.is_some() {
            return false;
        }
        let (c, s) = (ring_centre(world, r), world.object_pose(s).translation);
        (c.xy() - s.xy()).norm() < RING_OUTER - 2.0 * BAR && c.z < spoke_top() - 0.03
    }

    fn expert(&self, world: &World) -> Vec<ExpertAction> {
        let (Some(s), Some(r)) = (world.target, world.find("ring")) else {
            return Vec::new();
        };
        let bar = world.object_pose(r);
        let grip = bar.translation;
        // Fingers across the root bar: along the ring's x, folded to the nearer of two yaws.
        let ring_yaw = yaw_of(&bar.rotation);
        let g = [ring_yaw, ring_yaw + std::f64::consts::PI]
            .map(|a| fold(a, std::f64::consts::TAU))
            .into_iter()
            .min_by(|a, b| a.abs().total_cmp(&b.abs()))
            .expect("two yaws");
        let grasp = top_down(g);
        // The ring keeps its pose in the hand: the tool goes where the hole's centre lands on
        // the spoke, offset as at the grasp.
        let offset = grip - ring_centre(world, r);
        let spoke = world.object_pose(s).translation;
        let (x, y) = (spoke.x + offset.x, spoke.y + offset.y);
        let release = spoke_top() + RING_HALF_Z + DROP_GAP;
        let over = spoke_top() + 0.1;
        vec![
            action([grip.x, grip.y, grip.z + 0.1], grasp, true, false),
            action([grip.x, grip.y, grip.z], grasp, false, true),
            // Carried with collision checks (the whole ring), down to just above the spoke.
            action([grip.x, grip.y, over], grasp, false, false),
            action([x, y, over], grasp, false, false),
            action([x, y, release], grasp, true, false),
        ]
    }
}
