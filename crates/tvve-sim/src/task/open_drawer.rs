//! `open_drawer` (RLBench): a cabinet with a bottom, middle and top drawer on prismatic rails;
//! the variation names the drawer. The expert approaches the handle horizontally, grasps it and
//! pulls; success when the named drawer is open by at least [`OPEN_ENOUGH`].

use tvve_geom::{Quaternion, SeededRng};

use super::{ExpertAction, Task, action, check_variation, facing_forward_fingers_vertical, pose};
use crate::object::{ObjectRole, ObjectShape, ObjectSpec};
use crate::raster::{Material, Texture};
use crate::robot::{HOME, IkOptions, solve_ik};
use crate::world::TABLE_TOP_Z;
use crate::{SimError, World};

/// Drawer names by variation.
pub(super) const DRAWERS: [&str; 3] = ["bottom", "middle", "top"];
/// Half sides of one drawer box (depth along x, width along y, height).
const DRAWER_HALF: [f64; 3] = [0.12, 0.14, 0.025];
/// Height of each drawer's centre above the table.
const DRAWER_Z: [f64; 3] = [0.1, 0.155, 0.21];
/// How far a drawer can open, and how far counts as open.
const TRAVEL: f64 = 0.22;
/// Opening that counts as success.
pub const OPEN_ENOUGH: f64 = 0.15;

/// The task.
pub struct OpenDrawer;

impl Task for OpenDrawer {
    fn name(&self) -> &'static str {
        "open_drawer"
    }

    fn variations(&self) -> usize {
        DRAWERS.len()
    }

    fn instructions(&self, variation: usize) -> Vec<String> {
        let d = DRAWERS[variation % DRAWERS.len()];
        vec![
            format!("open the {d} drawer"),
            format!("grip the {d} handle and pull the {d} drawer open"),
            format!("slide the {d} drawer open"),
        ]
    }

    fn init(
        &self,
        world: &mut World,
        rng: &mut SeededRng,
        variation: usize,
    ) -> Result<(), SimError> {
        check_variation(self, variation)?;
        build_cabinet(world, rng, variation);
        Ok(())
    }

    fn success(&self, world: &World) -> bool {
        world
            .target
            .is_some_and(|i| world.opening(i) >= OPEN_ENOUGH)
    }

    fn expert(&self, world: &World) -> Vec<ExpertAction> {
        handle_slide(world, -0.18)
    }
}

/// The cabinet with its three drawers (closed); the drawer of `variation` becomes the world's
/// target. Shared by `open_drawer` and `close_drawer`.
pub(super) fn build_cabinet(world: &mut World, rng: &mut SeededRng, variation: usize) {
    // The cabinet's front face is at `front`, facing the robot (-x); drawers open towards it.
    let front = rng.uniform(0.34, 0.42);
    let y = rng.uniform(-0.15, 0.15);
    let wood = Material {
        base: [0.55, 0.4, 0.3],
        alt: [0.5, 0.36, 0.27],
        texture: Texture::Stripes {
            width: 0.03,
            axis: 2,
        },
    };
    let carcass_half = [DRAWER_HALF[0] + 0.01, DRAWER_HALF[1] + 0.02, 0.125];
    world.add(ObjectSpec {
        name: "cabinet".into(),
        shape: ObjectShape::Cuboid { half: carcass_half },
        material: wood.clone(),
        // Set back so that the drawers' fronts stick out 1 cm: nothing overlaps when closed.
        pose: pose(
            [
                front + carcass_half[0] + 0.01,
                y,
                TABLE_TOP_Z + carcass_half[2],
            ],
            Quaternion::IDENTITY,
        ),
        role: ObjectRole::Fixed,
    });
    for (k, name) in DRAWERS.iter().enumerate() {
        let index = world.add(ObjectSpec {
            name: format!("drawer_{name}"),
            shape: ObjectShape::Cuboid { half: DRAWER_HALF },
            material: Material {
                base: [0.7, 0.55, 0.42],
                alt: [0.7, 0.55, 0.42],
                texture: Texture::Solid,
            },
            pose: pose(
                [front + DRAWER_HALF[0] - 0.01, y, TABLE_TOP_Z + DRAWER_Z[k]],
                Quaternion::IDENTITY,
            ),
            role: ObjectRole::Sliding {
                axis: [-1.0, 0.0, 0.0],
                travel: TRAVEL,
                handle: [-DRAWER_HALF[0] - 0.03, 0.0, 0.0],
            },
        });
        if k == variation {
            world.target = Some(index);
        }
    }
}

/// The roll of [`facing_forward_fingers_vertical`] (finger axis up: `true`) in which the arm
/// reaches every one of `points` (the Panda's wrist limits make one of them unreachable near
/// the top and bottom of a cabinet); up when neither does.
pub(super) fn handle_roll(world: &World, points: &[[f64; 3]]) -> bool {
    let ik = IkOptions {
        restarts: 16,
        ..IkOptions::default()
    };
    let reachable = |up: bool| {
        let grip = facing_forward_fingers_vertical(up);
        points
            .iter()
            .all(|p| solve_ik(&world.kinematics, &pose(*p, grip), &HOME, &ik).is_ok())
    };
    reachable(true) || !reachable(false)
}

/// The expert's grasp-and-slide: pre-grasp in front of the handle, grasp it, then move the tool
/// by `pull` metres along x (negative opens, positive closes).
pub(super) fn handle_slide(world: &World, pull: f64) -> Vec<ExpertAction> {
    let Some(i) = world.target else {
        return Vec::new();
    };
    let ObjectRole::Sliding { handle, .. } = world.objects[i].spec.role else {
        return Vec::new();
    };
    let h = world.object_pose(i).transform_point(handle.into());
    let points = [
        [h.x - 0.1, h.y, h.z],
        [h.x, h.y, h.z],
        [h.x + pull, h.y, h.z],
    ];
    let grip = facing_forward_fingers_vertical(handle_roll(world, &points));
    vec![
        action(points[0], grip, true, false),
        action(points[1], grip, false, true),
        action(points[2], grip, false, true),
    ]
}
