//! Colosseum's perturbation factors (RLBench-OG; reference note §3), each drawn from its own
//! seeded generator so that adding one factor never changes another: light colour, table colour,
//! table texture, background (wall) texture, distractor objects and the pose of the front and
//! shoulder cameras (the wrist camera is left alone, as in Colosseum).

use nalgebra::{Matrix4, Vector3};
use tvve_geom::{CameraCalibration, Quaternion, SeededRng};

use crate::object::{ObjectRole, ObjectShape, ObjectSpec};
use crate::raster::{Material, Texture};
use crate::task::pose;
use crate::world::{TABLE_TOP_Z, World};

/// One factor.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Perturbation {
    /// All lights one colour, uniform RGB in [0, 0.5]^3 (Colosseum's range), added to a dim white.
    LightColor,
    /// The table top's colour, uniform RGB in [0.25, 1]^3.
    TableColor,
    /// A procedural texture (checker, stripes or noise of random scale and colours) on the table.
    TableTexture,
    /// A procedural texture on the walls.
    BackgroundTexture,
    /// Two distractor objects in the spawn area, at least 5 cm from each other and the task's objects.
    Distractor,
    /// Front and shoulder cameras moved by U(+-0.1 m) and rotated by U(+-0.05 rad) per axis.
    CameraPose,
    /// A door-like board standing on the table between the front camera and the task's key
    /// object, hiding it from that camera (RLBench-OG's occlusion suite); other cameras still
    /// see it.
    Occlusion,
}

impl Perturbation {
    /// Every factor, in a fixed order.
    pub const ALL: [Perturbation; 7] = [
        Perturbation::LightColor,
        Perturbation::TableColor,
        Perturbation::TableTexture,
        Perturbation::BackgroundTexture,
        Perturbation::Distractor,
        Perturbation::CameraPose,
        Perturbation::Occlusion,
    ];

    /// The CLI name (Colosseum's, with `distractor` for `distractor_object`).
    pub fn name(self) -> &'static str {
        match self {
            Perturbation::LightColor => "light_color",
            Perturbation::TableColor => "table_color",
            Perturbation::TableTexture => "table_texture",
            Perturbation::BackgroundTexture => "background_texture",
            Perturbation::Distractor => "distractor",
            Perturbation::CameraPose => "camera_pose",
            Perturbation::Occlusion => "occlusion",
        }
    }

    /// The factor called `name`.
    pub fn from_name(name: &str) -> Option<Perturbation> {
        Self::ALL.into_iter().find(|p| p.name() == name)
    }

    /// This factor's own generator for an episode seed.
    fn rng(self, seed: u64) -> SeededRng {
        let index = Self::ALL.iter().position(|p| *p == self).unwrap_or(0) as u64;
        SeededRng::new(seed ^ (0x9E37_79B9_7F4A_7C15u64.wrapping_mul(index + 1)))
    }
}

/// The look of a scene after perturbation (what the renderer needs).
#[derive(Debug, Clone, PartialEq)]
pub struct SceneLook {
    /// Light colour.
    pub light: [f32; 3],
    /// Table material.
    pub table: Material,
    /// Wall material.
    pub wall: Material,
    /// Per static camera: position offset (m) and rotation offset (rad, xyz) in the world frame.
    pub camera_offsets: Vec<(&'static str, [f64; 3], [f64; 3])>,
}

impl Default for SceneLook {
    fn default() -> Self {
        SceneLook {
            light: [1.0; 3],
            table: Material {
                base: [0.62, 0.45, 0.3],
                alt: [0.5, 0.36, 0.24],
                texture: Texture::Checker { size: 0.1 },
            },
            wall: Material {
                base: [0.8, 0.8, 0.78],
                alt: [0.7, 0.7, 0.68],
                texture: Texture::Stripes {
                    width: 0.2,
                    axis: 1,
                },
            },
            camera_offsets: Vec::new(),
        }
    }
}

fn rgb(rng: &mut SeededRng, lo: f64, hi: f64) -> [f32; 3] {
    [0; 3].map(|_: i32| rng.uniform(lo, hi) as f32)
}

fn random_texture(rng: &mut SeededRng) -> Material {
    let (base, alt) = (rgb(rng, 0.1, 1.0), rgb(rng, 0.1, 1.0));
    let texture = match rng.below(3) {
        0 => Texture::Checker {
            size: rng.uniform(0.03, 0.3) as f32,
        },
        1 => Texture::Stripes {
            width: rng.uniform(0.02, 0.2) as f32,
            axis: rng.below(2),
        },
        _ => Texture::Noise {
            scale: rng.uniform(0.02, 0.2) as f32,
            seed: rng.next_u64(),
        },
    };
    Material { base, alt, texture }
}

/// Applies `factors` for episode `seed`: changes the world (distractors) and returns the look.
pub fn apply(factors: &[Perturbation], seed: u64, world: &mut World) -> SceneLook {
    let mut look = SceneLook::default();
    for &f in factors {
        let mut rng = f.rng(seed);
        match f {
            Perturbation::LightColor => look.light = rgb(&mut rng, 0.0, 0.5).map(|c| 0.5 + c),
            Perturbation::TableColor => {
                let c = rgb(&mut rng, 0.25, 1.0);
                look.table = Material {
                    base: c,
                    alt: c,
                    texture: Texture::Solid,
                };
            }
            Perturbation::TableTexture => look.table = random_texture(&mut rng),
            Perturbation::BackgroundTexture => look.wall = random_texture(&mut rng),
            Perturbation::Distractor => add_distractors(world, &mut rng, 2),
            Perturbation::Occlusion => add_occluder(world, &mut rng),
            Perturbation::CameraPose => {
                look.camera_offsets = ["front", "left_shoulder", "right_shoulder"]
                    .into_iter()
                    .map(|name| {
                        let dp = [0; 3].map(|_: i32| rng.uniform(-0.1, 0.1));
                        let dr = [0; 3].map(|_: i32| rng.uniform(-0.05, 0.05));
                        (name, dp, dr)
                    })
                    .collect()
            }
        }
    }
    look
}

/// The spawn area distractors go in (the tasks' shared table region).
pub const DISTRACTOR_AREA: ((f64, f64), (f64, f64)) = ((0.0, 0.4), (-0.3, 0.3));

/// Centre distance that keeps a distractor 5 cm clear of anything else (objects are at most
/// ~6 cm across).
const DISTRACTOR_CLEARANCE: f64 = 0.11;

/// Adds `n` fixed distractor shapes in [`DISTRACTOR_AREA`], clear of everything on the table.
fn add_distractors(world: &mut World, rng: &mut SeededRng, n: usize) {
    let (ax, ay) = DISTRACTOR_AREA;
    let mut placed = 0;
    for _ in 0..500 {
        if placed == n {
            break;
        }
        let c = [rng.uniform(ax.0, ax.1), rng.uniform(ay.0, ay.1)];
        let clear = (0..world.objects.len()).all(|i| {
            let t = world.object_pose(i).translation;
            ((t.x - c[0]).powi(2) + (t.y - c[1]).powi(2)).sqrt() >= DISTRACTOR_CLEARANCE
        });
        if !clear {
            continue;
        }
        let shape = if rng.below(2) == 0 {
            ObjectShape::Cuboid {
                half: [
                    rng.uniform(0.015, 0.03),
                    rng.uniform(0.015, 0.03),
                    rng.uniform(0.02, 0.05),
                ],
            }
        } else {
            ObjectShape::Sphere {
                radius: rng.uniform(0.02, 0.03),
            }
        };
        let z = TABLE_TOP_Z + shape.half_height();
        world.add(ObjectSpec {
            name: format!("distractor_obj{placed}"),
            shape,
            material: Material::solid(rgb(rng, 0.1, 1.0)),
            pose: pose([c[0], c[1], z], Quaternion::IDENTITY),
            role: ObjectRole::Fixed,
        });
        placed += 1;
    }
}

/// The object a task is about: its target, else its block, target marker or first graspable.
pub fn key_object(world: &World) -> Option<usize> {
    world
        .target
        .or_else(|| world.find("block"))
        .or_else(|| world.find("target"))
        .or_else(|| {
            world
                .objects
                .iter()
                .position(|o| o.spec.role == ObjectRole::Graspable)
        })
}

/// How far towards the front camera the occluder stands, from the key object (metres in x).
pub const OCCLUDER_OFFSET: f64 = 0.15;

/// A board between the front camera and the key object, tall enough to cut the camera's ray to
/// the object's top, standing on the table so the arm's approach from above and behind is free.
fn add_occluder(world: &mut World, rng: &mut SeededRng) {
    let Some(key) = key_object(world) else { return };
    let o = world.object_pose(key).translation;
    let front = tvve_geom::rlbench_camera_rig(1)
        .ok()
        .and_then(|rig| rig.into_iter().find(|(n, _)| *n == "front"))
        .map(|(_, c)| {
            Vector3::new(
                c.extrinsics[(0, 3)],
                c.extrinsics[(1, 3)],
                c.extrinsics[(2, 3)],
            )
        });
    let Some(cam) = front else { return };
    // Where the camera's ray to a point 5 cm above the object's centre crosses the board.
    let t = OCCLUDER_OFFSET / (cam.x - o.x).max(0.2);
    let top = o.z + 0.05;
    let height = (top + t * (cam.z - top) - TABLE_TOP_Z + 0.03).clamp(0.08, 0.4);
    let y = o.y + t * (cam.y - o.y) + rng.uniform(-0.01, 0.01);
    let x = o.x + OCCLUDER_OFFSET;
    world.add(ObjectSpec {
        name: "occluder".into(),
        shape: ObjectShape::Cuboid {
            half: [0.01, 0.09, height / 2.0],
        },
        material: Material::solid([0.45, 0.3, 0.2]),
        pose: pose([x, y, TABLE_TOP_Z + height / 2.0], Quaternion::IDENTITY),
        role: ObjectRole::Fixed,
    });
}

/// A camera's calibration moved by the look's offsets for it (if any).
pub fn offset_calibration(
    look: &SceneLook,
    name: &str,
    calib: &CameraCalibration,
) -> CameraCalibration {
    let Some((_, dp, dr)) = look.camera_offsets.iter().find(|(n, _, _)| *n == name) else {
        return *calib;
    };
    let q = Quaternion::from_axis_angle(Vector3::z(), dr[2])
        * Quaternion::from_axis_angle(Vector3::y(), dr[1])
        * Quaternion::from_axis_angle(Vector3::x(), dr[0]);
    let mut rot = Matrix4::identity();
    rot.fixed_view_mut::<3, 3>(0, 0).copy_from(&q.to_matrix());
    let mut e = rot * calib.extrinsics;
    // Rotate the camera in place, then shift it.
    let t = calib.extrinsics.fixed_view::<3, 1>(0, 3).into_owned() + Vector3::from(*dp);
    e.fixed_view_mut::<3, 1>(0, 3).copy_from(&t);
    CameraCalibration {
        extrinsics: e,
        ..*calib
    }
}
