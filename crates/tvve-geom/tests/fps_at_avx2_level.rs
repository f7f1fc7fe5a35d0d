//! Farthest point sampling at the avx2 SIMD level: AVX2 + FMA, where the CPU has it.

mod fps_levels;

use tvve_simd::SimdLevel;

/// The level every test of this binary runs at.
fn level() -> SimdLevel {
    SimdLevel::Avx2
}
