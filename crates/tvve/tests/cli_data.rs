//! The `tvve data` commands end to end on a synthetic dataset: `inspect` summarises, reports a
//! broken episode and keeps going, and exits non-zero; `keyframes`, `pointcloud` and `cache` work.

use std::path::Path;
use std::process::{Command, Output};

fn tvve(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_tvve"))
        .args(args)
        .output()
        .unwrap()
}

fn json(out: &Output) -> serde_json::Value {
    serde_json::from_slice(&out.stdout)
        .unwrap_or_else(|e| panic!("{e}: {}", String::from_utf8_lossy(&out.stdout)))
}

#[test]
fn data_commands_on_a_synthetic_dataset() {
    let dir = std::env::temp_dir().join(format!("tvve-cli-data-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let root = dir.join("ds");
    let root_s = root.to_str().unwrap();
    assert!(
        tvve(&[
            "data",
            "synth",
            "--out",
            root_s,
            "--episodes",
            "3",
            "--size",
            "32"
        ])
        .status
        .success()
    );

    let ok = tvve(&["data", "inspect", root_s, "--json"]);
    assert!(
        ok.status.success(),
        "{}",
        String::from_utf8_lossy(&ok.stderr)
    );
    let report = json(&ok);
    let task = &report["tasks"]["synthetic_pick"];
    assert_eq!(task["episodes"], 3);
    assert_eq!(report["image_size"], serde_json::json!([32, 32]));
    assert_eq!(report["cameras"].as_array().unwrap().len(), 4);
    assert!(task["keyframes_mean"].as_f64().unwrap() >= 8.0);

    let ep0 = root.join("synthetic_pick/all_variations/episodes/episode0");
    let kf = tvve(&["data", "keyframes", ep0.to_str().unwrap(), "--json"]);
    let kf = json(&kf);
    let frames = kf["frames"].as_u64().unwrap();
    assert_eq!(
        kf["keyframes"].as_array().unwrap().last().unwrap().as_u64(),
        Some(frames - 1)
    );

    let ply = dir.join("ep0.ply");
    let out = tvve(&[
        "data",
        "pointcloud",
        ep0.to_str().unwrap(),
        "--frame",
        "0",
        "--out",
        ply.to_str().unwrap(),
        "--cameras",
        "front,overhead",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(tvve_geom::read_ply(&ply).unwrap().len(), 2 * 32 * 32);

    let cache = dir.join("pick.tvvecache");
    let out = tvve(&[
        "data",
        "cache",
        root_s,
        "--out",
        cache.to_str().unwrap(),
        "--json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(
        json(&out)["tasks"][0]["samples"].as_u64(),
        Some(3 * frames_per_episode_keyframes(&ep0))
    );

    // Episode 2's descriptions hold a pickled Observation (as RLBench's own test
    // assets do). That is a warning, not a problem: inspect succeeds and keyframes still work.
    let ep2 = root.join("synthetic_pick/all_variations/episodes/episode2");
    let observation = tvve_data::pickle::Value::object(
        "rlbench.backend.observation",
        "Observation",
        vec![("gripper_open".into(), tvve_data::pickle::Value::Float(1.0))],
    );
    std::fs::write(
        ep2.join("variation_descriptions.pkl"),
        tvve_data::pickle::write_pickle(&observation),
    )
    .unwrap();
    let warned = tvve(&["data", "inspect", root_s, "--json"]);
    assert!(
        warned.status.success(),
        "{}",
        String::from_utf8_lossy(&warned.stderr)
    );
    let report = json(&warned);
    assert_eq!(report["problems"], serde_json::json!([]));
    let warnings = report["warnings"].as_array().unwrap();
    assert_eq!(warnings.len(), 1, "{warnings:?}");
    assert_eq!(warnings[0]["kind"], "descriptions");
    assert!(
        warnings[0]["file"]
            .as_str()
            .unwrap()
            .ends_with("variation_descriptions.pkl")
    );
    assert!(
        warnings[0]["warning"]
            .as_str()
            .unwrap()
            .contains("holds a pickled rlbench.backend.observation.Observation, not a list of str; using the instruction \"synthetic pick\"")
    );
    let human = tvve(&["data", "inspect", root_s]);
    let stderr = String::from_utf8_lossy(&human.stderr);
    assert!(human.status.success(), "{stderr}");
    assert!(
        stderr.contains("warning: ")
            && stderr.contains("1 warning(s)")
            && !stderr.contains("problem: "),
        "{stderr}"
    );
    let kf = tvve(&["data", "keyframes", ep2.to_str().unwrap(), "--json"]);
    assert!(kf.status.success());
    assert!(String::from_utf8_lossy(&kf.stderr).contains("warning: "));

    // Break episode 1: inspect reports it, still summarises the other two, and fails at the end.
    std::fs::remove_file(
        root.join("synthetic_pick/all_variations/episodes/episode1/front_depth/0.png"),
    )
    .unwrap();
    let bad = tvve(&["data", "inspect", root_s, "--json"]);
    assert!(!bad.status.success());
    let report = json(&bad);
    assert_eq!(report["tasks"]["synthetic_pick"]["episodes"], 2);
    let problems = report["problems"].as_array().unwrap();
    assert_eq!(problems.len(), 1);
    assert!(
        problems[0]["problem"]
            .as_str()
            .unwrap()
            .contains("front_depth")
    );
    assert_eq!(
        report["warnings"].as_array().unwrap().len(),
        1,
        "kept apart"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

fn frames_per_episode_keyframes(ep: &Path) -> u64 {
    let kf = json(&tvve(&[
        "data",
        "keyframes",
        ep.to_str().unwrap(),
        "--json",
    ]));
    kf["keyframes"].as_array().unwrap().len() as u64
}
