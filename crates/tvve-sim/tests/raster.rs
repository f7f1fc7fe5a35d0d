//! End-to-end tests of the camera renderer: depth that back-projects onto the true surface,
//! silhouettes, occlusion, near-plane clipping, determinism and shading.

use nalgebra::Vector3;
use tvve_geom::{Camera, Pose, Projection, Quaternion, look_at, rlbench_camera_rig};
use tvve_sim::raster::{
    DrawItem, Lighting, Material, Mesh, RasterError, Rasteriser, RgbdImage, Texture,
};

const TABLE_Z: f64 = 0.752;

fn at(x: f64, y: f64, z: f64) -> Pose {
    Pose {
        rotation: Quaternion::IDENTITY,
        translation: Vector3::new(x, y, z),
    }
}

fn camera(eye: [f64; 3], target: [f64; 3], size: usize) -> Camera {
    let pose = look_at(eye.into(), target.into(), Vector3::z()).unwrap();
    Camera::new(
        pose,
        Projection::Perspective { fov_y_deg: 60.0 },
        size,
        size,
    )
    .unwrap()
}

fn item<'a>(mesh: &'a Mesh, pose: Pose, material: &'a Material, id: u32) -> DrawItem<'a> {
    DrawItem {
        mesh,
        pose,
        material,
        object_id: id,
    }
}

fn render(cam: &Camera, near: f32, far: f32, items: &[DrawItem], light: &Lighting) -> RgbdImage {
    let mut img = RgbdImage::default();
    Rasteriser::new().render(cam, near, far, items, light, &mut img);
    assert_eq!((img.width, img.height), (cam.width(), cam.height()));
    img
}

#[test]
fn table_plane_back_projects_onto_the_table_in_every_rlbench_camera() {
    let plane = Mesh::plane(3.0, 3.0);
    let mat = Material {
        base: [0.6, 0.4, 0.3],
        alt: [0.3, 0.2, 0.1],
        texture: Texture::Checker { size: 0.1 },
    };
    let items = [item(&plane, at(0.0, 0.0, TABLE_Z), &mat, 1)];
    for (name, calib) in rlbench_camera_rig(128).unwrap() {
        let cam = calib.camera(128, 128).unwrap();
        let img = render(&cam, 0.01, calib.far as f32, &items, &Lighting::default());
        let mut cloud = cam.depth_to_points(&img.depth, &img.rgb).unwrap();
        let dropped = cloud.drop_non_finite();
        assert!(
            cloud.len() > 128 * 128 * 3 / 4,
            "{name}: only {} points",
            cloud.len()
        );
        assert_eq!(dropped, img.mask.iter().filter(|&&m| m == 0).count());
        for p in cloud.xyz() {
            let dz = (p[2] as f64 - TABLE_Z).abs();
            assert!(dz < 2e-3, "{name}: point {p:?} is {dz} m off the table");
        }
    }
}

#[test]
fn cuboid_mask_matches_its_projected_corners() {
    let cam = camera([2.0, 1.5, 1.8], [0.1, -0.1, 0.3], 96);
    let half = [0.5f32; 3];
    let cube = Mesh::cuboid(half);
    let mat = Material::solid([0.8, 0.2, 0.2]);
    let pose = Pose {
        rotation: Quaternion::from_axis_angle(Vector3::new(0.3, -0.5, 1.0), 0.7),
        translation: Vector3::new(0.1, -0.1, 0.3),
    };
    let img = render(
        &cam,
        0.05,
        10.0,
        &[item(&cube, pose, &mat, 7)],
        &Lighting::default(),
    );
    let (mut lo, mut hi) = ([f64::MAX; 2], [f64::MIN; 2]);
    for k in 0..8 {
        let s = |bit: usize| if k & (1 << bit) != 0 { 0.5 } else { -0.5 };
        let ip = cam
            .project(pose.transform_point(Vector3::new(s(0), s(1), s(2))))
            .unwrap();
        lo = [lo[0].min(ip.u), lo[1].min(ip.v)];
        hi = [hi[0].max(ip.u), hi[1].max(ip.v)];
    }
    assert!(lo[0] > 0.0 && lo[1] > 0.0 && hi[0] < 96.0 && hi[1] < 96.0);
    let (mut mlo, mut mhi) = ([usize::MAX; 2], [0usize; 2]);
    for (i, &m) in img.mask.iter().enumerate() {
        assert!(m == 0 || m == 7);
        if m == 7 {
            let (r, c) = (i / 96, i % 96);
            mlo = [mlo[0].min(c), mlo[1].min(r)];
            mhi = [mhi[0].max(c), mhi[1].max(r)];
            assert!(img.depth[i].is_finite());
        } else {
            assert!(img.depth[i].is_nan());
            assert_eq!(&img.rgb[3 * i..3 * i + 3], &[0, 0, 0]);
        }
    }
    for k in 0..2 {
        assert!(
            (mlo[k] as f64 - lo[k].floor()).abs() <= 1.0,
            "{k}: {mlo:?} vs {lo:?}"
        );
        assert!(
            (mhi[k] as f64 - hi[k].floor()).abs() <= 1.0,
            "{k}: {mhi:?} vs {hi:?}"
        );
    }
}

#[test]
fn nearer_box_occludes_with_exact_depth_in_either_order() {
    let cam = camera([0.0, 0.0, 1.0], [1.0, 0.0, 1.0], 64);
    let (small, big) = (Mesh::cuboid([0.1; 3]), Mesh::cuboid([0.3; 3]));
    let (red, blue) = (
        Material::solid([1.0, 0.0, 0.0]),
        Material::solid([0.0, 0.0, 1.0]),
    );
    let front = item(&small, at(1.0, 0.0, 1.0), &red, 1);
    let back = item(&big, at(2.0, 0.0, 1.0), &blue, 2);
    for items in [[front, back], [back, front]] {
        let img = render(&cam, 0.01, 10.0, &items, &Lighting::default());
        let centre = 32 * 64 + 32;
        assert_eq!(img.mask[centre], 1);
        // The front face x = 0.9 is perpendicular to the optical axis: depth 0.9 everywhere.
        assert!(
            (img.depth[centre] - 0.9).abs() < 1e-3,
            "{}",
            img.depth[centre]
        );
        assert!(img.rgb[3 * centre] > 0 && img.rgb[3 * centre + 2] == 0);
        let back_px = img.mask.iter().filter(|&&m| m == 2).count();
        assert!(back_px > 100, "the back box shows around the front one");
        for (m, d) in img.mask.iter().zip(&img.depth) {
            if *m == 2 {
                assert!((d - 1.7).abs() < 1e-3);
            }
        }
    }
}

#[test]
fn floor_through_the_near_plane_is_clipped_without_artefacts() {
    // The camera looks along +x, 0.1 m above a floor that extends far behind it.
    let cam = camera([0.0, 0.0, 1.0], [1.0, 0.0, 1.0], 64);
    let (near, far) = (0.3f32, 4.0f32);
    let floor = Mesh::plane(5.0, 5.0);
    let mat = Material::solid([0.5; 3]);
    let img = render(
        &cam,
        near,
        far,
        &[item(&floor, at(0.0, 0.0, 0.9), &mat, 3)],
        &Lighting::default(),
    );
    let (_, _, ay, by) = cam.pixel_affine();
    for r in 0..64 {
        let t = (r as f64 + 0.5 - by) / ay;
        // Camera y points down: the floor is at y = 0.1, depth 0.1 / t.
        let expect = if t > 0.0 { 0.1 / t } else { f64::INFINITY };
        for c in 0..64 {
            let d = img.depth[r * 64 + c];
            if d.is_finite() {
                assert!(d >= near && d <= far, "row {r}: depth {d}");
                assert!(
                    (d as f64 - expect).abs() < 1e-4 * expect,
                    "row {r}: {d} vs {expect}"
                );
                assert_eq!(img.mask[r * 64 + c], 3);
            } else {
                assert!(d.is_nan());
                let inside = expect > near as f64 * 1.02 && expect < far as f64 * 0.98;
                assert!(!inside, "hole at row {r} col {c} (expected depth {expect})");
            }
        }
    }
    assert!(img.depth.iter().filter(|d| d.is_finite()).count() > 64 * 15);
}

fn scene_meshes() -> Vec<(Mesh, Material)> {
    let noise = Texture::Noise {
        scale: 0.05,
        seed: 3,
    };
    let m = |base, texture| Material {
        base,
        alt: [0.1, 0.9, 0.3],
        texture,
    };
    vec![
        (
            Mesh::plane(2.0, 2.0),
            m([0.7, 0.6, 0.5], Texture::Checker { size: 0.1 }),
        ),
        (Mesh::sphere(0.15, 10, 16), m([0.9, 0.1, 0.1], noise)),
        (Mesh::capsule(0.05, 0.2, 4, 12), m([0.9; 3], Texture::Solid)),
        (
            Mesh::cylinder(0.1, 0.1, 20),
            m(
                [0.2, 0.2, 0.9],
                Texture::Stripes {
                    width: 0.03,
                    axis: 2,
                },
            ),
        ),
        (Mesh::cuboid([0.1, 0.05, 0.2]), m([0.9, 0.8, 0.1], noise)),
    ]
}

#[test]
fn renders_are_bit_for_bit_deterministic() {
    let meshes = scene_meshes();
    let poses = [
        at(0.2, 0.0, TABLE_Z),
        at(0.3, 0.2, TABLE_Z + 0.15),
        Pose {
            rotation: Quaternion::from_axis_angle(Vector3::new(1.0, 1.0, 0.0), 0.9),
            translation: Vector3::new(0.1, -0.1, 1.0),
        },
        at(0.0, 0.25, TABLE_Z + 0.1),
        at(0.4, -0.25, TABLE_Z + 0.2),
    ];
    let items: Vec<_> = meshes
        .iter()
        .zip(poses)
        .enumerate()
        .map(|(i, ((mesh, mat), pose))| item(mesh, pose, mat, i as u32 + 1))
        .collect();
    let mut raster = Rasteriser::new();
    for (name, calib) in rlbench_camera_rig(64).unwrap() {
        let cam = calib.camera(64, 64).unwrap();
        let (near, far) = (calib.near as f32, calib.far as f32);
        let a = render(&cam, near, far, &items, &Lighting::default());
        let mut b = RgbdImage::new(3, 5);
        raster.render(&cam, near, far, &items, &Lighting::default(), &mut b);
        raster.render(&cam, near, far, &items, &Lighting::default(), &mut b);
        assert_eq!(a.rgb, b.rgb, "{name}");
        assert_eq!(a.mask, b.mask, "{name}");
        let bits = |img: &RgbdImage| img.depth.iter().map(|d| d.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&a), bits(&b), "{name}");
        let ids: std::collections::BTreeSet<_> = a.mask.iter().copied().collect();
        assert!(ids.len() >= 4, "{name}: sees {ids:?}");
    }
}

#[test]
fn faces_towards_the_light_are_brighter_and_faces_away_show_ambient() {
    let cam = camera([2.0, 0.0, 2.0], [0.0, 0.0, 0.0], 64);
    let cube = Mesh::cuboid([0.5; 3]);
    let grey = Material::solid([0.5; 3]);
    let light = Lighting {
        direction: [-1.0, 0.0, 1.0],
        colour: [1.0; 3],
        ambient: 0.35,
    };
    let img = render(
        &cam,
        0.01,
        10.0,
        &[item(&cube, at(0.0, 0.0, 0.0), &grey, 1)],
        &light,
    );
    let px = |p: [f64; 3]| cam.pixel_of(p.into()).unwrap();
    let (top, side) = (px([0.0, 0.0, 0.5]), px([0.5, 0.0, 0.0]));
    let rgb = |(r, c): (usize, usize)| img.rgb[3 * (r * 64 + c)];
    let expect_top = (0.5 * (std::f32::consts::FRAC_1_SQRT_2 + 0.35) * 255.0).round() as i32;
    let expect_side = (0.5f32 * 0.35 * 255.0).round() as i32;
    assert!(
        (rgb(top) as i32 - expect_top).abs() <= 1,
        "top {}",
        rgb(top)
    );
    assert!(
        (rgb(side) as i32 - expect_side).abs() <= 1,
        "side {}",
        rgb(side)
    );
}

#[test]
fn the_inside_of_a_closed_box_or_sphere_renders_every_pixel_lit_from_inside() {
    // A cabinet / room seen from inside: no face is culled, no crack along shared edges, and the
    // floor (outward normal -z) is lit by a light from above as seen from inside.
    let cam = camera([0.0, 0.0, 0.0], [1.0, 0.3, -0.6], 48);
    let room = Mesh::cuboid([1.0, 1.0, 1.0]);
    let ball = Mesh::sphere(1.0, 12, 20);
    let white = Material::solid([1.0; 3]);
    let light = Lighting {
        direction: [0.0, 0.0, 1.0],
        colour: [1.0; 3],
        ambient: 0.2,
    };
    for mesh in [&room, &ball] {
        let img = render(
            &cam,
            0.01,
            10.0,
            &[item(mesh, at(0.0, 0.0, 0.0), &white, 5)],
            &light,
        );
        assert!(img.mask.iter().all(|&m| m == 5));
        assert!(img.depth.iter().all(|d| d.is_finite() && *d > 0.0));
    }
    let img = render(
        &cam,
        0.01,
        10.0,
        &[item(&room, at(0.0, 0.0, 0.0), &white, 5)],
        &light,
    );
    let (r, c) = cam.pixel_of(Vector3::new(0.8, 0.25, -1.0)).unwrap();
    assert_eq!(
        img.rgb[3 * (r * 48 + c)],
        255,
        "the floor faces the light from inside"
    );
}

#[test]
fn orthographic_cameras_and_bad_planes_are_refused() {
    let ortho = Camera::new(
        Pose::IDENTITY,
        Projection::Orthographic { half_width: 1.0 },
        8,
        8,
    )
    .unwrap();
    let cube = Mesh::cuboid([0.1; 3]);
    let mat = Material::solid([1.0; 3]);
    let items = [item(&cube, at(0.0, 0.0, 1.0), &mat, 1)];
    let mut raster = Rasteriser::new();
    let mut img = RgbdImage::default();
    let err = raster.try_render(&ortho, 0.1, 5.0, &items, &Lighting::default(), &mut img);
    assert_eq!(err, Err(RasterError::Orthographic));
    raster.render(&ortho, 0.1, 5.0, &items, &Lighting::default(), &mut img);
    assert_eq!((img.width, img.height, img.mask.len()), (8, 8, 64));
    assert!(img.depth.iter().all(|d| d.is_nan()) && img.mask.iter().all(|&m| m == 0));
    let cam = camera([0.0, 0.0, 0.0], [0.0, 0.0, 1.0], 8);
    let err = raster.try_render(&cam, 0.0, 5.0, &items, &Lighting::default(), &mut img);
    assert!(matches!(err, Err(RasterError::Planes { .. })));
    let mut broken = cube.clone();
    broken.triangles.push([0, 1, 99]);
    let items = [item(&broken, at(0.0, 0.0, 1.0), &mat, 1)];
    let err = raster.try_render(&cam, 0.1, 5.0, &items, &Lighting::default(), &mut img);
    assert!(matches!(err, Err(RasterError::BadMesh { item: 0, .. })));
}
