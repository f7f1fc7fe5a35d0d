//! `place_cups` (RLBench): three mugs stand on the table beside a cup holder with three spokes;
//! hang 1, 2 or 3 of them (the variation) on the spokes by their handles. As RLBench's, success is
//! that many mugs on spokes with nothing grasped. Ours: a mug is a box with a handle loop of three
//! bars on its side (one rigid body), and the holder is a board with three upright pins in a row
//! instead of RLBench's mug tree with slanted spokes, so a mug is lowered with its handle loop
//! around a pin and stands on the board. The expert, per mug: above it, down and grasp across the
//! body (the hand clear of the handle), lift, over the next pin with the handle's hole on it, down
//! to the board and release; then up.

use nalgebra::Vector3;
use tvve_geom::{Quaternion, SeededRng};

use super::angles::yaw_of;
use super::{ExpertAction, Task, action, check_variation, pose, spawn_positions, top_down};
use crate::object::{ObjectRole, ObjectShape, ObjectSpec};
use crate::raster::Material;
use crate::world::TABLE_TOP_Z;
use crate::{SimError, World};

/// Number of mugs (and spokes).
pub const CUPS: usize = 3;
/// Half sides of a mug's body.
pub const CUP: [f64; 3] = [0.025, 0.025, 0.035];
/// Height of the handle's centre above the body's centre.
const HANDLE_Z: f64 = 0.01;
/// The handle's hole, in the mug's frame: x from the body's face outwards, y either side.
const HOLE_X: (f64, f64) = (0.026, 0.059);
/// Half width of the handle's hole along the mug's y.
const HOLE_HALF_Y: f64 = 0.014;
/// Half sides of a pin of the holder.
const PIN: [f64; 3] = [0.006, 0.006, 0.05];
/// Half sides of the holder's board.
const BOARD: [f64; 3] = [0.05, 0.2, 0.01];
/// Pins along the board's y, and their place along its x.
const PIN_Y: [f64; CUPS] = [0.13, 0.0, -0.13];
const PIN_X: f64 = 0.02;
/// Least distance from a mug's centre to a pin at spawn (the hand clears the pins).
const PIN_GAP: f64 = 0.17;
/// The expert grasps this far above the body's centre.
const GRASP_ABOVE: f64 = 0.015;

/// The task.
pub struct PlaceCups;

/// Height of the board's top above the table.
fn board_top() -> f64 {
    TABLE_TOP_Z + 2.0 * BOARD[2]
}

/// The world positions of the holder's pins (at their centres).
fn pins(world: &World) -> Vec<Vector3<f64>> {
    let Some(h) = world.find("cup_holder") else {
        return Vec::new();
    };
    let board = world.object_pose(h);
    PIN_Y
        .iter()
        .map(|&y| board.transform_point(Vector3::new(PIN_X, y, BOARD[2] + PIN[2])))
        .collect()
}

/// Whether a pin runs through mug `i`'s handle, with the mug standing on the board.
fn on_pin(world: &World, i: usize, pin: &Vector3<f64>) -> bool {
    let mug = world.object_pose(i);
    let local = mug.inverse().transform_point(*pin);
    let upright = mug.rotation.to_matrix()[(2, 2)] > 0.95;
    upright
        && local.x > HOLE_X.0
        && local.x < HOLE_X.1
        && local.y.abs() < HOLE_HALF_Y
        && mug.translation.z < board_top() + CUP[2] + 0.01
}

impl Task for PlaceCups {
    fn name(&self) -> &'static str {
        "place_cups"
    }

    fn variations(&self) -> usize {
        CUPS
    }

    fn instructions(&self, variation: usize) -> Vec<String> {
        let n = variation % CUPS + 1;
        if n == 1 {
            vec![
                "place 1 cup on the cup holder".into(),
                "pick up one cup and put it on the mug tree".into(),
                "move 1 mug from the table to the cup holder".into(),
                "pick up one cup and slide its handle onto a spoke on the mug holder".into(),
            ]
        } else {
            vec![
                format!("place {n} cups on the cup holder"),
                format!("pick up {n} cups and place them on the holder"),
                format!("move {n} cups from the table to the mug tree"),
                format!("pick up {n} mugs and slide their handles onto the cup holder spokes"),
            ]
        }
    }

    fn init(
        &self,
        world: &mut World,
        rng: &mut SeededRng,
        variation: usize,
    ) -> Result<(), SimError> {
        check_variation(self, variation)?;
        let (hx, hy) = (rng.uniform(0.33, 0.38), rng.uniform(-0.06, 0.06));
        let holder_rot = Quaternion::from_axis_angle(Vector3::z(), rng.uniform(-0.2, 0.2));
        let wood = Material::solid([0.5, 0.36, 0.24]);
        let board = pose([hx, hy, TABLE_TOP_Z + BOARD[2]], holder_rot);
        world.add(ObjectSpec {
            name: "cup_holder".into(),
            shape: ObjectShape::Cuboid { half: BOARD },
            material: wood.clone(),
            pose: board,
            role: ObjectRole::Fixed,
        });
        for (k, &y) in PIN_Y.iter().enumerate() {
            let p = board.transform_point(Vector3::new(PIN_X, y, BOARD[2] + PIN[2]));
            world.add(ObjectSpec {
                name: format!("spoke{k}"),
                shape: ObjectShape::Cuboid { half: PIN },
                material: wood.clone(),
                pose: pose(p.into(), holder_rot),
                role: ObjectRole::Fixed,
            });
        }
        let pin_list = pins(world);
        let clear = |spots: &Vec<[f64; 2]>| {
            spots.len() == CUPS
                && spots.iter().all(|s| {
                    pin_list
                        .iter()
                        .all(|p| (p.x - s[0]).hypot(p.y - s[1]) >= PIN_GAP)
                })
        };
        let spots = (0..200)
            .map(|_| spawn_positions(rng, CUPS, (0.06, 0.22), (-0.3, 0.3), 0.15))
            .find(clear)
            .ok_or_else(|| SimError::Task {
                task: self.name().into(),
                problem: "no places for the mugs clear of the holder".into(),
            })?;
        let white = Material::solid([0.92, 0.9, 0.85]);
        for (k, s) in spots.iter().enumerate() {
            // The handle points anywhere from the robot's left to its right, never at it.
            let rot = Quaternion::from_axis_angle(Vector3::z(), rng.uniform(-1.5, 1.5));
            let body = world.add(ObjectSpec {
                name: format!("cup{k}"),
                shape: ObjectShape::Cuboid { half: CUP },
                material: white.clone(),
                pose: pose([s[0], s[1], TABLE_TOP_Z + CUP[2] + 1e-4], rot),
                role: ObjectRole::Graspable,
            });
            // Two side bars out from the body's +x face and an outer bar across their ends,
            // each 1 mm from the next.
            let (side, outer) = ([0.016, 0.004, 0.012], [0.004, 0.022, 0.012]);
            let parts = [
                (side, [0.042, 0.018]),
                (side, [0.042, -0.018]),
                (outer, [0.063, 0.0]),
            ];
            for (j, (half, [x, y])) in parts.into_iter().enumerate() {
                world.add_part(
                    body,
                    ObjectSpec {
                        name: format!("cup{k}_handle{j}"),
                        shape: ObjectShape::Cuboid { half },
                        material: white.clone(),
                        pose: pose([x, y, HANDLE_Z], Quaternion::IDENTITY),
                        role: ObjectRole::Graspable,
                    },
                );
            }
        }
        world.settle(40)
    }

    fn success(&self, world: &World) -> bool {
        if world.arm.held.is_some() {
            return false;
        }
        let pins = pins(world);
        let mut used = [false; CUPS];
        let mut placed = 0;
        for k in 0..CUPS {
            let Some(i) = world.find(&format!("cup{k}")) else {
                return false;
            };
            if let Some(p) = (0..pins.len()).find(|&p| !used[p] && on_pin(world, i, &pins[p])) {
                used[p] = true;
                placed += 1;
            }
        }
        placed > world.variation % CUPS
    }

    fn expert(&self, world: &World) -> Vec<ExpertAction> {
        let (Some(h), pins) = (world.find("cup_holder"), pins(world)) else {
            return Vec::new();
        };
        let holder_yaw = yaw_of(&world.object_pose(h).rotation);
        let hole = (HOLE_X.0 + HOLE_X.1) / 2.0;
        let half_pi = std::f64::consts::FRAC_PI_2;
        let carry = TABLE_TOP_Z + 2.0 * BOARD[2] + 2.0 * PIN[2] + CUP[2] + 0.03 + GRASP_ABOVE;
        let rest = board_top() + CUP[2] + GRASP_ABOVE + 0.003;
        let mut actions = Vec::new();
        for (k, pin) in pins.iter().enumerate().take(world.variation % CUPS + 1) {
            let Some(i) = world.find(&format!("cup{k}")) else {
                return Vec::new();
            };
            let mug = world.object_pose(i);
            let p = mug.translation;
            let theta = yaw_of(&mug.rotation);
            // Fingers across the body, on the faces beside the handle: the mug's y, the nearer
            // of its two yaws.
            let g = if theta >= 0.0 {
                theta - half_pi
            } else {
                theta + half_pi
            };
            // On the pin the handle points away from the robot, along the holder's x, and the
            // body stands on the board before the pin.
            let place_yaw = holder_yaw + (g - theta);
            let dir = Vector3::new(holder_yaw.cos(), holder_yaw.sin(), 0.0);
            let c = pin - dir * hole;
            let (grasp, place) = (top_down(g), top_down(place_yaw));
            let grip_z = p.z + GRASP_ABOVE;
            actions.extend([
                action([p.x, p.y, grip_z + 0.1], grasp, true, false),
                action([p.x, p.y, grip_z], grasp, false, true),
                // Carried with collision checks (the whole mug), down with the pin through the
                // handle's hole.
                action([p.x, p.y, carry], grasp, false, false),
                action([c.x, c.y, carry], place, false, false),
                action([c.x, c.y, rest], place, true, false),
                // Straight up, clear of the mug, before anything else.
                action([c.x, c.y, carry], place, true, true),
            ]);
        }
        actions
    }
}
