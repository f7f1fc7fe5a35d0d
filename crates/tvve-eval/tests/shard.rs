//! Sharded evaluation: the shards of an evaluation, written to JSON and read back in any
//! order, merge into exactly the report of the unsharded run (every field, per condition
//! too), and merges that would be wrong (a shard missing or given twice, shards of other
//! options) are refused with a message that says which.

use tvve_eval::evaluate::{EvalOptions, evaluate_episodes, report_of};
use tvve_eval::shard::{Shard, ShardEntry, ShardFile, ShardPlan, merge};
use tvve_eval::{EvalReport, Policy, RandomPolicy, Suite};
use tvve_geom::SceneBounds;

fn options(shard: Option<Shard>) -> EvalOptions {
    EvalOptions {
        tasks: vec!["reach_target".into(), "push_buttons".into()],
        episodes: 3,
        repeats: 2,
        seed: 5,
        image_size: 32,
        shard,
        ..EvalOptions::default()
    }
}

/// The random policy plays fast and fails in several ways, so the reports have something in
/// each field; its draws restart from the seed for every evaluation.
fn policy() -> RandomPolicy {
    RandomPolicy::new(SceneBounds::RLBENCH, 1)
}

fn unsharded(suite: Suite) -> EvalReport {
    let opts = options(None);
    let episodes = evaluate_episodes(&mut policy(), &opts, suite, &mut |_, _| {}).unwrap();
    report_of(&episodes, &opts, &policy().describe(), "-", suite)
}

/// Shard `index` of `count` through its JSON file, as `tvve eval --shard` writes it.
fn shard_file(index: usize, count: usize, suite: Suite) -> ShardFile {
    let shard = Shard::new(index, count).unwrap();
    let opts = options(Some(shard));
    let conditions = evaluate_episodes(&mut policy(), &opts, suite, &mut |_, _| {}).unwrap();
    let file = ShardFile {
        shard,
        plan: ShardPlan::of(&opts, suite),
        entries: vec![ShardEntry {
            label: policy().describe(),
            policy: policy().describe(),
            views: "-".into(),
            tasks: opts.tasks.clone(),
            conditions,
        }],
        extra: Default::default(),
    };
    serde_json::from_str(&serde_json::to_string(&file).unwrap()).unwrap()
}

#[test]
fn shards_merge_into_the_unsharded_report() {
    for (suite, count) in [(Suite::None, 3), (Suite::parse("og").unwrap(), 2)] {
        let want = unsharded(suite);
        let mut files: Vec<ShardFile> = (0..count).map(|i| shard_file(i, count, suite)).collect();
        files.reverse();
        let merged = merge(&files).unwrap();
        assert_eq!(merged.len(), 1);
        assert_eq!(merged[0].1, want, "suite {}", suite.name());
        assert_eq!(
            serde_json::to_string(&merged[0].1).unwrap(),
            serde_json::to_string(&want).unwrap()
        );
    }
}

#[test]
fn wrong_merges_are_refused_by_name() {
    let suite = Suite::None;
    let files: Vec<ShardFile> = (0..3).map(|i| shard_file(i, 3, suite)).collect();
    let error = |files: &[ShardFile]| merge(files).unwrap_err().to_string();
    assert!(error(&files[..2]).contains("shard 2/3 is missing"));
    let twice = [files[0].clone(), files[0].clone(), files[1].clone()];
    assert!(error(&twice).contains("shard 0/3 is given twice"));
    let mut other = files.clone();
    other[1].plan.seed += 1;
    assert!(error(&other).contains("ran other options"));
    let mut lost = files.clone();
    lost[2].entries[0].conditions[0].episodes.pop();
    assert!(error(&lost).contains("episodes"), "{}", error(&lost));
    assert!(error(&[]).contains("no shard files"));
}
