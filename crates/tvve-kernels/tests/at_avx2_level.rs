//! The kernels' equivalence tests at the AVX2 + FMA level, where the CPU has it (also on
//! AVX-512 hosts, whose default is the wider level); `at_portable_level` and `at_avx512_level`
//! run the same tests at the other levels.

mod equivalence;

use tvve_simd::SimdLevel;

/// The level every test of this binary runs at.
fn level() -> SimdLevel {
    SimdLevel::Avx2
}
