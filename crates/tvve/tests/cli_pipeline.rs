//! The quickstart's path at smoke size, through the binary: `sim gen` -> `train` (all stages,
//! `tiny` config) -> `eval` (JSON) -> `run export` (evaluated again, the same results) -> `viz`
//! (PNGs and actions), and `--rerun` on both: a Rerun file with the `rerun` feature, an error
//! that says how to get it without.

mod common;

use common::tvve;

#[test]
fn demos_train_eval_viz() {
    let dir = std::env::temp_dir().join(format!("tvve-cli-pipeline-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let (data, run, viz) = (dir.join("data"), dir.join("run"), dir.join("viz"));
    let s = |p: &std::path::Path| p.to_str().unwrap().to_string();
    common::two_demos(&data);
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
    // One episode per task, learned against fixed views, as JSON.
    let eval_json = |run: &std::path::Path| {
        let (ok, out, err) = tvve(&[
            "eval",
            "--run",
            &s(run),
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
        (doc, out)
    };
    let (doc, out) = eval_json(&run);
    assert_eq!(doc["views"], "learned");
    assert_eq!(doc["compare"][1]["report"]["views"], "fixed");
    assert!(doc["latency_ms"]["mvt1"].as_f64().unwrap() > 0.0, "{out}");
    // The run exported for sharing acts exactly as the run: the same episodes, the same results.
    let exported = dir.join("exported");
    let (ok, out, err) = tvve(&[
        "run",
        "export",
        "--run",
        &s(&run),
        "--out",
        &s(&exported),
        "--json",
    ]);
    assert!(ok, "{err}");
    let info: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(info["stage"], 3, "{out}");
    let (again, _) = eval_json(&exported);
    for key in ["tasks", "outcomes", "mean"] {
        assert_eq!(again[key], doc[key], "{key}");
    }
    assert_eq!(
        again["compare"][1]["report"]["tasks"],
        doc["compare"][1]["report"]["tasks"]
    );
    let (ok, _, err) = tvve(&["run", "export", "--run", &s(&run), "--out", &s(&exported)]);
    assert!(!ok && err.contains("not empty"), "{err}");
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

    let recordings = [dir.join("eval.rrd"), dir.join("viz.rrd")];
    let (eval_ok, _, eval_err) = tvve(&[
        "eval",
        "--run",
        &s(&run),
        "--episodes",
        "1",
        "--repeats",
        "1",
        "--rerun",
        &s(&recordings[0]),
    ]);
    let (viz_ok, _, viz_err) = tvve(&[
        "viz",
        &s(&episode),
        "--run",
        &s(&run),
        "--out",
        &s(&viz),
        "--rerun",
        &s(&recordings[1]),
    ]);
    for (ok, err, file) in [
        (eval_ok, eval_err, &recordings[0]),
        (viz_ok, viz_err, &recordings[1]),
    ] {
        if cfg!(feature = "rerun") {
            assert!(ok, "{err}");
            let bytes = std::fs::read(file).unwrap();
            // Rerun's file header: the `RRF2` four-character code.
            assert!(
                bytes.len() > 10_000 && bytes.starts_with(b"RRF2"),
                "{}",
                bytes.len()
            );
        } else {
            assert!(!ok && err.contains("--features rerun"), "{err}");
            assert!(!file.exists());
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}
