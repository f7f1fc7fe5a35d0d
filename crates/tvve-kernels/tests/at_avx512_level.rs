//! The kernels' equivalence tests at the AVX-512 level (F/BW/DQ/VL), where the CPU has it;
//! `at_portable_level` and `at_avx2_level` run the same tests at the other levels.

mod equivalence;

use tvve_simd::SimdLevel;

/// The level every test of this binary runs at.
fn level() -> SimdLevel {
    SimdLevel::Avx512
}
