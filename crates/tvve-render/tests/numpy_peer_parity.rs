//! The NumPy peer of `tvve bench render` (`benches/peers/numpy_render.py`) must do the same job
//! as the Rust renderer, value for value; otherwise the benchmark ratio means nothing. Needs
//! python3 with numpy: skipped (with a note) where they are missing, required when CI=true.

use std::process::Command;

use tvve_geom::{
    Cube, LookAtParams, PointCloud, Projection, SceneBounds, Similarity, cube_cameras,
};
use tvve_render::scene::tabletop_cloud;
use tvve_render::{RenderOptions, Renderer, peer_camera_layout};

fn numpy_available() -> bool {
    Command::new("python3")
        .args(["-c", "import numpy"])
        .output()
        .is_ok_and(|o| o.status.success())
}

fn bytes(v: &[f32]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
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

    let dir = std::env::temp_dir().join(format!("tvve-peer-parity-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let flat: Vec<f32> = cloud
        .xyz()
        .iter()
        .zip(cloud.rgb())
        .flat_map(|(p, c)| p.iter().chain(c).copied())
        .collect();
    std::fs::write(dir.join("cloud.f32"), bytes(&flat)).unwrap();
    let cam_flat: Vec<f32> = cams.iter().flat_map(peer_camera_layout).collect();
    std::fs::write(dir.join("cams.f32"), bytes(&cam_flat)).unwrap();
    let script = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../benches/peers/numpy_render.py"
    );
    let out = Command::new("python3")
        .arg(script)
        .arg("--cloud")
        .arg(dir.join("cloud.f32"))
        .arg("--cameras")
        .arg(dir.join("cams.f32"))
        .arg("--out")
        .arg(dir.join("out.f32"))
        .args([
            "--size",
            &size.to_string(),
            "--repeats",
            "1",
            "--warmup",
            "0",
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let theirs: Vec<f32> = std::fs::read(dir.join("out.f32"))
        .unwrap()
        .chunks_exact(4)
        .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect();
    std::fs::remove_dir_all(&dir).unwrap();
    let ours = images.data();
    assert_eq!(ours.len(), theirs.len());
    let differing = ours
        .iter()
        .zip(&theirs)
        .filter(|(a, b)| (*a - *b).abs() > 1e-5)
        .count();
    if differing > 0 {
        let n = size * size;
        for (k, (a, b)) in ours.chunks(n).zip(theirs.chunks(n)).enumerate() {
            let d = a
                .iter()
                .zip(b)
                .filter(|(x, y)| (*x - *y).abs() > 1e-5)
                .count();
            if let Some(i) = (0..n).find(|&i| (a[i] - b[i]).abs() > 1e-5) {
                eprintln!(
                    "view {} channel {}: {d} differ, first at {i}: {} vs {}",
                    k / 10,
                    k % 10,
                    a[i],
                    b[i]
                );
            }
        }
    }
    assert_eq!(differing, 0, "{differing} of {} values differ", ours.len());
    assert!(
        images.covered_pixels(0) > size * size / 4,
        "the tabletop fills the top view"
    );
}
