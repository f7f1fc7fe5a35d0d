//! The kernels' equivalence tests at the portable SIMD level, whatever the CPU has: the
//! plain-Rust path that hosts without AVX2 run, checked on every host (`at_avx2_level` and
//! `at_avx512_level` test the wider levels where the CPU has them).

mod equivalence;

use tvve_simd::SimdLevel;

/// The level every test of this binary runs at.
fn level() -> SimdLevel {
    SimdLevel::Portable
}
