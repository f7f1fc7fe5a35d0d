//! Expert success per task, with the arm's contacts on (the default) and optionally off: the
//! number the simulator's tests hold each task to, for all tasks at once in a release build.
//!
//! `cargo run --release -p tvve-sim --example expert_success -- [SEEDS] [TASK,...|all] [off]`

use tvve_data::demo_keyframes;
use tvve_sim::task::{all_tasks, expand_task_names, task_by_name};
use tvve_sim::{EnvOptions, record_expert};

fn main() {
    if let Ok(spec) = std::env::var("KEYFRAMES_OF") {
        // TASK:SEED: the keyframe indices against the ends of the expert's actions.
        let (name, seed) = spec.split_once(':').expect("TASK:SEED");
        let seed: u64 = seed.parse().expect("a seed");
        let task = task_by_name(name).expect("a task");
        let variation = seed as usize % task.variations();
        let run = record_expert(task, seed, variation, EnvOptions::blind()).expect("a run");
        println!("keyframes {:?}", demo_keyframes(&run.record.demo));
        println!("action ends {:?}", run.keyframe_ends);
        return;
    }
    let args: Vec<String> = std::env::args().skip(1).collect();
    let seeds: u64 = args.first().and_then(|s| s.parse().ok()).unwrap_or(50);
    let names: Vec<String> = match args.get(1).map(String::as_str) {
        None | Some("all") => all_tasks().iter().map(|t| t.name().to_string()).collect(),
        Some(list) => expand_task_names(&list.split(',').collect::<Vec<_>>()),
    };
    let arm_contacts = args.get(2).map(String::as_str) != Some("off");
    let mut worst = (u64::MAX, String::new());
    for name in &names {
        let Some(task) = task_by_name(name) else {
            eprintln!("unknown task {name}");
            std::process::exit(2);
        };
        let variations = task.variations();
        let mut solved = 0;
        let mut failed = Vec::new();
        let mut counts = Vec::new();
        for seed in 0..seeds {
            let options = EnvOptions {
                arm_contacts,
                ..EnvOptions::blind()
            };
            let variation = seed as usize % variations;
            match record_expert(task_by_name(name).unwrap(), seed, variation, options) {
                Ok(run) if run.success => {
                    solved += 1;
                    counts.push(demo_keyframes(&run.record.demo).len());
                }
                Ok(_) => failed.push(format!("{seed}")),
                Err(e) => failed.push(format!("{seed} ({e})")),
            }
        }
        counts.sort_unstable();
        counts.dedup();
        println!(
            "{name:32} {solved:3}/{seeds} keyframes {counts:?} failed: {}",
            failed.join(", ")
        );
        if solved < worst.0 {
            worst = (solved, name.clone());
        }
    }
    println!(
        "arm contacts {}: worst {} {}/{seeds}",
        if arm_contacts { "on" } else { "off" },
        worst.1,
        worst.0
    );
}
