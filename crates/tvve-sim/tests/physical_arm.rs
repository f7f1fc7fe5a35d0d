//! The physical arm and the Franka hand's conventions: an arm link pushes a free block, a drawer
//! on its rail opens only when pulled by its handle (and a push closes it), and the fingers open
//! along the tool frame's y axis, as on the real hand and RLBench's `Panda_tip`.

use tvve_data::{Episode, write_episode};
use tvve_sim::task::{action, task_by_name, top_down};
use tvve_sim::{
    Env, EnvOptions, ObjectRole, ObjectShape, ObjectSpec, TABLE_TOP_Z, World, record_expert,
};

fn block(world: &mut World, at: [f64; 3]) -> usize {
    world.add(ObjectSpec {
        name: "pushed".into(),
        shape: ObjectShape::Cuboid { half: [0.025; 3] },
        material: tvve_sim::raster::Material::solid([0.5; 3]),
        pose: tvve_geom::Pose::from_position_xyzw(at, [0.0, 0.0, 0.0, 1.0]).unwrap(),
        role: ObjectRole::Graspable,
    })
}

/// Turning the base joint sweeps the arm's forearm sideways: a block floating beside it (no
/// gravity, so that only the link can move it) is pushed with contacts on (the default) and
/// stays where it was with them off.
#[test]
fn an_arm_link_pushes_a_free_block() {
    let displacement = |arm_contacts: bool| {
        let mut env = Env::new(
            task_by_name("reach_target").unwrap(),
            0,
            0,
            EnvOptions {
                arm_contacts,
                ..EnvOptions::blind()
            },
        )
        .unwrap();
        let w = &mut env.world;
        w.physics.gravity = rapier3d::prelude::Vector::ZERO;
        // At home the arm lies in the x-z plane; the block sits beside the middle of the forearm
        // (elbow to wrist: link frames 4 and 5), towards +y, 1 cm clear of its capsule.
        let frames = w.kinematics.link_frames(&w.arm.q);
        let mid = (frames[3].translation + frames[4].translation) / 2.0;
        let clear = tvve_sim::LINK_RADIUS + 0.025 + 0.01;
        let i = block(w, [mid.x, mid.y + clear, mid.z]);
        w.control_step().unwrap();
        let before = w.object_pose(i).translation;
        // The base joint turns counter-clockwise: the forearm swings towards +y.
        for _ in 0..20 {
            w.arm.q[0] += 0.02;
            w.control_step().unwrap();
        }
        (w.object_pose(i).translation - before).norm()
    };
    assert!(
        displacement(false) < 1e-6,
        "without contacts the block stays"
    );
    let pushed = displacement(true);
    assert!(pushed > 0.01, "the forearm pushes the block: {pushed} m");
}

/// A drawer's opening, after the tool visits its handle closed (grasping) or open (not), then
/// pulls back along the rail.
fn opening_after_pull(close_on_handle: bool) -> f64 {
    let mut env = Env::new(
        task_by_name("open_drawer").unwrap(),
        3,
        1,
        EnvOptions::blind(),
    )
    .unwrap();
    let target = env.world.target.unwrap();
    let expert = env.task().expert(&env.world);
    // The expert's approach, its grasp at the handle, and its pull, with the gripper state as
    // asked.
    let (approach, at_handle, pulled) = (expert[0], expert[1], expert[2]);
    env.step(&approach).unwrap();
    let mut grasp = at_handle;
    grasp[7] = if close_on_handle { 0.0 } else { 1.0 };
    env.step(&grasp).unwrap();
    let mut pull = pulled;
    pull[7] = grasp[7];
    env.step(&pull).unwrap();
    env.world.opening(target)
}

#[test]
fn a_drawer_opens_only_when_pulled_by_its_handle() {
    let open_hand = opening_after_pull(false);
    assert!(
        open_hand.abs() < 0.01,
        "an open hand slides off the handle: opening {open_hand}"
    );
    let gripped = opening_after_pull(true);
    assert!(gripped > 0.15, "a grasped handle pulls it open: {gripped}");
}

/// The drawer is a body on a rail, not a projection of the tool: a closed hand pushing its front
/// shuts it by contact, and it stays within its travel.
#[test]
fn a_pushed_drawer_closes_by_contact() {
    let mut env = Env::new(
        task_by_name("close_drawer").unwrap(),
        5,
        0,
        EnvOptions::blind(),
    )
    .unwrap();
    let target = env.world.target.unwrap();
    let start = env.world.opening(target);
    assert!(start > 0.1, "close_drawer starts open: {start}");
    let front = env.world.object_pose(target).translation;
    let half = match env.world.objects[target].spec.shape {
        ObjectShape::Cuboid { half } => half,
        ObjectShape::Sphere { .. } => unreachable!(),
    };
    // The closed hand, pointing down, in front of the drawer at its height, then pushed 10 cm
    // past where its front was.
    let face = front.x - half[0];
    let grip = top_down(std::f64::consts::FRAC_PI_2);
    // The fingers (the tool centre and 4.5 cm behind it) at the drawer's front.
    let at = |x: f64, ignore| action([x, front.y, front.z - 0.005], grip, false, ignore);
    env.step(&at(face - 0.05, false)).unwrap();
    env.step(&at(face + 0.1, true)).unwrap();
    let after = env.world.opening(target);
    assert!(
        after < start - 0.05,
        "pushed from {start} to {after}: the hand shuts it"
    );
    assert!(after >= -1e-3, "the rail's limit holds: {after}");
}

/// The fingers lie along the tool frame's y axis, a block across the jaws is grasped only when it
/// lies along tool y, and at home (RLBench's start pose) the jaws open along world y.
#[test]
fn the_fingers_open_along_tool_y() {
    let env = Env::new(
        task_by_name("reach_target").unwrap(),
        0,
        0,
        EnvOptions::blind(),
    )
    .unwrap();
    let w = &env.world;
    let tcp = w.tcp();
    let parts = tvve_sim::arm_parts(&w.kinematics, &w.arm.q, 0.03);
    let n = parts.len();
    let (a, b) = (parts[n - 2].pose(), parts[n - 1].pose());
    let local = |p: &tvve_geom::Pose| tcp.inverse().transform_point(p.translation);
    let (la, lb) = (local(&a), local(&b));
    assert!((la.x.abs() + lb.x.abs()) < 1e-9, "{la:?} {lb:?}");
    assert!(((la.y - lb.y).abs() - 2.0 * (0.03 + 0.006)).abs() < 1e-9);
    // RLBench's start pose has the jaws along world y: so does ours.
    let y = tcp.rotation.rotate(nalgebra::Vector3::y());
    assert!(y.y.abs() > 0.999, "tool y at home: {y:?}");
    // `top_down(yaw)` puts the finger axis along (cos yaw, sin yaw).
    for yaw in [0.0, 0.7, -2.0] {
        let y = top_down(yaw).rotate(nalgebra::Vector3::y());
        assert!((y - nalgebra::Vector3::new(f64::cos(yaw), f64::sin(yaw), 0.0)).norm() < 1e-9);
        let z = top_down(yaw).rotate(nalgebra::Vector3::z());
        assert!((z + nalgebra::Vector3::z()).norm() < 1e-9, "pointing down");
    }
}

/// A long bar is grasped across its narrow side only: with the finger axis across the bar the
/// closing jaws stop on it and lift it; turned by 90 degrees they close on nothing.
#[test]
fn a_grasp_closes_across_tool_y() {
    let lifted = |yaw: f64| {
        let mut env = Env::new(
            task_by_name("reach_target").unwrap(),
            1,
            0,
            EnvOptions::blind(),
        )
        .unwrap();
        let bar = env.world.add(ObjectSpec {
            name: "bar".into(),
            // Long along world x, 3 cm across along y.
            shape: ObjectShape::Cuboid {
                half: [0.06, 0.015, 0.02],
            },
            material: tvve_sim::raster::Material::solid([0.5; 3]),
            pose: tvve_geom::Pose::from_position_xyzw(
                [0.25, 0.1, TABLE_TOP_Z + 0.02],
                [0.0, 0.0, 0.0, 1.0],
            )
            .unwrap(),
            role: ObjectRole::Graspable,
        });
        env.world.settle(20).unwrap();
        let grip = top_down(yaw);
        env.step(&action([0.25, 0.1, TABLE_TOP_Z + 0.12], grip, true, false))
            .unwrap();
        env.step(&action([0.25, 0.1, TABLE_TOP_Z + 0.02], grip, false, true))
            .unwrap();
        env.step(&action([0.25, 0.1, TABLE_TOP_Z + 0.15], grip, false, true))
            .unwrap();
        env.world.object_pose(bar).translation.z - (TABLE_TOP_Z + 0.02)
    };
    // Finger axis along world y: across the 3 cm side.
    let across = lifted(std::f64::consts::FRAC_PI_2);
    assert!(across > 0.1, "grasped across its width: lifted {across}");
    // Finger axis along world x: the bar is 12 cm long, wider than the open jaws.
    let along = lifted(0.0);
    assert!(
        along < 0.01,
        "not graspable along its length: lifted {along}"
    );
}

/// RLBench writes `gripper_pose` as the world pose of `Panda_tip`, whose y axis is the finger
/// axis. A demo written in RLBench's format and read back keeps that meaning: at each grasp the
/// recorded pose's y axis points from one finger to the other.
#[test]
fn recorded_gripper_pose_is_the_tool_frame() {
    let run = record_expert(
        task_by_name("pick_and_lift").unwrap(),
        4,
        0,
        EnvOptions {
            image_size: 16,
            ..EnvOptions::default()
        },
    )
    .unwrap();
    assert!(run.success);
    let dir = std::env::temp_dir().join(format!("tvve_tool_frame_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    write_episode(&dir, &run.record).unwrap();
    let episode = Episode::open(&dir).unwrap();
    let demo = &episode.demo;
    // Replay the expert in a fresh env and compare, at every keyframe end, the recorded pose
    // with where the simulator's fingers are.
    let mut env = Env::new(
        task_by_name("pick_and_lift").unwrap(),
        4,
        0,
        EnvOptions::blind(),
    )
    .unwrap();
    let actions = env.task().expert(&env.world);
    for (k, a) in actions.iter().enumerate() {
        env.step(a).unwrap();
        let o = &demo.observations[run.keyframe_ends[k]];
        let recorded = tvve_geom::Pose::from_position_xyzw(
            [o.gripper_pose[0], o.gripper_pose[1], o.gripper_pose[2]],
            [
                o.gripper_pose[3],
                o.gripper_pose[4],
                o.gripper_pose[5],
                o.gripper_pose[6],
            ],
        )
        .unwrap();
        let w = &env.world;
        let parts = tvve_sim::arm_parts(&w.kinematics, &w.arm.q, w.arm.finger);
        let n = parts.len();
        let between = parts[n - 1].pose().translation - parts[n - 2].pose().translation;
        let y = recorded.rotation.rotate(nalgebra::Vector3::y());
        assert!(
            between.normalize().dot(&y).abs() > 0.999,
            "keyframe {k}: finger-to-finger {between:?} vs recorded tool y {y:?}"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}
