//! The renderer against analytic truths and a brute-force oracle.

use nalgebra::Vector3;
use tvve_geom::{
    Camera, Cube, CubeView, LookAtParams, PointCloud, Projection, SeededRng, cube_cameras,
};
use tvve_render::{FEATURE_CHANNELS, RenderError, RenderOptions, Renderer, channel};

fn cloud(points: &[[f32; 3]], colours: &[[f32; 3]]) -> PointCloud<Cube> {
    PointCloud::new(points.to_vec(), colours.to_vec()).unwrap()
}

fn no_splat() -> Renderer {
    Renderer::new(RenderOptions {
        splat_radius_px: 0.0,
    })
}

#[test]
fn a_point_on_each_axis_lands_where_the_cube_formulas_say() {
    let cams = cube_cameras(224).unwrap();
    for axis in 0..3 {
        let mut p = [0.0f32; 3];
        p[axis] = 0.4;
        let images = no_splat()
            .render(&cloud(&[p], &[[0.2, 0.4, 0.6]]), &cams)
            .unwrap();
        let (x, y, z) = (p[0] as f64, p[1] as f64, p[2] as f64);
        // (col, row) from the anchors' closed forms; right sees y = 0.4 < 0.5, in front.
        let expected = [
            (112.0 * x + 112.0, -112.0 * y + 112.0),
            (112.0 * y + 112.0, -112.0 * z + 112.0),
            (-112.0 * x + 112.0, -112.0 * z + 112.0),
        ];
        for (view, (u, v)) in expected.iter().enumerate() {
            let (row, col) = (v.floor() as usize, u.floor() as usize);
            assert_eq!(
                images.point_at(view, row, col),
                Some(0),
                "axis {axis} view {view}"
            );
            assert_eq!(images.covered_pixels(view), 1);
            assert_eq!(images.at(view, channel::G, row, col), 0.4);
            // xyz normalised by max |xyz| = 0.4.
            assert!((images.at(view, axis, row, col) - 1.0).abs() < 1e-6);
            // A single valid pixel: depth minus its own mean is 0; empty pixels are -1.
            assert_eq!(images.at(view, channel::DEPTH, row, col), 0.0);
            assert_eq!(images.at(view, channel::DEPTH, (row + 50) % 224, col), -1.0);
        }
    }
}

#[test]
fn points_behind_the_eye_are_culled_not_winning() {
    // RVT-2's CUDA z-buffer saturates negative depth to 0, so a point behind the "right" eye
    // (y > 0.5) wins the pixel. Here it is invisible, and the point in front shows.
    let cams = cube_cameras(224).unwrap();
    let c = cloud(
        &[[0.1, 0.7, 0.1], [0.1, 0.0, 0.1]],
        &[[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
    );
    let images = no_splat().render(&c, &cams).unwrap();
    let right = CubeView::Right.camera(224).unwrap();
    let (row, col) = right.pixel_of(Vector3::new(0.1, 0.0, 0.1)).unwrap();
    assert_eq!(images.point_at(2, row, col), Some(1));
    assert_eq!(images.covered_pixels(2), 1);
    // The top view sees both, at different pixels.
    assert_eq!(images.covered_pixels(0), 2);
}

#[test]
fn nearest_point_wins_and_equal_depth_goes_to_the_lower_index() {
    let cams = cube_cameras(224).unwrap();
    // Same (x, y): top view pixel shared; higher z is nearer to the top eye.
    let c = cloud(
        &[[0.3, 0.3, 0.1], [0.3, 0.3, 0.5], [0.3, 0.3, 0.5]],
        &[[0.0; 3], [0.5; 3], [1.0; 3]],
    );
    let images = no_splat().render(&c, &cams).unwrap();
    let (row, col) = CubeView::Top
        .camera(224)
        .unwrap()
        .pixel_of(Vector3::new(0.3, 0.3, 0.5))
        .unwrap();
    assert_eq!(images.point_at(0, row, col), Some(1));
}

#[test]
fn rvt2_splat_fills_a_plus_with_the_nearest_neighbour() {
    let cams = vec![CubeView::Top.camera(224).unwrap()];
    // Two points two pixels apart in x: the pixel between them takes the nearer (higher z) one.
    let px = 2.0 / 224.0;
    let base = -1.0 + 100.5 * px; // centre of column/row 50
    let c = cloud(
        &[[base, -base, 0.1], [base + 2.0 * px, -base, 0.6]],
        &[[1.0, 0.0, 0.0], [0.0, 0.0, 1.0]],
    );
    let images = Renderer::new(RenderOptions::rvt2(224))
        .render(&c, &cams)
        .unwrap();
    let top = &cams[0];
    let (r, c0) = top
        .pixel_of(Vector3::new(base as f64, -base as f64, 0.1))
        .unwrap();
    assert_eq!(images.point_at(0, r, c0), Some(0));
    assert_eq!(
        images.point_at(0, r, c0 + 1),
        Some(1),
        "shared neighbour goes to the nearer point"
    );
    assert_eq!(images.point_at(0, r, c0 + 2), Some(1));
    assert_eq!(images.point_at(0, r - 1, c0), Some(0));
    assert_eq!(images.point_at(0, r + 1, c0), Some(0));
    assert_eq!(
        images.point_at(0, r - 1, c0 - 1),
        None,
        "diagonals are outside the 1.344 px radius"
    );
    assert_eq!(
        images.covered_pixels(0),
        9,
        "two plus shapes sharing one pixel"
    );
}

#[test]
fn depth_channel_subtracts_the_mean_of_valid_pixels() {
    let cams = vec![CubeView::Top.camera(224).unwrap()];
    let c = cloud(&[[-0.5, 0.0, 0.2], [0.5, 0.0, 0.6]], &[[0.0; 3]; 2]);
    let images = no_splat().render(&c, &cams).unwrap();
    let top = &cams[0];
    let (r0, c0) = top.pixel_of(Vector3::new(-0.5, 0.0, 0.2)).unwrap();
    let (r1, c1) = top.pixel_of(Vector3::new(0.5, 0.0, 0.6)).unwrap();
    // depths 0.8 and 0.4, mean 0.6.
    assert!((images.at(0, channel::DEPTH, r0, c0) - 0.2).abs() < 1e-6);
    assert!((images.at(0, channel::DEPTH, r1, c1) + 0.2).abs() < 1e-6);
}

#[test]
fn pixel_location_channels_follow_linspace() {
    let cams = cube_cameras(8).unwrap();
    let images = no_splat()
        .render(&cloud(&[[0.0; 3]], &[[0.0; 3]]), &cams)
        .unwrap();
    for view in 0..3 {
        assert_eq!(images.at(view, channel::VIEW, 3, 3), -1.0 + view as f32);
        assert_eq!(images.at(view, channel::ROW, 0, 5), -1.0);
        assert_eq!(images.at(view, channel::ROW, 7, 5), 1.0);
        assert!((images.at(view, channel::COL, 2, 2) - (-1.0 + 4.0 / 7.0)).abs() < 1e-6);
    }
}

#[test]
fn look_at_with_the_top_eye_reproduces_the_top_cube_view() {
    let c = random_cloud(5_000, 3);
    let top = cube_cameras(64).unwrap()[0];
    let lookat = LookAtParams {
        theta: 0.0,
        phi: 0.0,
        r: 1.0,
        theta_up: std::f64::consts::FRAC_PI_2,
        phi_up: std::f64::consts::FRAC_PI_2,
    }
    .camera(Projection::Orthographic { half_width: 1.0 }, 64)
    .unwrap();
    let mut r = Renderer::new(RenderOptions::rvt2(64));
    let a = r.render(&c, &[top]).unwrap();
    let b = r.render(&c, &[lookat]).unwrap();
    assert_eq!(a, b);
}

#[test]
fn perspective_view_puts_points_where_the_camera_projects_them() {
    let cam = LookAtParams {
        theta: 1.0,
        phi: 0.5,
        r: 2.5,
        theta_up: 0.0,
        phi_up: 0.0,
    }
    .camera(Projection::Perspective { fov_y_deg: 50.0 }, 96)
    .unwrap();
    let c = random_cloud(300, 8);
    let images = no_splat().render(&c, &[cam]).unwrap();
    for row in 0..96 {
        for col in 0..96 {
            if let Some(i) = images.point_at(0, row, col) {
                let p = c.xyz()[i].map(|v| v as f64);
                assert_eq!(cam.pixel_of(Vector3::from(p)), Some((row, col)));
            }
        }
    }
    assert!(images.covered_pixels(0) > 250);
}

/// Brute force: for every pixel, look at every point.
fn oracle(c: &PointCloud<Cube>, cam: &Camera, radius: f32) -> Vec<Option<usize>> {
    let (w, h) = (cam.width(), cam.height());
    let mut best: Vec<Option<(f32, usize)>> = vec![None; w * h];
    for (i, p) in c.xyz().iter().enumerate() {
        let q = Vector3::from(p.map(|v| v as f64));
        let (Some((row, col)), Some(ip)) = (cam.pixel_of(q), cam.project(q)) else {
            continue;
        };
        let depth = ip.depth as f32;
        for r in 0..h {
            for cc in 0..w {
                let d2 = (r as f32 - row as f32).powi(2) + (cc as f32 - col as f32).powi(2);
                if (r, cc) != (row, col) && d2 >= radius * radius {
                    continue;
                }
                let slot = &mut best[r * w + cc];
                if slot.is_none_or(|(bd, bi)| depth < bd || (depth == bd && i < bi)) {
                    *slot = Some((depth, i));
                }
            }
        }
    }
    best.into_iter().map(|b| b.map(|(_, i)| i)).collect()
}

fn random_cloud(n: usize, seed: u64) -> PointCloud<Cube> {
    let mut rng = SeededRng::new(seed);
    let xyz = (0..n)
        .map(|_| [0; 3].map(|_: i32| rng.uniform(-1.0, 1.0) as f32))
        .collect();
    let rgb = (0..n)
        .map(|_| [0; 3].map(|_: i32| rng.next_f64() as f32))
        .collect();
    PointCloud::new(xyz, rgb).unwrap()
}

#[test]
fn matches_a_brute_force_oracle_on_random_clouds_and_views() {
    for seed in 0..4 {
        let c = random_cloud(400, seed);
        let mut cams = cube_cameras(24).unwrap();
        cams.push(
            LookAtParams {
                theta: 0.7,
                phi: 2.0 + seed as f64,
                r: 1.1,
                theta_up: 0.3,
                phi_up: 1.0,
            }
            .camera(Projection::Orthographic { half_width: 1.0 }, 24)
            .unwrap(),
        );
        cams.push(
            LookAtParams {
                theta: 2.0,
                phi: seed as f64,
                r: 2.0,
                theta_up: 0.0,
                phi_up: 0.0,
            }
            .camera(Projection::Perspective { fov_y_deg: 70.0 }, 24)
            .unwrap(),
        );
        for radius in [0.0, 1.344, 2.3] {
            let images = Renderer::new(RenderOptions {
                splat_radius_px: radius,
            })
            .render(&c, &cams)
            .unwrap();
            for (view, cam) in cams.iter().enumerate() {
                let expected = oracle(&c, cam, radius);
                for row in 0..24 {
                    for col in 0..24 {
                        assert_eq!(
                            images.point_at(view, row, col),
                            expected[row * 24 + col],
                            "seed {seed} r {radius} view {view} ({row},{col})"
                        );
                    }
                }
            }
        }
    }
}

#[test]
fn deterministic_reusable_and_batch_equals_single() {
    let a = random_cloud(3000, 1);
    let b = random_cloud(2000, 2);
    let cams = cube_cameras(48).unwrap();
    let mut r = Renderer::new(RenderOptions::rvt2(48));
    let ia = r.render(&a, &cams).unwrap();
    let ib = r.render(&b, &cams).unwrap();
    let mut reused = r.render(&a, &cams).unwrap();
    assert_eq!(ia, reused);
    r.render_into(&b, &cams, &mut reused).unwrap();
    assert_eq!(ib, reused);
    let batch =
        Renderer::render_batch(RenderOptions::rvt2(48), &[(&a, &cams), (&b, &cams)]).unwrap();
    assert_eq!(batch, vec![ia.clone(), ib]);
    assert_eq!(ia.data().len(), 3 * FEATURE_CHANNELS * 48 * 48);
}

#[test]
fn bad_input_is_a_typed_error() {
    let cams = cube_cameras(16).unwrap();
    let empty = PointCloud::<Cube>::default();
    assert_eq!(
        no_splat().render(&empty, &cams).unwrap_err(),
        RenderError::EmptyCloud
    );
    let one = cloud(&[[0.0; 3]], &[[0.0; 3]]);
    assert_eq!(
        no_splat().render(&one, &[]).unwrap_err(),
        RenderError::NoViews
    );
    let mixed = vec![cams[0], CubeView::Front.camera(32).unwrap()];
    assert!(matches!(
        no_splat().render(&one, &mixed),
        Err(RenderError::MixedSizes { view: 1, .. })
    ));
    // NaN points are dropped by the raster test, not rendered.
    let nan = cloud(&[[f32::NAN, 0.0, 0.0], [0.0; 3]], &[[0.0; 3]; 2]);
    let images = no_splat().render(&nan, &cams).unwrap();
    assert_eq!(images.covered_pixels(0), 1);
}
