//! The kernels' equivalence tests at the best SIMD level the CPU has (AVX2 + FMA on most x86-64
//! hosts), whatever `TVVE_SIMD` says; `at_portable_level` runs the same tests portably.

mod equivalence;

use tvve_simd::SimdLevel;

/// The level every test of this binary runs at.
fn level() -> SimdLevel {
    SimdLevel::detected()
}
