//! The fused ops held to burn's standard ops through the public API (forward and gradients), at
//! the SIMD level of the test binary that includes this module: `at_portable_level` (the
//! plain-Rust path, on every host), `at_avx2_level` and `at_avx512_level`. Each
//! test first calls [`at_level`], which fixes the process's level to the binary's before any
//! kernel runs and checks that the kernels' dispatch really runs at it.

mod activations;
mod attention;

/// Makes this process run at the level the binary names (`crate::level`), and checks it does;
/// `false` where the CPU lacks that level, and the test then passes without running.
pub fn at_level() -> bool {
    tvve_simd::force_level_or_skip(crate::level())
}

/// Asserts that `a` and `b` agree element by element within `tol` (relative above 1 in
/// magnitude), naming `what`, the first element that does not, and the largest difference.
pub fn assert_close(a: &[f32], b: &[f32], tol: f32, what: &str) {
    assert_eq!(a.len(), b.len(), "{what}: sizes");
    let error = |(x, y): (&f32, &f32)| (x - y).abs() / y.abs().max(1.0);
    let worst = a.iter().zip(b).map(error).fold(0.0f32, f32::max);
    if let Some(i) = a
        .iter()
        .zip(b)
        .position(|p| error(p).is_nan() || error(p) > tol)
    {
        panic!(
            "{what}[{i}]: {} vs {} (largest scaled difference {worst}, tolerance {tol})",
            a[i], b[i]
        );
    }
}
