use nalgebra::Vector3;
use std::time::Instant;
use tvve_geom::{Pose, Quaternion, SeededRng, rlbench_camera_rig};
use tvve_sim::raster::*;

fn main() {
    let mut rng = SeededRng::new(1);
    let mut meshes: Vec<(Mesh, Material, Pose)> = Vec::new();
    let at = |x: f64, y: f64, z: f64| Pose {
        rotation: Quaternion::IDENTITY,
        translation: Vector3::new(x, y, z),
    };
    meshes.push((
        Mesh::cuboid([0.9, 0.9, 0.376]),
        Material {
            base: [0.62, 0.45, 0.3],
            alt: [0.5, 0.36, 0.24],
            texture: Texture::Checker { size: 0.1 },
        },
        at(0.25, 0.0, 0.376),
    ));
    meshes.push((
        Mesh::plane(4.0, 4.0),
        Material::solid([0.35, 0.33, 0.32]),
        at(0.0, 0.0, 0.0),
    ));
    let s = std::f64::consts::FRAC_1_SQRT_2;
    meshes.push((
        Mesh::plane(1.5, 4.0),
        Material {
            base: [0.8, 0.8, 0.78],
            alt: [0.7, 0.7, 0.68],
            texture: Texture::Stripes {
                width: 0.2,
                axis: 1,
            },
        },
        Pose::from_position_xyzw([-1.2, 0.0, 1.5], [0.0, s, 0.0, s]).unwrap(),
    ));
    for i in 0..12 {
        let q = Quaternion::from_axis_angle(
            Vector3::new(
                rng.uniform(-1.0, 1.0),
                rng.uniform(-1.0, 1.0),
                rng.uniform(-1.0, 1.0),
            ),
            rng.uniform(0.0, 3.0),
        );
        let p = Pose {
            rotation: q,
            translation: Vector3::new(
                -0.3 + 0.05 * i as f64,
                0.1 * (i % 3) as f64,
                1.0 + 0.05 * i as f64,
            ),
        };
        meshes.push((
            Mesh::capsule(0.05, 0.1, 4, 12),
            Material::solid([0.92; 3]),
            p,
        ));
    }
    for i in 0..4 {
        meshes.push((
            Mesh::sphere(0.04, 10, 16),
            Material {
                base: [0.9, 0.1, 0.1],
                alt: [0.2, 0.1, 0.9],
                texture: Texture::Noise {
                    scale: 0.02,
                    seed: 5,
                },
            },
            at(0.1 * i as f64, -0.2, 0.8),
        ));
    }
    for i in 0..20 {
        meshes.push((
            Mesh::cuboid([0.03, 0.03, 0.03]),
            Material::solid([0.1, 0.8, 0.2]),
            at(0.4 - 0.04 * i as f64, 0.25 - 0.02 * i as f64, 0.782),
        ));
    }
    let items: Vec<DrawItem> = meshes
        .iter()
        .enumerate()
        .map(|(i, (m, mat, p))| DrawItem {
            mesh: m,
            pose: *p,
            material: mat,
            object_id: i as u32 + 1,
        })
        .collect();
    let tris: usize = meshes.iter().map(|m| m.0.triangle_count()).sum();
    println!("{} items, {} triangles", items.len(), tris);
    let rig = rlbench_camera_rig(128).unwrap();
    let cams: Vec<_> = rig
        .iter()
        .map(|(_, c)| (c.camera(128, 128).unwrap(), c.near as f32, c.far as f32))
        .collect();
    let mut r = Rasteriser::new();
    let mut imgs: Vec<RgbdImage> = (0..4).map(|_| RgbdImage::default()).collect();
    let light = Lighting::default();
    for _ in 0..20 {
        for (k, (c, n, f)) in cams.iter().enumerate() {
            r.render(c, *n, *f, &items, &light, &mut imgs[k]);
        }
    }
    let iters = 500;
    let t = Instant::now();
    for _ in 0..iters {
        for (k, (c, n, f)) in cams.iter().enumerate() {
            r.render(c, *n, *f, &items, &light, &mut imgs[k]);
        }
    }
    let dt = t.elapsed().as_secs_f64() / iters as f64;
    println!(
        "4 cameras: {:.3} ms per frame ({:.3} ms per camera)",
        dt * 1e3,
        dt * 1e3 / 4.0
    );
    for (k, img) in imgs.iter().enumerate() {
        let mut ppm = format!("P6 {} {} 255\n", img.width, img.height).into_bytes();
        ppm.extend_from_slice(&img.rgb);
        std::fs::write(format!("/tmp/raster_{k}.ppm"), ppm).unwrap();
        let mut dm = format!("P5 {} {} 255\n", img.width, img.height).into_bytes();
        dm.extend(img.depth.iter().map(|d| {
            if d.is_finite() {
                (d / 4.5 * 255.0) as u8
            } else {
                255
            }
        }));
        std::fs::write(format!("/tmp/raster_d{k}.pgm"), dm).unwrap();
    }
}
