//! The evaluation checked against policies whose success is known: the scripted expert must
//! reach exactly the success its demos have on the same scenes, random actions must score near
//! zero, and the same options must give the same results.

use tvve_eval::episode::{EpisodeResult, Outcome};
use tvve_eval::evaluate::{EvalOptions, episode_specs, run_episodes};
use tvve_eval::{ExpertPolicy, RandomPolicy, Suite, evaluate};
use tvve_geom::SceneBounds;
use tvve_sim::task::task_by_name;
use tvve_sim::{EnvOptions, record_expert};

fn options(tasks: &[&str], episodes: usize, repeats: usize) -> EvalOptions {
    EvalOptions {
        tasks: tasks.iter().map(|t| t.to_string()).collect(),
        episodes,
        repeats,
        ..EvalOptions::default()
    }
}

#[test]
fn expert_reaches_the_success_rate_of_its_demos() {
    let opts = options(&["reach_target", "open_drawer", "pick_and_lift"], 4, 1);
    let report = evaluate(
        &mut ExpertPolicy::new(),
        &opts,
        Suite::None,
        "-",
        &mut |_, _| {},
    )
    .unwrap();
    for spec_task in &opts.tasks {
        let specs: Vec<_> = episode_specs(&opts)
            .unwrap()
            .into_iter()
            .filter(|s| &s.task == spec_task)
            .collect();
        let known = specs
            .iter()
            .filter(|s| {
                let task = task_by_name(&s.task).unwrap();
                record_expert(task, s.seed, s.variation, EnvOptions::blind())
                    .unwrap()
                    .success
            })
            .count();
        let got = &report.tasks[spec_task];
        assert_eq!(
            got.success_mean,
            100.0 * known as f64 / specs.len() as f64,
            "{spec_task}"
        );
        assert!(
            got.success_mean >= 75.0,
            "{spec_task}: expert at {}",
            got.success_mean
        );
        assert_eq!(got.episodes, 4);
    }
}

#[test]
fn random_actions_score_near_zero_and_repeat_exactly() {
    let opts = options(&["reach_target", "close_drawer", "stack_blocks"], 6, 2);
    let run = || {
        let mut policy = RandomPolicy::new(SceneBounds::RLBENCH, 7);
        run_episodes(&mut policy, &opts, &[], &mut |_| {}).unwrap()
    };
    let a: Vec<EpisodeResult> = run();
    let wins = a.iter().filter(|r| r.outcome == Outcome::Success).count();
    assert!(
        wins * 10 <= a.len(),
        "random policy won {wins} of {}",
        a.len()
    );
    assert!(a.iter().any(|r| r.outcome == Outcome::InvalidAction));
    assert_eq!(a, run(), "same seed, same episodes");
}

#[test]
fn perturbation_suite_reports_each_condition() {
    let opts = options(&["reach_target"], 2, 1);
    let suite = Suite::parse("og").unwrap();
    let report = evaluate(&mut ExpertPolicy::new(), &opts, suite, "-", &mut |_, _| {}).unwrap();
    assert_eq!(report.conditions.len(), tvve_sim::Perturbation::ALL.len());
    assert_eq!(report.suite, "og");
    // The expert plans from the true state, so no perturbation of the images can hurt it.
    for (name, c) in &report.conditions {
        assert_eq!(c.mean, report.tasks["reach_target"].success_mean, "{name}");
    }
}
