//! What every benchmark records about the machine beside its figures: the CPU model, the SIMD
//! features that tvve's code paths can use, the level its own kernels ran at, and the kernel
//! `gemm` chose for the matrix products, so that a figure says what produced it.

use serde_json::{Value, json};
use tvve_simd::SimdLevel;

/// The `machine` object of a benchmark's JSON.
pub fn machine() -> Value {
    json!({
        "cpu": cpu_model(),
        "simd_features": simd_features(),
        "simd_level": SimdLevel::active().name(),
        "gemm_kernel": gemm_kernel(),
    })
}

/// One line for the human-readable output, e.g. `AMD EPYC, SIMD avx512 (gemm avx512f)`.
pub fn summary() -> String {
    format!(
        "{}, SIMD {} (gemm {})",
        cpu_model(),
        SimdLevel::active(),
        gemm_kernel()
    )
}

/// The CPU's model name from `/proc/cpuinfo`, or the architecture where it cannot be read.
fn cpu_model() -> String {
    std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|info| {
            info.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split_once(':'))
                .map(|(_, v)| v.trim().to_owned())
        })
        .unwrap_or_else(|| std::env::consts::ARCH.to_owned())
}

/// The x86 features of the SIMD paths (tvve's levels, gemm's kernels, lower-precision dot
/// products) that this CPU has.
fn simd_features() -> Vec<&'static str> {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::is_x86_feature_detected as has;
        let all = [
            ("avx2", has!("avx2")),
            ("fma", has!("fma")),
            ("avx512f", has!("avx512f")),
            ("avx512bw", has!("avx512bw")),
            ("avx512dq", has!("avx512dq")),
            ("avx512vl", has!("avx512vl")),
            ("avx512vnni", has!("avx512vnni")),
            ("avx512bf16", has!("avx512bf16")),
        ];
        all.into_iter().filter(|f| f.1).map(|f| f.0).collect()
    }
    #[cfg(not(target_arch = "x86_64"))]
    Vec::new()
}

/// The micro-kernel family `gemm` 0.19 runs on this CPU: it is built with `x86-v4`, so it
/// takes AVX-512 where `avx512f` is detected, else AVX2 + FMA (its own run-time choice,
/// independent of `TVVE_SIMD`).
fn gemm_kernel() -> &'static str {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx512f") {
            return "avx512f";
        }
        if std::arch::is_x86_feature_detected!("fma") {
            return "fma";
        }
    }
    "scalar"
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The object names the active level and a non-empty CPU name.
    #[test]
    fn machine_names_the_level_and_the_cpu() {
        let m = machine();
        assert_eq!(m["simd_level"], SimdLevel::active().name());
        assert!(!m["cpu"].as_str().unwrap().is_empty());
        assert!(summary().contains(SimdLevel::active().name()));
    }
}
