//! Replays one expert run and prints, after each keyframe action, the result, the tool pose, the
//! joint positions and the held object: for finding why an expert fails on a seed.
//!
//! `cargo run --release -p tvve-sim --example expert_trace -- TASK SEED [off]`

use tvve_sim::task::task_by_name;
use tvve_sim::{Env, EnvOptions};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let name = args.first().expect("TASK SEED [off]");
    let seed: u64 = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(0);
    let arm_contacts = args.get(2).map(String::as_str) != Some("off");
    let task = task_by_name(name).expect("a task name");
    let variation = seed as usize % task.variations();
    let options = EnvOptions {
        arm_contacts,
        ..EnvOptions::blind()
    };
    let mut env = Env::new(task, seed, variation, options).expect("scene");
    let actions = env.task().expert(&env.world);
    for (k, a) in actions.iter().enumerate() {
        let result = env.step(a);
        let tcp = env.world.tcp();
        let q: Vec<String> = env.world.arm.q.iter().map(|v| format!("{v:.2}")).collect();
        let joint = env
            .world
            .target
            .map(|t| (env.world.opening(t), env.world.angle(t)));
        println!(
            "{k}: target {:.3?} open {} -> {:?}; tcp {:.3?}, q [{}], held {:?}, target opening/angle {joint:.3?}",
            &a[..3],
            a[7],
            result.as_ref().map_err(|e| e.to_string()),
            tcp.translation.as_slice(),
            q.join(" "),
            env.world
                .arm
                .held
                .map(|(i, _)| env.world.objects[i].spec.name.clone()),
        );
        if result.is_err() {
            break;
        }
    }
    for (i, o) in env.world.objects.iter().enumerate() {
        if o.spec.role == tvve_sim::ObjectRole::Graspable {
            let p = env.world.object_pose(i);
            println!(
                "{}: {:.3?} up {:.3}",
                o.spec.name,
                p.translation.as_slice(),
                p.rotation.to_matrix()[(2, 2)]
            );
        }
    }
    println!("success: {}", env.success());
}
