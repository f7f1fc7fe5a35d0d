//! `tvve eval` from the command line: the documented `--json` keys for a baseline, JSON files
//! merged by `--compare` with an average rank, and input errors that name the option.

mod common;

use common::tvve;

#[test]
fn expert_json_has_the_documented_keys_and_compares() {
    let dir = std::env::temp_dir().join(format!("tvve-cli-eval-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let base = [
        "eval",
        "--tasks",
        "reach_target",
        "--episodes",
        "2",
        "--repeats",
        "2",
    ];
    let (ok, out, err) = tvve(&[&base[..], &["--policy", "expert", "--json"]].concat());
    assert!(ok, "{err}");
    let doc: serde_json::Value = serde_json::from_str(&out).unwrap();
    for key in ["tasks", "mean", "views", "suite", "latency_ms"] {
        assert!(doc.get(key).is_some(), "missing {key}: {out}");
    }
    let task = &doc["tasks"]["reach_target"];
    for key in ["success_mean", "success_std", "episodes"] {
        assert!(task.get(key).is_some(), "missing tasks.reach_target.{key}");
    }
    assert_eq!(task["episodes"], 4);

    let expert = dir.join("expert.json");
    let random = dir.join("random.json");
    for (policy, file) in [("expert", &expert), ("random", &random)] {
        let (ok, _, err) = tvve(
            &[
                &base[..],
                &["--policy", policy, "--json", file.to_str().unwrap()],
            ]
            .concat(),
        );
        assert!(ok, "{err}");
    }
    let list = format!("{},{}", expert.display(), random.display());
    let report = dir.join("report");
    let (ok, out, err) = tvve(&[
        "eval",
        "--compare",
        &list,
        "--json",
        "--report",
        report.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    let doc: serde_json::Value = serde_json::from_str(&out).unwrap();
    let compare = doc["compare"].as_array().unwrap();
    assert_eq!(compare.len(), 2);
    let expert_rank = compare[0]["average_rank"].as_f64().unwrap();
    let random_rank = compare[1]["average_rank"].as_f64().unwrap();
    assert!(expert_rank <= random_rank, "{out}");
    assert!(report.join("report.md").is_file() && report.join("success.svg").is_file());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_options_are_named() {
    let (ok, _, err) = tvve(&["eval", "--policy", "expert", "--suite", "fog"]);
    assert!(
        !ok && err.contains("--suite") && err.contains("fog"),
        "{err}"
    );
    let (ok, _, err) = tvve(&["eval", "--policy", "expert", "--tasks", "fly_away"]);
    assert!(!ok && err.contains("fly_away"), "{err}");
    let (ok, _, err) = tvve(&["eval", "--run", "/no/such/run"]);
    assert!(!ok && err.contains("/no/such/run"), "{err}");
    let (ok, _, err) = tvve(&["eval", "--policy", "oracle"]);
    assert!(!ok && err.contains("oracle"), "{err}");
}

#[test]
fn expert_noise_flags_are_checked_and_reported() {
    let base = [
        "eval",
        "--policy",
        "expert",
        "--tasks",
        "reach_target",
        "--episodes",
        "2",
        "--repeats",
        "1",
        "--json",
    ];
    let (ok, out, err) = tvve(&[&base[..], &["--noise-mm", "2", "--noise-deg", "1.5"]].concat());
    assert!(ok, "{err}");
    let doc: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(doc["expert_noise"]["mm"], 2.0, "{out}");
    assert_eq!(doc["expert_noise"]["deg"], 1.5, "{out}");
    for key in ["tasks", "mean", "views", "suite", "latency_ms", "outcomes"] {
        assert!(doc.get(key).is_some(), "missing {key}: {out}");
    }
    // Without the flags the expert reports zero noise; the same flags give the same document.
    let (ok, plain, err) = tvve(&base);
    assert!(ok, "{err}");
    let plain: serde_json::Value = serde_json::from_str(&plain).unwrap();
    assert_eq!(
        plain["expert_noise"],
        serde_json::json!({"mm": 0.0, "deg": 0.0})
    );
    let (ok, again, err) = tvve(&[&base[..], &["--noise-mm", "2", "--noise-deg", "1.5"]].concat());
    assert!(ok, "{err}");
    let again: serde_json::Value = serde_json::from_str(&again).unwrap();
    assert_eq!(doc["tasks"], again["tasks"]);

    for (flag, value) in [
        ("--noise-mm", "-1"),
        ("--noise-deg", "-0.5"),
        ("--noise-mm", "NaN"),
        ("--noise-deg", "inf"),
    ] {
        let (ok, _, err) = tvve(&[&base[..], &[flag, value]].concat());
        assert!(
            !ok && err.contains(flag) && err.contains(value),
            "{flag} {value}: {err}"
        );
    }
    let (ok, _, err) = tvve(&["eval", "--policy", "random", "--noise-mm", "5"]);
    assert!(
        !ok && err.contains("--noise-mm") && err.contains("expert"),
        "{err}"
    );
    let (ok, _, err) = tvve(&["eval", "--run", "/no/such/run", "--noise-deg", "5"]);
    assert!(
        !ok && err.contains("--noise-deg") && err.contains("expert"),
        "{err}"
    );
}
