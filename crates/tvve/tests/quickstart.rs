//! The quickstart pipeline at smoke size, called as a library: demos of one task, the three
//! training stages of the `tiny` config with validation, evaluation of learned and fixed views,
//! and the report, `eval.json` and `validation.md` it writes, with its progress in order.

use burn::tensor::Device;
use tvve::quickstart::{PHASES, QuickstartPlan, QuickstartProgress, run_quickstart};

#[test]
fn tiny_quickstart_writes_its_report_eval_json_and_validation() {
    let out = std::env::temp_dir().join(format!("tvve-quickstart-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let plan = QuickstartPlan {
        out: out.clone(),
        tasks: vec!["reach_target".into()],
        // Five demos, so that one (the last tenth, at least one) is held out for validation.
        demos: 5,
        config: "tiny".into(),
        steps: 4,
        rounds: 1,
        episodes: 1,
        seed: 0,
        micro_batches: 1,
        device: Device::flex(),
        notes: vec!["quickstart test".into()],
    };
    let (mut phases, mut demos, mut steps, mut episodes) = (Vec::new(), 0, 0, 0);
    let report = run_quickstart(&plan, &mut |p| match p {
        QuickstartProgress::Phase { number, .. } => phases.push(number),
        QuickstartProgress::DemoWritten { .. } => demos += 1,
        QuickstartProgress::Training(tvve_train::pipeline::TrainProgress::Step(_)) => steps += 1,
        QuickstartProgress::Episode { .. } => episodes += 1,
        _ => {}
    })
    .unwrap();
    assert_eq!(phases, (1..=PHASES.len()).collect::<Vec<_>>());
    assert_eq!(demos, 5);
    // Stage 1's 4 steps and stage 3's max(4 / 6, 2) = 2.
    assert_eq!(steps, 6);
    assert_eq!(episodes, 2, "one episode per view source");

    let text = std::fs::read_to_string(&report.eval_json).unwrap();
    let doc: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(doc["views"], "learned");
    assert_eq!(doc["episodes"], 1);
    assert_eq!(doc["compare"][1]["report"]["views"], "fixed");
    let mean = doc["mean"].as_f64().unwrap();
    assert!((0.0..=100.0).contains(&mean), "{mean}");
    assert!(doc["tasks"]["reach_target"].is_object(), "{text}");
    assert!(doc["latency_ms"]["mvt1"].as_f64().unwrap() > 0.0, "{text}");
    assert_eq!(report.entries.len(), 2);
    assert_eq!(report.entries[0].1.mean, mean);

    let md = std::fs::read_to_string(&report.report_md).unwrap();
    assert!(md.contains("quickstart test"), "{md}");
    assert!(report.report_dir.join("success.svg").is_file());
    let validation = std::fs::read_to_string(&report.validation_md).unwrap();
    assert_eq!(validation, report.validation_table);
    assert!(validation.contains("per task, stage 3"), "{validation}");
    assert!(
        report.success_table.contains("reach_target"),
        "{}",
        report.success_table
    );
    // The run folder holds the three stages' checkpoints, stage 3's the latest.
    let latest = tvve_run::checkpoint::latest(&report.run).unwrap().unwrap();
    assert!(latest.ends_with("stage3-step-00000002"), "{latest:?}");
    assert!(report.elapsed_s > 0.0);
    std::fs::remove_dir_all(&out).unwrap();
}
