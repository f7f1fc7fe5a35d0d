//! Five of the paper's RLBench tasks (put_money_in_safe, light_bulb_in,
//! place_shape_in_shape_sorter, stack_cups, sweep_to_dustpan_of_size): the expert solves at least
//! 48 of 50 seeds with the arm's contacts off and on, doing nothing fails, every demo has the
//! task's keyframe count, and every phrasing names the variation's choice.

use tvve_data::demo_keyframes;
use tvve_sim::task::{COLOURS, Task, task_by_name};
use tvve_sim::{Env, EnvOptions, record_expert};

/// Seeds per task and arm setting, and how many the expert must solve.
const SEEDS: u64 = 50;
const MUST_SOLVE: usize = 48;

/// Keyframes per demo (PerAct's discovery on the recorded demo), as an inclusive range, without
/// and with arm contacts.
struct Keyframes {
    off: (usize, usize),
    on: (usize, usize),
}

/// Each task's keyframes per demo (PerAct's average on RLBench's demos in the comment) and the
/// word each variation's phrasings must contain.
fn expected(name: &str) -> (Keyframes, Vec<String>) {
    let colours = || COLOURS.iter().map(|c| c.0.to_string()).collect();
    let words = |w: &[&str]| w.iter().map(|s| s.to_string()).collect();
    let k = |off, on| Keyframes { off, on };
    match name {
        // 6 (PerAct: 5): approach, grasp (2), in front of the shelf, in and release (2).
        "put_money_in_safe" => (k((6, 6), (6, 6)), words(&["bottom", "middle", "top"])),
        // 7 (PerAct: 7); 8 with contacts, where the bulb takes longer to settle after release.
        "light_bulb_in" => (k((7, 7), (7, 8)), colours()),
        // 6-7 (PerAct: 5): the last frame, while the shape falls, is one more for most shapes.
        "place_shape_in_shape_sorter" => (
            k((6, 7), (6, 7)),
            words(&["cube", "rectangular prism", "cross"]),
        ),
        // 16 (15-17; PerAct: 10): two cups of pre-grasp, grasp (2), lift, over, release (2),
        // and a retreat between them; settling after a release adds stops with contacts.
        "stack_cups" => (k((15, 17), (15, 21)), colours()),
        // 4 (PerAct: 4.6): grasp (2), behind the pile, the sweep.
        "sweep_to_dustpan_of_size" => (k((4, 4), (4, 4)), words(&["tall", "short"])),
        _ => unreachable!("{name}"),
    }
}

/// The keyframes `tvve-data` discovers in a recorded demo.
fn keyframes(run: &tvve_sim::ExpertRun) -> usize {
    demo_keyframes(&run.record.demo).len()
}

/// Expert success over [`SEEDS`] seeds with and without arm contacts, the keyframe count of every
/// solved demo, and a do-nothing policy failing on every seed.
fn check_task(name: &str) {
    let (keys, _) = expected(name);
    for arm_contacts in [false, true] {
        let (lo, hi) = if arm_contacts { keys.on } else { keys.off };
        let options = EnvOptions {
            arm_contacts,
            ..EnvOptions::blind()
        };
        let mut solved = 0;
        let mut counts = Vec::new();
        for seed in 0..SEEDS {
            let task = task_by_name(name).unwrap();
            let variation = seed as usize % task.variations();
            let idle = Env::new(
                task_by_name(name).unwrap(),
                seed,
                variation,
                options.clone(),
            );
            assert!(!idle.unwrap().success(), "{name} seed {seed}: solved idle");
            match record_expert(task, seed, variation, options.clone()) {
                Ok(run) if run.success => {
                    solved += 1;
                    counts.push(keyframes(&run));
                }
                Ok(_) => eprintln!("{name} seed {seed} contacts {arm_contacts}: failed"),
                Err(e) => eprintln!("{name} seed {seed} contacts {arm_contacts}: {e}"),
            }
        }
        eprintln!("{name} contacts {arm_contacts}: {solved}/{SEEDS}, keyframes {counts:?}");
        assert!(
            solved >= MUST_SOLVE,
            "{name} contacts {arm_contacts}: {solved}/{SEEDS}"
        );
        assert!(
            counts.iter().all(|n| (lo..=hi).contains(n)),
            "{name} contacts {arm_contacts}: keyframes {counts:?}, expected {lo}..={hi}"
        );
    }
}

#[test]
fn put_money_in_safe_expert() {
    check_task("put_money_in_safe");
}

#[test]
fn light_bulb_in_expert() {
    check_task("light_bulb_in");
}

#[test]
fn place_shape_in_shape_sorter_expert() {
    check_task("place_shape_in_shape_sorter");
}

#[test]
fn stack_cups_expert() {
    check_task("stack_cups");
}

#[test]
fn sweep_to_dustpan_of_size_expert() {
    check_task("sweep_to_dustpan_of_size");
}

/// At least two variations, at least three distinct phrasings each, every phrasing naming the
/// variation's choice, and an unknown variation an error.
#[test]
fn variations_and_phrasings_name_the_choice() {
    for name in [
        "put_money_in_safe",
        "light_bulb_in",
        "place_shape_in_shape_sorter",
        "stack_cups",
        "sweep_to_dustpan_of_size",
    ] {
        let task: Box<dyn Task> = task_by_name(name).unwrap();
        let (_, words) = expected(name);
        assert!(task.variations() >= 2, "{name}");
        assert_eq!(task.variations(), words.len(), "{name}");
        for (v, word) in words.iter().enumerate() {
            let mut phrasings = task.instructions(v);
            assert!(
                phrasings.iter().all(|p| p.contains(word.as_str())),
                "{name} {v}: {phrasings:?}"
            );
            phrasings.sort();
            phrasings.dedup();
            assert!(phrasings.len() >= 3, "{name} {v}: {phrasings:?}");
        }
        let unknown = task.variations();
        assert!(Env::new(task, 0, unknown, EnvOptions::blind()).is_err());
    }
}
