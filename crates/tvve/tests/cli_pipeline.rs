//! The quickstart's path at smoke size, through the binary: `sim gen` -> `train` (all stages,
//! `tiny` config) -> `eval` (JSON) -> `viz` (PNGs and actions).

use std::process::Command;

fn tvve(args: &[&str]) -> (bool, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_tvve"))
        .args(args)
        .output()
        .expect("the binary runs");
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn demos_train_eval_viz() {
    let dir = std::env::temp_dir().join(format!("tvve-cli-pipeline-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let (data, run, viz) = (dir.join("data"), dir.join("run"), dir.join("viz"));
    let s = |p: &std::path::Path| p.to_str().unwrap().to_string();
    let (ok, _, err) = tvve(&[
        "sim",
        "gen",
        "--task",
        "reach_target",
        "--episodes",
        "2",
        "--out",
        &s(&data),
        "--size",
        "64",
    ]);
    assert!(ok, "{err}");
    let (ok, _, err) = tvve(&[
        "train",
        "--config",
        "tiny",
        "--data",
        &s(&data),
        "--out",
        &s(&run),
        "--stage",
        "all",
        "--steps",
        "2",
        "--batch",
        "2",
    ]);
    assert!(ok, "{err}");
    let (ok, out, err) = tvve(&[
        "eval",
        "--run",
        &s(&run),
        "--episodes",
        "1",
        "--repeats",
        "1",
        "--views",
        "learned,fixed",
        "--json",
    ]);
    assert!(ok, "{err}");
    let doc: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(doc["views"], "learned");
    assert_eq!(doc["compare"][1]["report"]["views"], "fixed");
    assert!(doc["latency_ms"]["mvt1"].as_f64().unwrap() > 0.0, "{out}");
    let episode = data.join("reach_target/all_variations/episodes/episode0");
    let (ok, out, err) = tvve(&[
        "viz",
        &s(&episode),
        "--frame",
        "0",
        "--run",
        &s(&run),
        "--out",
        &s(&viz),
    ]);
    assert!(ok, "{err}");
    let doc: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(doc["task"], "reach_target");
    assert_eq!(doc["actions"].as_array().unwrap().len(), 2);
    assert!(viz.join("fixed_views.png").is_file() && viz.join("learned_views.png").is_file());
    let (ok, _, err) = tvve(&[
        "viz",
        &s(&episode),
        "--frame",
        "9999",
        "--run",
        &s(&run),
        "--out",
        &s(&viz),
    ]);
    assert!(!ok && err.contains("--frame 9999"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}
