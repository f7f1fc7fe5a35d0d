//! Ground-truth heatmaps and the heatmaps -> 3D point search, against the dense oracle.

use nalgebra::Vector3;
use tvve_geom::{Camera, CubeView, LookAtParams, Projection, SeededRng, cube_cameras};
use tvve_render::{
    GT_SIGMA_PX, GtHeatmap, RenderError, gt_heatmaps, most_likely_point, most_likely_point_dense,
};

#[test]
fn gt_heatmap_is_a_normalised_truncated_gaussian_at_the_projection() {
    let cams = cube_cameras(224).unwrap();
    let p = Vector3::new(0.1, -0.3, 0.27);
    let maps = gt_heatmaps(p, &cams, GT_SIGMA_PX).unwrap();
    for (map, cam) in maps.iter().zip(&cams) {
        let GtHeatmap::Visible { map, uv } = map else {
            panic!("visible")
        };
        let sum: f64 = map.iter().map(|&v| v as f64).sum();
        assert!((sum - 1.0).abs() < 1e-5);
        let (row, col) = cam.pixel_of(p).unwrap();
        let argmax = map
            .iter()
            .enumerate()
            .max_by(|a, b| a.1.total_cmp(b.1))
            .unwrap()
            .0;
        assert_eq!(
            argmax,
            row * 224 + col,
            "peak at the pixel the point renders into"
        );
        for (i, &v) in map.iter().enumerate() {
            let (r, c) = ((i / 224) as f64 + 0.5, (i % 224) as f64 + 0.5);
            let d = ((c - uv.0).powi(2) + (r - uv.1).powi(2)).sqrt();
            if d > 3.0 * 1.5 + 1e-9 {
                assert_eq!(v, 0.0, "zero beyond 3 sigma");
            } else {
                assert!(v > 0.0);
            }
        }
    }
}

#[test]
fn a_point_outside_a_view_is_not_visible_there() {
    let cams = cube_cameras(224).unwrap();
    // y = 0.7 is behind the right eye (y = 0.5); x = 1.5 is outside the top and right windows.
    let maps = gt_heatmaps(Vector3::new(0.0, 0.7, 0.0), &cams, 1.5).unwrap();
    assert!(maps[0].map().is_some() && maps[1].map().is_some());
    assert_eq!(maps[2], GtHeatmap::NotVisible);
    let maps = gt_heatmaps(Vector3::new(1.5, 0.0, 0.0), &cams, 1.5).unwrap();
    assert_eq!(maps[0], GtHeatmap::NotVisible);
    assert!(gt_heatmaps(Vector3::zeros(), &cams, 0.0).is_err());
    assert!(gt_heatmaps(Vector3::new(f64::NAN, 0.0, 0.0), &cams, 1.5).is_err());
}

/// Heatmaps like a trained network's: a softmax-ish blob at the target plus distractor blobs
/// and background noise, per view.
fn noisy_heatmaps(target: Vector3<f64>, cams: &[Camera], rng: &mut SeededRng) -> Vec<Vec<f32>> {
    let distractor = Vector3::new(
        rng.uniform(-0.8, 0.8),
        rng.uniform(-0.8, 0.8),
        rng.uniform(-0.8, 0.8),
    );
    let sigma = rng.uniform(1.5, 6.0) as f32;
    let a = gt_heatmaps(target, cams, sigma).unwrap();
    let b = gt_heatmaps(distractor, cams, sigma * 2.0).unwrap();
    a.iter()
        .zip(&b)
        .zip(cams)
        .map(|((a, b), cam)| {
            let n = cam.width() * cam.height();
            (0..n)
                .map(|i| {
                    let va = a.map().map_or(0.0, |m| m[i]);
                    let vb = b.map().map_or(0.0, |m| m[i]) * 0.7;
                    va + vb + rng.uniform(0.0, 1e-4) as f32
                })
                .collect()
        })
        .collect()
}

fn cams_mixed(size: usize, seed: u64) -> Vec<Camera> {
    let mut cams = cube_cameras(size).unwrap();
    cams.push(
        LookAtParams {
            theta: 1.1,
            phi: 0.4 + seed as f64,
            r: 1.2,
            theta_up: 0.2,
            phi_up: 0.0,
        }
        .camera(Projection::Orthographic { half_width: 1.0 }, size)
        .unwrap(),
    );
    cams.push(
        LookAtParams {
            theta: 0.6,
            phi: 2.0 + seed as f64,
            r: 2.5,
            theta_up: 0.0,
            phi_up: 0.0,
        }
        .camera(Projection::Perspective { fov_y_deg: 60.0 }, size)
        .unwrap(),
    );
    cams
}

fn assert_agree(maps: &[Vec<f32>], cams: &[Camera], grid: usize, what: &str) {
    let refs: Vec<&[f32]> = maps.iter().map(|m| m.as_slice()).collect();
    let fast = most_likely_point(&refs, cams, grid).unwrap();
    let dense = most_likely_point_dense(&refs, cams, grid).unwrap();
    assert!(
        (fast.score - dense.score).abs() <= 1e-12 * dense.score.abs().max(1.0),
        "{what}: {fast:?} vs {dense:?}"
    );
    for a in 0..3 {
        assert!(
            fast.voxel[a].abs_diff(dense.voxel[a]) <= 1,
            "{what}: {fast:?} vs {dense:?}"
        );
    }
    assert!(
        fast.evaluated < dense.evaluated,
        "{what}: the search must visit fewer cells than voxels"
    );
}

#[test]
fn search_matches_the_dense_grid_on_random_inputs() {
    let mut rng = SeededRng::new(21);
    for seed in 0..12 {
        let size = [32, 40, 56][seed as usize % 3];
        let cams = if seed % 2 == 0 {
            cube_cameras(size).unwrap()
        } else {
            cams_mixed(size, seed)
        };
        let target = Vector3::new(
            rng.uniform(-0.9, 0.9),
            rng.uniform(-0.9, 0.9),
            rng.uniform(-0.9, 0.9),
        );
        let maps = noisy_heatmaps(target, &cams, &mut rng);
        assert_agree(&maps, &cams, size, &format!("seed {seed}"));
    }
    // Pure noise (no structure): still exact, just slower.
    let cams = cube_cameras(24).unwrap();
    let maps: Vec<Vec<f32>> = (0..3)
        .map(|_| (0..24 * 24).map(|_| rng.next_f64() as f32).collect())
        .collect();
    assert_agree(&maps, &cams, 24, "noise");
}

/// An untrained network's heatmaps: smooth and within ~10 % of uniform everywhere, where the
/// bound prunes little and most of the work is the voxel-by-voxel scoring of small cells.
#[test]
fn search_matches_the_dense_grid_on_near_flat_smooth_heatmaps() {
    let mut rng = SeededRng::new(8);
    for (seed, size) in [(0u64, 48usize), (1, 56)] {
        let cams = if seed == 0 {
            cube_cameras(size).unwrap()
        } else {
            cams_mixed(size, seed)
        };
        let maps: Vec<Vec<f32>> = cams
            .iter()
            .map(|_| {
                let (fu, fv, phase) = (
                    rng.uniform(1.0, 4.0),
                    rng.uniform(1.0, 4.0),
                    rng.uniform(0.0, 6.3),
                );
                (0..size * size)
                    .map(|i| {
                        let (u, v) = ((i % size) as f64 / size as f64, (i / size) as f64);
                        let v = v / size as f64;
                        let wave = (fu * u * 6.3 + phase).sin() * (fv * v * 6.3).cos();
                        (1.0 + 0.05 * wave + 0.01 * rng.next_f64()) as f32 / (size * size) as f32
                    })
                    .collect()
            })
            .collect();
        assert_agree(&maps, &cams, size, &format!("flat, seed {seed}"));
    }
}

#[test]
fn search_at_full_size_finds_the_gt_point_like_the_dense_grid() {
    let cams = cube_cameras(224).unwrap();
    let mut rng = SeededRng::new(5);
    let target = Vector3::new(0.31, -0.42, 0.13);
    let maps = noisy_heatmaps(target, &cams, &mut rng);
    assert_agree(&maps, &cams, 224, "224^3");
    let refs: Vec<&[f32]> = maps.iter().map(|m| m.as_slice()).collect();
    let fast = most_likely_point(&refs, &cams, 224).unwrap();
    assert!(
        (fast.point - target).norm() < 2.0 * 2.0 / 224.0,
        "{} vs {target}",
        fast.point
    );
}

#[test]
fn search_rejects_bad_heatmaps() {
    let cams = cube_cameras(8).unwrap();
    let good = vec![0.0f32; 64];
    let short = vec![0.0f32; 63];
    let mut nan = vec![0.0f32; 64];
    nan[9] = f32::NAN;
    assert!(matches!(
        most_likely_point(&[&good, &good, &short], &cams, 8),
        Err(RenderError::HeatmapSize { view: 2, .. })
    ));
    assert!(matches!(
        most_likely_point(&[&good, &nan, &good], &cams, 8),
        Err(RenderError::HeatmapNonFinite {
            view: 1,
            pixel: 9,
            ..
        })
    ));
    assert!(most_likely_point(&[&good, &good], &cams, 8).is_err());
    assert!(most_likely_point(&[&good, &good, &good], &cams, 0).is_err());
    assert_eq!(
        most_likely_point(&[], &[], 8).unwrap_err(),
        RenderError::NoViews
    );
    let _ = CubeView::Top;
}
