//! Farthest point sampling at the portable SIMD level, on every host: the plain-Rust path that
//! hosts without AVX2 run.

mod fps_levels;

use tvve_simd::SimdLevel;

/// The level every test of this binary runs at.
fn level() -> SimdLevel {
    SimdLevel::Portable
}
