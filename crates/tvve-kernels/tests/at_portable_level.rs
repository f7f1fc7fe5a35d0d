//! The kernels' equivalence tests at the portable SIMD level, whatever the CPU has: the
//! plain-Rust path that hosts without AVX2 run, checked on every host (with `at_detected_level`
//! the two levels of an AVX2 host are both tested).

mod equivalence;

use tvve_simd::SimdLevel;

/// The level every test of this binary runs at.
fn level() -> SimdLevel {
    SimdLevel::Portable
}
