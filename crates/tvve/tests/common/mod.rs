//! What the CLI tests share: running the binary, and the two-demo dataset of the smoke runs.

#![allow(dead_code)]

use std::path::Path;
use std::process::Command;

/// Runs `tvve ARGS`: (success, stdout, stderr).
pub fn tvve(args: &[&str]) -> (bool, String, String) {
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

/// Two expert reach_target demos with 64² cameras in `out` (`tvve sim gen`).
pub fn two_demos(out: &Path) {
    let (ok, _, err) = tvve(&[
        "sim",
        "gen",
        "--task",
        "reach_target",
        "--episodes",
        "2",
        "--out",
        out.to_str().unwrap(),
        "--size",
        "64",
    ]);
    assert!(ok, "{err}");
}
