//! `tvve train` input errors: a missing or empty data folder and an unknown stage are refused
//! with a message naming what is wrong.

use std::process::Command;

fn tvve(args: &[&str]) -> (bool, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_tvve"))
        .args(args)
        .output()
        .expect("the binary runs");
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn bad_data_and_stage_are_named() {
    let run = std::env::temp_dir().join(format!("tvve-cli-train-{}", std::process::id()));
    let run = run.to_str().unwrap();
    let (ok, err) = tvve(&["train", "--data", "/no/such/data", "--out", run]);
    assert!(!ok && err.contains("/no/such/data"), "{err}");
    let empty = std::env::temp_dir().join(format!("tvve-cli-empty-{}", std::process::id()));
    std::fs::create_dir_all(&empty).unwrap();
    let (ok, err) = tvve(&["train", "--data", empty.to_str().unwrap(), "--out", run]);
    assert!(!ok && err.contains("no episodes"), "{err}");
    let (ok, err) = tvve(&[
        "train",
        "--data",
        empty.to_str().unwrap(),
        "--out",
        run,
        "--stage",
        "5",
    ]);
    assert!(!ok && err.contains("expected 1, 2, 3 or all"), "{err}");
    let (ok, err) = tvve(&[
        "train",
        "--config",
        "/no/such.toml",
        "--data",
        ".",
        "--out",
        run,
    ]);
    assert!(!ok && err.contains("/no/such.toml"), "{err}");
    std::fs::remove_dir_all(empty).unwrap();
}
