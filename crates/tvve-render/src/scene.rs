//! A procedural RLBench-like tabletop, ray-cast into RGB-D images by four calibrated cameras and
//! back-projected through the same code path as real data ([`Camera::from_pyrep`],
//! [`Camera::depth_to_points`]). It is the fixture of the render demo, the benchmark and tests:
//! no third-party data, deterministic for a seed.

use nalgebra::Vector3;
use tvve_geom::{Camera, GeomError, PointCloud, SeededRng, World, rlbench_camera_rig};

/// One RGB-D image of the scene.
#[derive(Debug, Clone)]
pub struct RgbdFrame {
    /// Camera name, as RLBench names them.
    pub name: &'static str,
    /// The calibrated camera.
    pub camera: Camera,
    /// Depth in metres along the optical axis, row-major; NaN where the ray hits nothing.
    pub depth: Vec<f32>,
    /// RGB u8, HWC, row 0 = top.
    pub rgb: Vec<u8>,
}

/// What a ray hits: an analytic shape with a colour pattern.
#[derive(Debug, Clone, Copy)]
enum Shape {
    /// Axis-aligned box.
    Cuboid {
        lo: Vector3<f64>,
        hi: Vector3<f64>,
        rgb: [f64; 3],
        checker: bool,
    },
    Sphere {
        centre: Vector3<f64>,
        radius: f64,
        rgb: [f64; 3],
    },
    /// The plane x = `at`, facing +x (a back wall).
    WallX { at: f64, rgb: [f64; 3] },
    /// The plane z = `at`, facing +z (the floor).
    Floor { at: f64, rgb: [f64; 3] },
}

/// A table with a few seeded objects on it, walls and a floor.
#[derive(Debug, Clone)]
pub struct TabletopScene {
    shapes: Vec<Shape>,
}

/// RLBench's table-top height.
pub const TABLE_TOP_Z: f64 = 0.752;

impl TabletopScene {
    /// A scene whose object sizes, poses and colours follow from `seed`.
    pub fn new(seed: u64) -> Self {
        let mut rng = SeededRng::new(seed);
        let mut shapes = vec![
            Shape::Floor {
                at: 0.0,
                rgb: [0.35, 0.33, 0.32],
            },
            Shape::WallX {
                at: -1.0,
                rgb: [0.80, 0.80, 0.78],
            },
            Shape::Cuboid {
                lo: Vector3::new(-0.55, -0.75, TABLE_TOP_Z - 0.05),
                hi: Vector3::new(0.95, 0.75, TABLE_TOP_Z),
                rgb: [0.62, 0.45, 0.30],
                checker: true,
            },
        ];
        for k in 0..5 {
            let x = rng.uniform(-0.1, 0.5);
            let y = rng.uniform(-0.35, 0.35);
            let size = rng.uniform(0.03, 0.09);
            let rgb = [
                rng.uniform(0.1, 1.0),
                rng.uniform(0.1, 1.0),
                rng.uniform(0.1, 1.0),
            ];
            shapes.push(if k % 2 == 0 {
                let h = rng.uniform(0.03, 0.15);
                Shape::Cuboid {
                    lo: Vector3::new(x - size, y - size, TABLE_TOP_Z),
                    hi: Vector3::new(x + size, y + size, TABLE_TOP_Z + h),
                    rgb,
                    checker: false,
                }
            } else {
                Shape::Sphere {
                    centre: Vector3::new(x, y, TABLE_TOP_Z + size),
                    radius: size,
                    rgb,
                }
            });
        }
        TabletopScene { shapes }
    }

    /// The bare table (top at [`TABLE_TOP_Z`]) with one box of half sides `half` standing at
    /// `(x, y)`: a scene whose geometry tests can check exactly.
    pub fn table_and_box(x: f64, y: f64, half: [f64; 3], rgb: [f64; 3]) -> Self {
        let mut scene = Self::new(0);
        scene.shapes.truncate(3);
        scene.shapes.push(Shape::Cuboid {
            lo: Vector3::new(x - half[0], y - half[1], TABLE_TOP_Z),
            hi: Vector3::new(x + half[0], y + half[1], TABLE_TOP_Z + 2.0 * half[2]),
            rgb,
            checker: false,
        });
        scene
    }

    /// Casts one ray per pixel of `camera`.
    pub fn render(&self, name: &'static str, camera: &Camera) -> RgbdFrame {
        let (w, h) = (camera.width(), camera.height());
        let eye = camera.eye();
        let light = Vector3::new(0.4, 0.3, 1.0).normalize();
        let mut depth = vec![f32::NAN; w * h];
        let mut rgb = vec![0u8; 3 * w * h];
        for row in 0..h {
            for col in 0..w {
                // The point at depth 1 through the pixel centre: with this direction the ray
                // parameter is the depth along the optical axis.
                let dir = camera.unproject(col as f64 + 0.5, row as f64 + 0.5, 1.0) - eye;
                let Some((t, normal, colour)) = self.cast(eye, dir) else {
                    continue;
                };
                let i = row * w + col;
                depth[i] = t as f32;
                let shade = 0.55 + 0.45 * normal.dot(&light).abs();
                for c in 0..3 {
                    rgb[3 * i + c] = (colour[c] * shade * 255.0).round().clamp(0.0, 255.0) as u8;
                }
            }
        }
        RgbdFrame {
            name,
            camera: *camera,
            depth,
            rgb,
        }
    }

    /// Nearest hit `(t, normal, colour)` along `eye + t dir`, t > 0.
    fn cast(&self, eye: Vector3<f64>, dir: Vector3<f64>) -> Option<(f64, Vector3<f64>, [f64; 3])> {
        let mut best: Option<(f64, Vector3<f64>, [f64; 3])> = None;
        for shape in &self.shapes {
            if let Some(hit) = intersect(shape, eye, dir)
                && best.is_none_or(|b| hit.0 < b.0)
            {
                best = Some(hit);
            }
        }
        best
    }
}

fn intersect(
    shape: &Shape,
    eye: Vector3<f64>,
    dir: Vector3<f64>,
) -> Option<(f64, Vector3<f64>, [f64; 3])> {
    match *shape {
        Shape::Floor { at, rgb } => plane_hit(eye.z, dir.z, at).map(|t| (t, Vector3::z(), rgb)),
        Shape::WallX { at, rgb } => plane_hit(eye.x, dir.x, at).map(|t| (t, Vector3::x(), rgb)),
        Shape::Sphere {
            centre,
            radius,
            rgb,
        } => {
            let oc = eye - centre;
            let (a, b, c) = (dir.dot(&dir), oc.dot(&dir), oc.dot(&oc) - radius * radius);
            let disc = b * b - a * c;
            if disc < 0.0 {
                return None;
            }
            let t = (-b - disc.sqrt()) / a;
            (t > 1e-9).then(|| (t, (eye + dir * t - centre) / radius, rgb))
        }
        Shape::Cuboid {
            lo,
            hi,
            rgb,
            checker,
        } => {
            let (mut t0, mut t1, mut axis) = (f64::NEG_INFINITY, f64::INFINITY, 0);
            for a in 0..3 {
                if dir[a].abs() < 1e-15 {
                    if eye[a] < lo[a] || eye[a] > hi[a] {
                        return None;
                    }
                    continue;
                }
                let (ta, tb) = ((lo[a] - eye[a]) / dir[a], (hi[a] - eye[a]) / dir[a]);
                let (near, far) = (ta.min(tb), ta.max(tb));
                if near > t0 {
                    t0 = near;
                    axis = a;
                }
                t1 = t1.min(far);
            }
            if t0 > t1 || t0 <= 1e-9 {
                return None;
            }
            let mut normal = Vector3::zeros();
            normal[axis] = 1.0;
            let p = eye + dir * t0;
            let colour = if checker && ((p.x / 0.05).floor() + (p.y / 0.05).floor()) as i64 % 2 == 0
            {
                rgb.map(|c| c * 0.8)
            } else {
                rgb
            };
            Some((t0, normal, colour))
        }
    }
}

fn plane_hit(origin: f64, dir: f64, at: f64) -> Option<f64> {
    if dir.abs() < 1e-15 {
        return None;
    }
    let t = (at - origin) / dir;
    (t > 1e-9).then_some(t)
}

/// RLBench's four static cameras ([`rlbench_camera_rig`]) as cameras, converted from their
/// PyRep calibration by [`Camera::from_pyrep`] as real RLBench data is.
pub fn rlbench_like_cameras(size: usize) -> Result<Vec<(&'static str, Camera)>, GeomError> {
    rlbench_camera_rig(size)?
        .into_iter()
        .map(|(name, c)| Ok((name, c.camera(size, size)?)))
        .collect()
}

/// The scene seen by the four cameras at `size` px, back-projected into one world cloud
/// (`4 * size^2` points less the rays that hit nothing; at 128 px, about 65k points).
pub fn tabletop_cloud(seed: u64, size: usize) -> Result<PointCloud<World>, GeomError> {
    let scene = TabletopScene::new(seed);
    let mut cloud = PointCloud::with_capacity(4 * size * size);
    for (name, cam) in rlbench_like_cameras(size)? {
        let frame = scene.render(name, &cam);
        cloud.extend(&cam.depth_to_points(&frame.depth, &frame.rgb)?);
    }
    cloud.drop_non_finite();
    Ok(cloud)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_is_seen_at_its_height_and_cloud_is_deterministic() {
        let cams = rlbench_like_cameras(64).unwrap();
        let scene = TabletopScene::new(1);
        let (name, cam) = cams[0];
        let frame = scene.render(name, &cam);
        // The image centre looks at the target on the table top (unless an object is there).
        let cloud = cam.depth_to_points(&frame.depth, &frame.rgb).unwrap();
        let near_table = cloud
            .xyz()
            .iter()
            .filter(|p| (p[2] as f64 - TABLE_TOP_Z).abs() < 1e-4)
            .count();
        assert!(
            near_table > 64 * 64 / 4,
            "{near_table} points on the table top"
        );
        let a = tabletop_cloud(3, 32).unwrap();
        let b = tabletop_cloud(3, 32).unwrap();
        assert_eq!(a, b);
        assert_ne!(a, tabletop_cloud(4, 32).unwrap());
        assert_eq!(
            a.len(),
            4 * 32 * 32,
            "every ray hits the floor, a wall or the table"
        );
    }
}
