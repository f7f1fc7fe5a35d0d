//! Farthest point sampling at the avx512 SIMD level: AVX-512 F/BW/DQ/VL, where the CPU has them.

mod fps_levels;

use tvve_simd::SimdLevel;

/// The level every test of this binary runs at.
fn level() -> SimdLevel {
    SimdLevel::Avx512
}
