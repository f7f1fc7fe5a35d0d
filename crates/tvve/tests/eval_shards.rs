//! `tvve eval --shard I/N` and `tvve eval merge` through the binary: three shards merged give
//! byte for byte the JSON of the unsharded evaluation, and a shard without `--json` is refused
//! before any episode runs.

use std::path::Path;
use std::process::Command;

fn tvve(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_tvve"))
        .args(args)
        .output()
        .expect("the binary runs")
}

fn ok(args: &[&str]) {
    let out = tvve(args);
    assert!(
        out.status.success(),
        "tvve {}: {}",
        args.join(" "),
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn merged_shards_equal_the_unsharded_json_byte_for_byte() {
    let dir = std::env::temp_dir().join(format!("tvve-eval-shards-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = |name: &str| dir.join(name).to_string_lossy().into_owned();
    let common = [
        "eval",
        "--policy",
        "random",
        "--tasks",
        "reach_target,push_buttons",
        "--episodes",
        "3",
        "--repeats",
        "2",
        "--seed",
        "4",
    ];
    let full = path("full.json");
    ok(&[&common[..], &["--json", &full]].concat());
    let mut shards = Vec::new();
    for i in 0..3 {
        let file = path(&format!("shard{i}.json"));
        let shard = format!("{i}/3");
        ok(&[&common[..], &["--shard", &shard, "--json", &file]].concat());
        shards.push(file);
    }
    let merged = path("merged.json");
    shards.reverse();
    let mut args = vec!["eval", "merge"];
    args.extend(shards.iter().map(String::as_str));
    args.extend(["--json", &merged]);
    ok(&args);
    let read = |p: &str| std::fs::read(Path::new(p)).unwrap();
    assert!(
        read(&full) == read(&merged),
        "merged JSON differs from the unsharded one"
    );
    // Two of three shards are refused, naming the missing one.
    let out = tvve(&["eval", "merge", &shards[0], &shards[1]]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && err.contains("is missing"), "{err}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_shard_needs_json() {
    let out = tvve(&[
        "eval",
        "--policy",
        "random",
        "--tasks",
        "reach_target",
        "--shard",
        "0/2",
    ]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && err.contains("--json"), "{err}");
    let out = tvve(&[
        "eval", "--policy", "random", "--shard", "2/2", "--json", "x.json",
    ]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && err.contains("2/2"), "{err}");
}
