//! The NumPy peer of `tvve bench render` must do the same job as the Rust renderer, value for
//! value; otherwise the benchmark ratio means nothing. Needs python3 with numpy: skipped (with a
//! note) where they are missing, required when CI=true.

use std::process::Command;

use tvve_geom::{
    Cube, LookAtParams, PointCloud, Projection, SceneBounds, Similarity, cube_cameras,
};
use tvve_render::numpy_peer::run_numpy_peer;
use tvve_render::scene::tabletop_cloud;
use tvve_render::{RenderOptions, Renderer};

fn numpy_available() -> bool {
    Command::new("python3")
        .args(["-c", "import numpy"])
        .output()
        .is_ok_and(|o| o.status.success())
}

#[test]
fn numpy_peer_renders_the_same_images() {
    if !numpy_available() {
        assert!(
            std::env::var("CI").is_err(),
            "CI must install python3 + numpy (see .ci/run)"
        );
        eprintln!("skipped: python3 with numpy not found");
        return;
    }
    let world = tabletop_cloud(2, 64).unwrap();
    let cloud: PointCloud<Cube> =
        Similarity::place_in_cube(&SceneBounds::RLBENCH).apply_cloud(&world);
    let size = 96;
    let mut cams = cube_cameras(size).unwrap();
    cams.push(
        LookAtParams {
            theta: 1.0,
            phi: 0.3,
            r: 1.1,
            theta_up: 0.2,
            phi_up: 0.0,
        }
        .camera(Projection::Orthographic { half_width: 1.0 }, size)
        .unwrap(),
    );
    // The peer always splats RVT-2's plus shape (1.344 px, its value at 224 px).
    let plus = RenderOptions {
        splat_radius_px: 1.344,
    };
    let images = Renderer::new(plus).render(&cloud, &cams).unwrap();
    let peer = run_numpy_peer("python3", &cloud, &cams, 1, 0).unwrap();
    let ours = images.data();
    assert_eq!(ours.len(), peer.images.len());
    let differing = ours
        .iter()
        .zip(&peer.images)
        .filter(|(a, b)| (*a - *b).abs() > 1e-5)
        .count();
    assert_eq!(differing, 0, "{differing} of {} values differ", ours.len());
    assert!(peer.ms_median > 0.0 && !peer.numpy_version.is_empty());
    assert!(
        images.covered_pixels(0) > size * size / 4,
        "the tabletop fills the top view"
    );
}
