//! `--device vulkan` through the binary. With the `vulkan` feature: demos -> `train` (stage 1,
//! `tiny`) -> `eval` -> `bench train`, all on the Vulkan device (in CI, Mesa's software device,
//! which `.ci/run` installs and requires with `TVVE_REQUIRE_VULKAN=1`). Without the feature:
//! the error that says how to build it.

mod common;

use common::tvve;

#[test]
fn train_eval_and_bench_on_the_vulkan_device() {
    let dir = std::env::temp_dir().join(format!("tvve-cli-vulkan-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let (data, run) = (dir.join("data"), dir.join("run"));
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
        "--steps",
        "2",
        "--batch",
        "2",
        "--device",
        "vulkan",
    ]);
    if !cfg!(feature = "vulkan") {
        assert!(!ok && err.contains("--features vulkan"), "{err}");
        return;
    }
    if !ok
        && err.contains("no usable Vulkan adapter")
        && std::env::var_os("TVVE_REQUIRE_VULKAN").is_none()
    {
        eprintln!("skipped: {err}");
        return;
    }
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
        "fixed",
        "--json",
        "--device",
        "vulkan",
    ]);
    assert!(ok, "{err}");
    let doc: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert!(doc["latency_ms"]["mvt1"].as_f64().unwrap() > 0.0, "{out}");
    let (ok, out, err) = tvve(&[
        "bench", "train", "--config", "tiny", "--steps", "2", "--batch", "2", "--json", "--device",
        "vulkan",
    ]);
    assert!(ok, "{err}");
    let doc: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(doc["device"], "vulkan");
    assert!(doc["samples_per_s"].as_f64().unwrap() > 0.0, "{out}");
    for l in doc["losses"].as_array().unwrap() {
        assert!(l.as_f64().unwrap().is_finite(), "{out}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
