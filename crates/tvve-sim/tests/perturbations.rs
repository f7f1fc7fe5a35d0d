//! Each perturbation factor changes what it should and nothing else.

use tvve_sim::task::task_by_name;
use tvve_sim::{
    DISTRACTOR_AREA, Env, EnvOptions, Perturbation, SimFrame, TABLE_TOP_Z, record_expert,
};

fn frame(perturbations: Vec<Perturbation>, seed: u64) -> (Env, SimFrame) {
    let mut env = Env::new(
        task_by_name("pick_and_lift").unwrap(),
        seed,
        0,
        EnvOptions {
            image_size: 64,
            perturbations,
            ..EnvOptions::default()
        },
    )
    .unwrap();
    let f = env.observe().unwrap();
    (env, f)
}

#[test]
fn light_colour_changes_rgb_only() {
    let (_, plain) = frame(vec![], 3);
    let (_, lit) = frame(vec![Perturbation::LightColor], 3);
    for ((name, a), (_, b)) in plain.images.iter().zip(&lit.images) {
        assert_ne!(a.rgb, b.rgb, "{name}");
        assert_eq!(a.mask, b.mask, "{name}");
        assert!(
            a.depth
                .iter()
                .zip(&b.depth)
                .all(|(x, y)| x.to_bits() == y.to_bits()),
            "{name}"
        );
    }
}

#[test]
fn table_colour_and_texture_change_table_pixels_only() {
    let (_, plain) = frame(vec![], 4);
    for factor in [
        Perturbation::TableColor,
        Perturbation::TableTexture,
        Perturbation::BackgroundTexture,
    ] {
        let (_, changed) = frame(vec![factor], 4);
        let (a, b) = (&plain.images[0].1, &changed.images[0].1);
        assert_eq!(a.mask, b.mask);
        let target_id = if factor == Perturbation::BackgroundTexture {
            3
        } else {
            2
        };
        let mut changed_target = 0;
        for (i, m) in a.mask.iter().enumerate() {
            let same = a.rgb[3 * i..3 * i + 3] == b.rgb[3 * i..3 * i + 3];
            if *m == target_id {
                changed_target += usize::from(!same);
            } else {
                assert!(same, "{factor:?} changed pixel {i} of object {m}");
            }
        }
        assert!(
            changed_target > 100,
            "{factor:?} changed only {changed_target} pixels"
        );
    }
}

#[test]
fn camera_pose_moves_the_static_cameras_within_bounds_and_not_the_wrist() {
    let (_, plain) = frame(vec![], 5);
    let (_, moved) = frame(vec![Perturbation::CameraPose], 5);
    for name in [
        "front",
        "left_shoulder",
        "right_shoulder",
        "overhead",
        "wrist",
    ] {
        let (a, b) = (
            &plain.observation.cameras[name].extrinsics,
            &moved.observation.cameras[name].extrinsics,
        );
        let dp = (b.fixed_view::<3, 1>(0, 3) - a.fixed_view::<3, 1>(0, 3))
            .abs()
            .max();
        let rot = a.fixed_view::<3, 3>(0, 0).transpose() * b.fixed_view::<3, 3>(0, 0);
        let angle = ((rot.trace() - 1.0) / 2.0).clamp(-1.0, 1.0).acos();
        if matches!(name, "overhead" | "wrist") {
            assert_eq!(a, b, "{name} must not move");
        } else {
            assert!(dp > 0.0 && dp <= 0.1 + 1e-9, "{name}: moved {dp} m");
            assert!(
                angle > 0.0 && angle <= 0.05 * 3f64.sqrt() + 1e-9,
                "{name}: turned {angle} rad"
            );
        }
    }
}

#[test]
fn distractors_add_two_objects_in_the_spawn_area_clear_of_the_rest() {
    for seed in 0..10 {
        let (plain, _) = frame(vec![], seed);
        let (env, _) = frame(vec![Perturbation::Distractor], seed);
        assert_eq!(
            env.world.objects.len(),
            plain.world.objects.len() + 2,
            "seed {seed}"
        );
        let n = env.world.objects.len();
        for i in n - 2..n {
            let p = env.world.object_pose(i).translation;
            let ((x0, x1), (y0, y1)) = DISTRACTOR_AREA;
            assert!(p.x >= x0 && p.x <= x1 && p.y >= y0 && p.y <= y1 && p.z > TABLE_TOP_Z);
            for j in 0..n {
                let q = env.world.object_pose(j).translation;
                if i != j {
                    assert!(
                        ((p.x - q.x).powi(2) + (p.y - q.y).powi(2)).sqrt() >= 0.11,
                        "seed {seed}: {i} too close to {j}"
                    );
                }
            }
        }
    }
}

#[test]
fn factors_are_seeded_independently_and_experts_still_succeed() {
    // Adding a factor does not change what another factor drew.
    let (_, light) = frame(vec![Perturbation::LightColor], 6);
    let (_, both) = frame(vec![Perturbation::TableColor, Perturbation::LightColor], 6);
    let wall = |f: &SimFrame| {
        let img = &f.images[0].1;
        img.mask
            .iter()
            .position(|&m| m == 3)
            .map(|i| img.rgb[3 * i..3 * i + 3].to_vec())
    };
    assert_eq!(
        wall(&light),
        wall(&both),
        "the light colour is the same with or without table_color"
    );
    let mut ok = 0;
    for seed in 0..20 {
        for task in ["reach_target", "pick_and_lift", "open_drawer"] {
            let opts = EnvOptions {
                perturbations: Perturbation::ALL.to_vec(),
                ..EnvOptions::blind()
            };
            ok += usize::from(
                record_expert(task_by_name(task).unwrap(), seed, seed as usize % 3, opts)
                    .is_ok_and(|r| r.success),
            );
        }
    }
    assert!(ok >= 57, "experts under every perturbation: {ok}/60");
}

#[test]
fn occlusion_hides_the_key_object_from_the_front_camera_only() {
    let key_pixels = |f: &SimFrame, cam: usize, id: u32| {
        f.images[cam].1.mask.iter().filter(|&&m| m == id).count()
    };
    for seed in 0..5 {
        let (env, plain) = frame(vec![], seed);
        let (_, hidden) = frame(vec![Perturbation::Occlusion], seed);
        let block = env.world.find("block").unwrap();
        let id = env.world.objects[block].mask_id;
        let names: Vec<&str> = plain.images.iter().map(|(n, _)| *n).collect();
        let (front, overhead) = (
            names.iter().position(|n| *n == "front").unwrap(),
            names.iter().position(|n| *n == "overhead").unwrap(),
        );
        let (before, after) = (
            key_pixels(&plain, front, id),
            key_pixels(&hidden, front, id),
        );
        assert!(
            before > 10,
            "seed {seed}: the block is visible from the front ({before} px)"
        );
        assert!(
            after * 4 <= before,
            "seed {seed}: the front camera still sees {after} of {before} px"
        );
        assert_eq!(
            key_pixels(&plain, overhead, id),
            key_pixels(&hidden, overhead, id),
            "seed {seed}: the overhead view is untouched"
        );
    }
}
