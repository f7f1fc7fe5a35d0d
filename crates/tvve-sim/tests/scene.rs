//! The simulated scene against known truths: every camera's depth rebuilds the table plane,
//! objects rest on the table, invalid actions are typed errors, and a generated demo reads back
//! through `tvve-data` with the expert's keyframes.

use tvve_data::{Episode, episode_keyframes, write_episode};
use tvve_sim::task::task_by_name;
use tvve_sim::{Env, EnvOptions, InvalidAction, SimError, TABLE_TOP_Z, record_expert};

#[test]
fn every_camera_rebuilds_the_table_plane() {
    let mut env = Env::new(
        task_by_name("pick_and_lift").unwrap(),
        2,
        0,
        EnvOptions::default(),
    )
    .unwrap();
    let frame = env.observe().unwrap();
    assert_eq!(frame.images.len(), 5);
    for (name, img) in &frame.images {
        let calib = &frame.observation.cameras[*name];
        let camera = calib.camera(img.width, img.height).unwrap();
        let mut cloud = camera.depth_to_points(&img.depth, &img.rgb).unwrap();
        cloud.drop_non_finite();
        // Table pixels (mask id 2) lie on the table plane.
        // `drop_non_finite` keeps pixel order, so the finite-depth pixels' mask ids line up.
        let ids = img
            .mask
            .iter()
            .zip(&img.depth)
            .filter(|(_, d)| d.is_finite())
            .map(|(m, _)| *m);
        let table: Vec<f64> = cloud
            .xyz()
            .iter()
            .zip(ids)
            .filter(|(_, m)| *m == 2)
            .map(|(p, _)| p[2] as f64)
            .collect();
        if *name != "wrist" {
            assert!(table.len() > 2000, "{name}: {} table pixels", table.len());
        }
        assert!(
            table.iter().all(|z| (z - TABLE_TOP_Z).abs() < 0.002),
            "{name}: table plane off by more than 2 mm"
        );
    }
}

#[test]
fn objects_rest_on_the_table_and_survive_release() {
    let run = record_expert(
        task_by_name("pick_and_lift").unwrap(),
        4,
        2,
        EnvOptions::blind(),
    )
    .unwrap();
    assert!(run.success);
    // Release the block from the lifted pose: it falls back onto the table, not through it.
    let mut env = Env::new(
        task_by_name("pick_and_lift").unwrap(),
        4,
        2,
        EnvOptions::blind(),
    )
    .unwrap();
    for a in env.task().expert(&env.world) {
        env.step(&a).unwrap();
    }
    let mut open = env.world.tcp();
    open.translation.z -= 0.05;
    let q = open.rotation.to_xyzw();
    let t = open.translation;
    env.step(&[t.x, t.y, t.z, q[0], q[1], q[2], q[3], 1.0, 1.0])
        .unwrap();
    for _ in 0..60 {
        env.world.control_step().unwrap();
    }
    for (i, o) in env.world.objects.iter().enumerate() {
        let z = env.world.object_pose(i).translation.z;
        assert!(
            z > TABLE_TOP_Z && z < TABLE_TOP_Z + 0.05,
            "{} at z = {z}",
            o.spec.name
        );
    }
}

#[test]
fn invalid_actions_end_the_episode_with_typed_errors() {
    let mut env = Env::new(
        task_by_name("reach_target").unwrap(),
        0,
        0,
        EnvOptions::blind(),
    )
    .unwrap();
    let down = [1.0, 0.0, 0.0, 0.0];
    let act = |p: [f64; 3]| {
        [
            p[0], p[1], p[2], down[0], down[1], down[2], down[3], 1.0, 1.0,
        ]
    };
    let mut nan = act([0.2, 0.0, 1.0]);
    nan[1] = f64::NAN;
    assert!(matches!(
        env.step(&nan),
        Err(SimError::InvalidAction(InvalidAction::NonFinite {
            index: 1,
            ..
        }))
    ));
    assert!(matches!(
        env.step(&act([0.2, 0.0, 0.3])),
        Err(SimError::InvalidAction(InvalidAction::OutOfBounds { .. }))
    ));
    // Inside the bounds but out of the arm's reach (1 m in front of its base, at the table's far corner).
    assert!(matches!(
        env.step(&act([0.7, 0.5, 0.62])),
        Err(SimError::InvalidAction(InvalidAction::Unreachable(_)))
    ));
    // A valid action still works afterwards.
    assert!(env.step(&act([0.2, 0.0, 1.0])).is_ok());
}

#[test]
fn a_generated_demo_reads_back_with_the_experts_keyframes() {
    let run = record_expert(
        task_by_name("pick_and_lift").unwrap(),
        1,
        0,
        EnvOptions {
            image_size: 32,
            ..EnvOptions::default()
        },
    )
    .unwrap();
    let dir = std::env::temp_dir().join(format!("tvve-sim-demo-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    write_episode(&dir, &run.record).unwrap();
    let ep = Episode::open(&dir).unwrap();
    assert_eq!(ep.frames(), run.record.demo.observations.len());
    assert_eq!(ep.cameras.len(), 5);
    let keyframes = episode_keyframes(&ep);
    for end in &run.keyframe_ends {
        assert!(
            keyframes.iter().any(|k| k.abs_diff(*end) <= 1),
            "expert keyframe {end} not found in {keyframes:?}"
        );
    }
    // The recorded collision flag is the one of the motion in progress.
    let flags: Vec<bool> = ep
        .demo
        .observations
        .iter()
        .map(|o| o.ignore_collisions.unwrap())
        .collect();
    assert!(flags.contains(&true) && flags.contains(&false));
    let cloud = ep.point_cloud(0, &[]).unwrap();
    assert!(cloud.len() > 4 * 32 * 32 / 2);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_physics_blow_up_is_reported_not_ignored() {
    let mut env = Env::new(
        task_by_name("pick_and_lift").unwrap(),
        0,
        0,
        EnvOptions::blind(),
    )
    .unwrap();
    let block = env.world.find("block").unwrap();
    let body = env.world.objects[block].body;
    env.world.physics.bodies[body]
        .set_translation(rapier3d::prelude::Vector::new(f32::NAN, 0.0, 1.0), true);
    assert!(matches!(
        env.world.control_step(),
        Err(SimError::PhysicsBlowUp { .. })
    ));
}

#[test]
fn episodes_end_after_25_policy_steps() {
    let mut env = Env::new(
        task_by_name("reach_target").unwrap(),
        0,
        0,
        EnvOptions::blind(),
    )
    .unwrap();
    let t = env.world.tcp();
    let q = t.rotation.to_xyzw();
    let stay = [
        t.translation.x,
        t.translation.y,
        t.translation.z,
        q[0],
        q[1],
        q[2],
        q[3],
        1.0,
        1.0,
    ];
    for _ in 0..tvve_sim::MAX_POLICY_STEPS {
        env.step(&stay).unwrap();
    }
    assert!(matches!(
        env.step(&stay),
        Err(SimError::EpisodeOver { steps: 25 })
    ));
}

#[test]
fn collision_checked_paths_detour_around_obstacles() {
    use tvve_sim::{ObjectRole, ObjectShape, ObjectSpec, World, in_collision, plan_motion};
    let mut world = World::new();
    // A 15 cm tall wall across the table between two low points.
    world.add(ObjectSpec {
        name: "wall".into(),
        shape: ObjectShape::Cuboid {
            half: [0.02, 0.25, 0.075],
        },
        material: tvve_sim::raster::Material::solid([0.5; 3]),
        pose: tvve_geom::Pose::from_position_xyzw(
            [0.2, 0.0, TABLE_TOP_Z + 0.075],
            [0.0, 0.0, 0.0, 1.0],
        )
        .unwrap(),
        role: ObjectRole::Fixed,
    });
    world.physics.step();
    let down = tvve_sim::task::top_down(0.0);
    let start = tvve_sim::task::pose([0.05, 0.0, TABLE_TOP_Z + 0.1], down);
    let goal = tvve_sim::task::pose([0.35, 0.0, TABLE_TOP_Z + 0.1], down);
    let path = plan_motion(&world, &start, true).unwrap();
    world.arm.q = *path.last().unwrap();
    assert!(!in_collision(&world, &world.arm.q));
    // Ignoring collisions: straight through the wall.
    let straight = plan_motion(&world, &goal, true).unwrap();
    assert!(straight.iter().any(|q| in_collision(&world, q)));
    // Checking collisions: a collision-free detour over it.
    let detour = plan_motion(&world, &goal, false).unwrap();
    assert!(detour.iter().all(|q| !in_collision(&world, q)));
    let top = detour
        .iter()
        .map(|q| world.kinematics.tcp(q).translation.z)
        .fold(f64::MIN, f64::max);
    assert!(
        top > TABLE_TOP_Z + 0.15,
        "the detour rises over the wall (peak z {top})"
    );
}

/// With arm contacts on, the gripper pushes a block it sweeps through; without, the block stays.
#[test]
fn arm_contacts_push_objects_only_when_enabled() {
    use tvve_sim::{ObjectRole, ObjectShape, ObjectSpec};
    let displacement = |contacts: bool| {
        let mut env = Env::new(
            task_by_name("reach_target").unwrap(),
            0,
            0,
            EnvOptions {
                arm_contacts: contacts,
                ..EnvOptions::blind()
            },
        )
        .unwrap();
        let block = env.world.add(ObjectSpec {
            name: "pushed".into(),
            shape: ObjectShape::Cuboid { half: [0.025; 3] },
            material: tvve_sim::raster::Material::solid([0.5; 3]),
            pose: tvve_geom::Pose::from_position_xyzw(
                [0.25, -0.2, TABLE_TOP_Z + 0.025],
                [0.0, 0.0, 0.0, 1.0],
            )
            .unwrap(),
            role: ObjectRole::Graspable,
        });
        env.world.settle(20).unwrap();
        let before = env.world.object_pose(block).translation;
        let down = tvve_sim::task::top_down(0.0).to_xyzw();
        let at = |x: f64| {
            [
                x,
                -0.2,
                TABLE_TOP_Z + 0.03,
                down[0],
                down[1],
                down[2],
                down[3],
                0.0,
                1.0,
            ]
        };
        env.step(&at(0.1)).unwrap();
        env.step(&at(0.4)).unwrap();
        env.world.settle(40).unwrap();
        (env.world.object_pose(block).translation - before).norm()
    };
    assert!(displacement(false) < 1e-3, "no contacts: the block stays");
    assert!(
        displacement(true) > 0.05,
        "contacts: the sweep pushes the block"
    );
}
