//! `stack_blocks` and `put_block_in_bin`: a demo has a plausible number of keyframes, a seed fixes
//! the initial scene, and the instructions name the colour (expert success over 50 seeds is in
//! `experts.rs`, for every task).

use tvve_data::demo_keyframes;
use tvve_sim::task::{COLOURS, PutBlockInBin, StackBlocks, Task};
use tvve_sim::{Env, EnvOptions, record_expert};

/// The keyframes `tvve-data` discovers in a recorded demo.
fn expert_keyframes(make: fn() -> Box<dyn Task>, seed: u64) -> Vec<usize> {
    let task = make();
    let variation = seed as usize % task.variations();
    let run = record_expert(task, seed, variation, EnvOptions::blind()).unwrap();
    assert!(run.success, "seed {seed}: expert failed");
    demo_keyframes(&run.record.demo)
}

/// The poses of every object right after init.
fn initial_poses(make: fn() -> Box<dyn Task>, seed: u64) -> Vec<([f64; 3], [f64; 4])> {
    let env = Env::new(make(), seed, 1, EnvOptions::blind()).unwrap();
    (0..env.world.objects.len())
        .map(|i| {
            let p = env.world.object_pose(i);
            (p.translation.into(), p.rotation.to_xyzw())
        })
        .collect()
}

fn stack() -> Box<dyn Task> {
    Box::new(StackBlocks)
}

fn bin() -> Box<dyn Task> {
    Box::new(PutBlockInBin)
}

#[test]
fn demos_have_a_plausible_number_of_keyframes() {
    for (make, name) in [
        (stack as fn() -> Box<dyn Task>, "stack_blocks"),
        (bin, "put_block_in_bin"),
    ] {
        let keyframes = expert_keyframes(make, 3);
        eprintln!("{name}: {} keyframes {keyframes:?}", keyframes.len());
        // stack_blocks has 16: per block above it, on it closing and the stop, lifted, over the
        // target, down opening and the stop, up again (a sideways move from the released block
        // would drag it with the open fingers), with the last frame.
        assert!(
            (2..=16).contains(&keyframes.len()),
            "{name}: {} keyframes",
            keyframes.len()
        );
    }
}

#[test]
fn same_seed_same_initial_poses() {
    for make in [stack as fn() -> Box<dyn Task>, bin] {
        let name = make().name();
        assert_eq!(initial_poses(make, 11), initial_poses(make, 11), "{name}");
        assert_ne!(initial_poses(make, 11), initial_poses(make, 12), "{name}");
    }
}

/// Every variation's phrasings (at least three) name its colour; an unknown variation is an error.
#[test]
fn instructions_name_the_colour_and_unknown_variations_fail() {
    for make in [stack as fn() -> Box<dyn Task>, bin] {
        let task = make();
        assert_eq!(task.variations(), COLOURS.len());
        for (v, (colour, _)) in COLOURS.iter().enumerate() {
            let phrasings = task.instructions(v);
            assert!(phrasings.len() >= 3, "{}: {phrasings:?}", task.name());
            assert!(
                phrasings.iter().all(|p| p.contains(colour)),
                "{phrasings:?}"
            );
        }
        assert!(Env::new(make(), 0, COLOURS.len(), EnvOptions::blind()).is_err());
    }
}
