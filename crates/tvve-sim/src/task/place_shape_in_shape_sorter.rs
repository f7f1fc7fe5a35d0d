//! `place_shape_in_shape_sorter` (RLBench): put the named shape into the shape sorter through
//! its hole. Ours: a hollow sorter of fixed walls whose top plate is tiled with boxes around three
//! holes, and three shapes on the table built from boxes: a cube, a rectangular prism and a
//! cross (two crossed bars, a compound). RLBench's five shapes (cube, cylinder, triangular prism,
//! star, moon) need curved or slanted faces that boxes cannot make; ours keeps its cube and puts
//! two box-made shapes in place of the others, and shuffles the holes per seed. Success as in
//! RLBench: the named shape is inside the sorter. The expert comes down on the shape and grasps
//! it, carries it over its hole turned onto the hole's axes, and lowers it until it is through
//! the plate, where it lets go: six or seven keyframes per demo (PerAct's RLBench demos: five on
//! average).

use tvve_geom::SeededRng;

use super::angles::{fold, yaw, yaw_of};
use super::assembly::{compound, fixed_box};
use super::{ExpertAction, Task, action, check_variation, pose, spawn_positions, top_down};
use crate::object::{ObjectRole, ObjectShape, ObjectSpec};
use crate::raster::Material;
use crate::world::TABLE_TOP_Z;
use crate::{SimError, World};

/// Shape names by variation.
pub const SHAPES: [&str; 3] = ["cube", "rectangular prism", "cross"];
/// Half height of every shape.
const SHAPE_HALF_Z: f64 = 0.025;
/// Half sides of the cube and of the prism.
const CUBE: [f64; 2] = [0.018, 0.018];
const PRISM: [f64; 2] = [0.012, 0.035];
/// Half length and half thickness of the cross's arms.
const ARM: [f64; 2] = [0.05, 0.008];
/// The cross's grasped arm end (its owner part: the outer 2 cm of an arm, where the fingers stay
/// out of the physics' 2 cm contact margin of the other bar) lies this far from its centre along
/// its local y.
const CROSS_GRIP: f64 = 0.04;
/// The tool grasps this far below a shape's centre (the hand then stays 2.5 cm above it, out of
/// the physics' contact margin).
const GRASP_BELOW: f64 = 0.005;
/// Clearance of a shape in its hole, each side.
const CLEARANCE: f64 = 0.007;
/// Outer half sides of the sorter, and its height.
pub const SORTER: [f64; 3] = [0.07, 0.2, 0.08];
/// Thickness of the sorter's walls and top plate.
const WALL: f64 = 0.01;
/// Distance between hole centres (along the sorter's y).
const HOLE_PITCH: f64 = 0.13;
/// Each shape's turn symmetry (radians), and that of its grasp (the cross is grasped by the end
/// of one arm).
const SYMMETRY: [f64; 3] = [
    std::f64::consts::FRAC_PI_2,
    std::f64::consts::PI,
    std::f64::consts::FRAC_PI_2,
];
const GRIP_SYMMETRY: [f64; 3] = [
    std::f64::consts::FRAC_PI_2,
    std::f64::consts::PI,
    std::f64::consts::PI,
];

/// The task.
pub struct PlaceShapeInShapeSorter;

/// Shape `k`'s footprint as axis-aligned rectangles (half sides) about its centre.
fn footprint(k: usize) -> Vec<[f64; 2]> {
    match k {
        0 => vec![CUBE],
        1 => vec![PRISM],
        _ => vec![[ARM[1], ARM[0]], [ARM[0], ARM[1]]],
    }
}

/// Where the grasped part's centre lies from the shape's centre, in the shape's frame.
fn grip_offset(k: usize) -> [f64; 2] {
    if k == 2 {
        [0.0, CROSS_GRIP]
    } else {
        [0.0, 0.0]
    }
}

/// Adds shape `k` centred at (x, y) turned by `angle`; returns its owner's index.
fn add_shape(world: &mut World, k: usize, x: f64, y: f64, angle: f64) -> usize {
    let z = TABLE_TOP_Z + SHAPE_HALF_Z + 1e-4;
    let name = SHAPES[k].replace(' ', "_");
    let material = Material::solid([[0.9, 0.5, 0.1], [0.2, 0.5, 0.9], [0.8, 0.2, 0.6]][k]);
    let cuboid = |h: [f64; 2]| ObjectShape::Cuboid {
        half: [h[0], h[1], SHAPE_HALF_Z],
    };
    if k < 2 {
        return world.add(ObjectSpec {
            name,
            shape: cuboid(footprint(k)[0]),
            material,
            pose: pose([x, y, z], yaw(angle)),
            role: ObjectRole::Graspable,
        });
    }
    // The cross: the end of its y arm (the owner, which the fingers close on: clear of the x
    // bar), the rest of that arm, and the x bar, placed in the owner's frame.
    let end_half = ARM[0] - CROSS_GRIP;
    let rest_half = (ARM[0] + CROSS_GRIP - end_half) / 2.0;
    let rot = yaw(angle);
    let at = rot.rotate(nalgebra::Vector3::new(0.0, CROSS_GRIP, 0.0));
    let owner = ObjectSpec {
        name: format!("{name}_grip"),
        shape: cuboid([ARM[1], end_half]),
        material: material.clone(),
        pose: pose([x + at.x, y + at.y, z], rot),
        role: ObjectRole::Graspable,
    };
    let parts = vec![
        (
            format!("{name}_arm"),
            cuboid([ARM[1], rest_half]),
            [0.0, -end_half - rest_half, 0.0],
            material.clone(),
        ),
        (
            format!("{name}_bar"),
            cuboid([ARM[0], ARM[1]]),
            [0.0, -CROSS_GRIP, 0.0],
            material,
        ),
    ];
    compound(world, owner, parts)
}

/// The sorter's centre (x, y), from its front wall, and the centre of each shape's hole.
fn holes(world: &World) -> Option<([f64; 2], [[f64; 2]; 3])> {
    let front = world.object_pose(world.find("sorter")?).translation;
    let c = [front.x - WALL / 2.0 + SORTER[0], front.y];
    let mut out = [[0.0; 2]; 3];
    for (k, hole) in out.iter_mut().enumerate() {
        let h = world
            .object_pose(world.find(&format!("hole_{k}"))?)
            .translation;
        *hole = [h.x, h.y];
    }
    Some((c, out))
}

/// The top plate at height `z` between x0..x1, y0..y1, tiled with boxes around `openings`
/// (axis-aligned rectangles as (min, max) corners): the plane is cut on every rectangle's edges
/// and each cell outside the openings becomes a box (runs along y merged).
fn tile_plate(
    world: &mut World,
    (x0, x1, y0, y1): (f64, f64, f64, f64),
    z: [f64; 2],
    openings: &[([f64; 2], [f64; 2])],
    material: &Material,
) {
    let cuts = |axis: usize, lo: f64, hi: f64| {
        let mut v: Vec<f64> = vec![lo, hi];
        for (min, max) in openings {
            v.extend([min[axis], max[axis]]);
        }
        v.sort_by(f64::total_cmp);
        v.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
        v
    };
    let (xs, ys) = (cuts(0, x0, x1), cuts(1, y0, y1));
    let open = |x: f64, y: f64| {
        openings
            .iter()
            .any(|(min, max)| x > min[0] && x < max[0] && y > min[1] && y < max[1])
    };
    let mut n = 0;
    for xw in xs.windows(2) {
        let mut start: Option<f64> = None;
        for (j, yw) in ys.windows(2).enumerate() {
            let solid = !open((xw[0] + xw[1]) / 2.0, (yw[0] + yw[1]) / 2.0);
            if solid && start.is_none() {
                start = Some(yw[0]);
            }
            let last = j + 2 == ys.len();
            if let Some(s) = start
                && (!solid || last)
            {
                let e = if solid { yw[1] } else { yw[0] };
                fixed_box(
                    world,
                    format!("sorter_top{n}"),
                    [xw[0], s, z[0]],
                    [xw[1], e, z[1]],
                    material,
                );
                n += 1;
                start = None;
            }
        }
    }
}

impl Task for PlaceShapeInShapeSorter {
    fn name(&self) -> &'static str {
        "place_shape_in_shape_sorter"
    }

    fn variations(&self) -> usize {
        SHAPES.len()
    }

    fn instructions(&self, variation: usize) -> Vec<String> {
        let s = SHAPES[variation % SHAPES.len()];
        vec![
            format!("put the {s} in the shape sorter"),
            format!("pick up the {s} and put it in the sorter"),
            format!("place the {s} into its slot in the shape sorter"),
            format!("slot the {s} into the shape sorter"),
        ]
    }

    fn init(
        &self,
        world: &mut World,
        rng: &mut SeededRng,
        variation: usize,
    ) -> Result<(), SimError> {
        check_variation(self, variation)?;
        let (cx, cy) = (rng.uniform(0.26, 0.32), rng.uniform(-0.08, 0.08));
        let wood = Material::solid([0.85, 0.75, 0.55]);
        let [hx, hy, h] = SORTER;
        let (x0, x1, y0, y1) = (cx - hx, cx + hx, cy - hy, cy + hy);
        let (z0, z1) = (TABLE_TOP_Z, TABLE_TOP_Z + h - WALL);
        // The front wall (named after the sorter), back, right and left walls.
        let walls = [
            ("sorter", [x0, y0, z0], [x0 + WALL, y1, z1]),
            ("sorter_back", [x1 - WALL, y0, z0], [x1, y1, z1]),
            (
                "sorter_right",
                [x0 + WALL, y0, z0],
                [x1 - WALL, y0 + WALL, z1],
            ),
            (
                "sorter_left",
                [x0 + WALL, y1 - WALL, z0],
                [x1 - WALL, y1, z1],
            ),
        ];
        for (name, min, max) in walls {
            fixed_box(world, name, min, max, &wood);
        }
        // The holes in a seeded order along y, each the shape's footprint plus clearance.
        let mut order: Vec<usize> = (0..SHAPES.len()).collect();
        let mut openings = Vec::new();
        for slot in 0..SHAPES.len() {
            let k = order.remove(rng.below(order.len()));
            let hc = [cx, cy + HOLE_PITCH * (slot as f64 - 1.0)];
            for r in footprint(k) {
                openings.push((
                    [hc[0] - r[0] - CLEARANCE, hc[1] - r[1] - CLEARANCE],
                    [hc[0] + r[0] + CLEARANCE, hc[1] + r[1] + CLEARANCE],
                ));
            }
            // A flat mark at the hole's centre under the plate, to find the hole by.
            world.add(ObjectSpec {
                name: format!("hole_{k}"),
                shape: ObjectShape::Cuboid {
                    half: [0.004, 0.004, 0.0005],
                },
                material: Material::solid([0.2, 0.2, 0.2]),
                pose: pose([hc[0], hc[1], TABLE_TOP_Z + 0.0005], yaw(0.0)),
                role: ObjectRole::Marker,
            });
        }
        tile_plate(world, (x0, x1, y0, y1), [z1, z1 + WALL], &openings, &wood);
        // The shapes on the table in front of the sorter, in seeded spots and turns.
        let spots = spawn_positions(rng, SHAPES.len(), (-0.05, 0.14), (-0.3, 0.3), 0.13);
        for (k, p) in spots.iter().enumerate() {
            let index = add_shape(world, k, p[0], p[1], rng.uniform(-0.6, 0.6));
            if k == variation {
                world.target = Some(index);
            }
        }
        world.settle(40)
    }

    fn success(&self, world: &World) -> bool {
        let (Some(i), Some((c, _))) = (world.target, holes(world)) else {
            return false;
        };
        let owner = world.object_pose(i);
        let k = world.variation % SHAPES.len();
        let off = grip_offset(k);
        let p = owner.transform_point(nalgebra::Vector3::new(-off[0], -off[1], 0.0));
        world.arm.held.is_none()
            && (p.x - c[0]).abs() < SORTER[0] - WALL
            && (p.y - c[1]).abs() < SORTER[1] - WALL
            && p.z < TABLE_TOP_Z + SORTER[2] - WALL
    }

    fn expert(&self, world: &World) -> Vec<ExpertAction> {
        let (Some(i), Some((_, holes))) = (world.target, holes(world)) else {
            return Vec::new();
        };
        let k = world.variation % SHAPES.len();
        let owner = world.object_pose(i);
        let g = owner.translation;
        // Fingers across the grasped box's narrow x side, then the shape turned onto the
        // sorter's axes by the smallest turn its symmetry allows.
        let a = yaw_of(&owner.rotation);
        let grip_yaw = fold(a, GRIP_SYMMETRY[k]);
        let turn = -fold(a, SYMMETRY[k]);
        let place_yaw = grip_yaw + turn;
        let off = yaw(a + turn).rotate(nalgebra::Vector3::new(
            grip_offset(k)[0],
            grip_offset(k)[1],
            0.0,
        ));
        let [hx, hy] = holes[k];
        let (tx, ty) = (hx + off.x, hy + off.y);
        let plate_top = TABLE_TOP_Z + SORTER[2];
        // Let go once the shape's bottom is through the plate and the fingers are still above it
        // (a shape released above its hole can catch on the hole's edges).
        let drop = plate_top + 0.007;
        let over = plate_top + 0.04 + SHAPE_HALF_Z;
        // Above the shape, down on it, over its hole, then down into it to let go.
        vec![
            action([g.x, g.y, g.z + 0.08], top_down(grip_yaw), true, false),
            action(
                [g.x, g.y, g.z - GRASP_BELOW],
                top_down(grip_yaw),
                false,
                true,
            ),
            action([tx, ty, over], top_down(place_yaw), false, false),
            action([tx, ty, drop], top_down(place_yaw), true, true),
        ]
    }
}
