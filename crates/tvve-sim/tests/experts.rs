//! Scripted experts succeed, doing nothing fails, and a seed fixes the episode.

use tvve_sim::task::{all_tasks, task_by_name};
use tvve_sim::{Env, EnvOptions, record_expert};

/// Expert success over 50 seeds per task (at least 95 %: each failed expert run is a seed without
/// a training demo), and a do-nothing policy fails.
#[test]
fn experts_succeed_and_doing_nothing_fails() {
    for task in all_tasks() {
        let name = task.name();
        let mut ok = 0;
        let n = 50;
        for seed in 0..n {
            let t = task_by_name(name).unwrap();
            let variation = seed as usize % t.variations();
            match record_expert(t, seed, variation, EnvOptions::blind()) {
                Ok(run) if run.success => ok += 1,
                Ok(_) => eprintln!("{name} seed {seed}: expert failed"),
                Err(e) => eprintln!("{name} seed {seed}: {e}"),
            }
            let idle = Env::new(
                task_by_name(name).unwrap(),
                seed,
                variation,
                EnvOptions::blind(),
            )
            .unwrap();
            assert!(!idle.success(), "{name} seed {seed}: solved without acting");
        }
        eprintln!("{name}: {ok}/{n}");
        assert!(
            ok as f64 >= 0.95 * n as f64,
            "{name}: expert solved {ok} of {n}"
        );
    }
}

/// Two runs with one seed give identical frames, bit for bit (images included).
#[test]
fn same_seed_same_frames() {
    let opts = EnvOptions {
        image_size: 32,
        ..EnvOptions::default()
    };
    let a = record_expert(task_by_name("pick_and_lift").unwrap(), 7, 1, opts.clone()).unwrap();
    let b = record_expert(task_by_name("pick_and_lift").unwrap(), 7, 1, opts).unwrap();
    assert_eq!(a.record, b.record);
    let c = record_expert(
        task_by_name("pick_and_lift").unwrap(),
        8,
        1,
        EnvOptions {
            image_size: 32,
            ..EnvOptions::default()
        },
    )
    .unwrap();
    assert_ne!(a.record.demo, c.record.demo);
}

/// Every task has at least two variations and three distinct phrasings per variation.
#[test]
fn tasks_have_variations_and_phrasings() {
    let tasks = all_tasks();
    assert!(tasks.len() >= 25, "{} tasks", tasks.len());
    for t in tasks {
        assert!(
            t.variations() >= 2,
            "{}: {} variations",
            t.name(),
            t.variations()
        );
        for v in 0..t.variations() {
            let mut p = t.instructions(v);
            p.sort();
            p.dedup();
            assert!(p.len() >= 3, "{} variation {v}: {p:?}", t.name());
        }
    }
}

/// The paper's 18 tasks all exist, the suites label every task, and suite names expand.
#[test]
fn the_paper18_suite_is_complete() {
    use tvve_sim::task::{PAPER18, expand_task_names, suite};
    for name in PAPER18 {
        assert!(task_by_name(name).is_some(), "{name} is missing");
        assert_eq!(suite(name), "paper18");
    }
    assert_eq!(suite("reach_target"), "extra");
    let all = all_tasks();
    assert_eq!(
        all.iter().filter(|t| suite(t.name()) == "paper18").count(),
        18
    );
    let expanded = expand_task_names(&["turn_tap", "paper18", "reach_target"]);
    assert_eq!(expanded.len(), 19, "{expanded:?}");
    assert_eq!(expanded[0], "turn_tap");
    assert_eq!(expanded.last().unwrap(), "reach_target");
    assert_eq!(expand_task_names(&["all"]).len(), all.len());
}
