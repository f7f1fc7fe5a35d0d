//! A tiny run evaluated in closed loop with learned and fixed views: determinism,
//! latency bookkeeping, traces, and the Markdown report (SVG charts, PNG views) built from it.

mod common;

use burn::tensor::Device;
use tvve_eval::report::{ReportInput, write_report};
use tvve_eval::{EvalOptions, ModelPolicy, Suite, evaluate};
use tvve_geom::SceneBounds;
use tvve_model::pipeline::ViewSource;
use tvve_run::TrainedRun;

#[test]
fn tiny_run_evaluates_deterministically_and_builds_a_report() {
    let dir = common::temp_dir("report");
    let run_dir = dir.join("run");
    common::tiny_run(&run_dir);
    let options = EvalOptions {
        tasks: vec!["reach_target".into()],
        episodes: 1,
        repeats: 1,
        image_size: 64,
        ..EvalOptions::default()
    };
    let load = || TrainedRun::load(&run_dir, &Device::flex()).unwrap();
    let mut policy =
        ModelPolicy::new(load(), ViewSource::Learned, SceneBounds::RLBENCH).with_traces(1, 2);
    let learned = evaluate(
        &mut policy,
        &options,
        Suite::None,
        "learned",
        &mut |_, _| {},
    )
    .unwrap();
    let traces = policy.take_traces();
    assert!(!traces.is_empty() && traces.len() <= 2);
    assert_eq!(traces[0].views_rgb.len(), 3);
    assert!(
        traces[0]
            .cameras_world
            .iter()
            .all(|p| p.translation.iter().all(|v| v.is_finite()))
    );
    let steps = learned.latency_ms["steps"];
    assert!(steps >= 1.0);
    assert!(learned.latency_ms["total"] >= learned.latency_ms["mvt1"]);

    let mut again = ModelPolicy::new(load(), ViewSource::Learned, SceneBounds::RLBENCH);
    let repeat = evaluate(&mut again, &options, Suite::None, "learned", &mut |_, _| {}).unwrap();
    assert_eq!(
        repeat.tasks, learned.tasks,
        "same run, same seeds, same result"
    );
    assert_eq!(repeat.outcomes, learned.outcomes);
    // Every episode acted at least once, so the first action was measured against the expert's.
    let first = learned.tasks["reach_target"].first_action.as_ref().unwrap();
    assert!(first.position_mm_median.is_finite() && first.position_mm_median >= 0.0);
    assert!((0.0..=180.0).contains(&first.rotation_deg_median));

    again.set_views(ViewSource::Fixed);
    let fixed = evaluate(&mut again, &options, Suite::None, "fixed", &mut |_, _| {}).unwrap();
    let input = ReportInput {
        title: "test".into(),
        entries: vec![("learned".into(), learned), ("fixed".into(), fixed)],
        traces,
        notes: vec!["tiny run".into()],
    };
    let md = write_report(&dir.join("report"), &input).unwrap();
    let text = std::fs::read_to_string(&md).unwrap();
    assert!(
        text.contains("| reach_target |")
            && text.contains("Avg. rank")
            && text.contains("First action against the expert's"),
        "{text}"
    );
    for svg in ["success.svg", "latency.svg"] {
        let chart = std::fs::read_to_string(dir.join("report").join(svg)).unwrap();
        assert!(
            chart.starts_with("<svg") && chart.trim_end().ends_with("</svg>"),
            "{svg}"
        );
        let labels: Vec<&str> = chart
            .split("</text>")
            .filter_map(|part| part.rsplit_once('>').map(|(_, t)| t.trim()))
            .collect();
        // The legend names both compared policies, the success chart each task.
        assert!(
            labels.contains(&"learned") && labels.contains(&"fixed"),
            "{svg}: {labels:?}"
        );
        assert!(svg != "success.svg" || labels.contains(&"reach_target"));
        assert!(text.contains(&format!("]({svg})")), "{svg} embedded");
    }
    let bytes = std::fs::read(dir.join("report").join("views.png")).unwrap();
    assert_eq!(&bytes[1..4], b"PNG");
    assert!(
        text.contains("](views.png)") && text.contains("1. reach_target episode 0 step 0"),
        "{text}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
