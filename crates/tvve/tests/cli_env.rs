//! Environment variables the binary reads are outside input: a bad value is refused up front
//! with a message naming the variable and the value, never a panic inside a kernel.

use std::process::Command;

#[test]
fn a_bad_simd_level_is_refused_by_name() {
    for value in ["avx9000", "fast"] {
        let out = Command::new(env!("CARGO_BIN_EXE_tvve"))
            .args(["sim", "tasks"])
            .env("TVVE_SIMD", value)
            .output()
            .expect("the binary runs");
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{err}");
        assert!(
            err.contains("TVVE_SIMD") && err.contains(value) && !err.contains("panicked"),
            "{err}"
        );
    }
    let out = Command::new(env!("CARGO_BIN_EXE_tvve"))
        .args(["sim", "tasks"])
        .env("TVVE_SIMD", "portable")
        .output()
        .expect("the binary runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// `--precision` names what it got when the value is unknown, before any work starts.
#[test]
fn a_bad_precision_is_refused_by_name() {
    let out = Command::new(env!("CARGO_BIN_EXE_tvve"))
        .args([
            "bench",
            "model",
            "--configs",
            "small",
            "--precision",
            "int3",
        ])
        .output()
        .expect("the binary runs");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{err}");
    assert!(
        err.contains("--precision") && err.contains("int3") && !err.contains("panicked"),
        "{err}"
    );
}
