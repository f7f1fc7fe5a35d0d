//! What the fused CPU kernels share: run-time SIMD dispatch (`tvve_simd`'s) and reductions
//! written with independent accumulators so that they vectorise.

use std::mem::MaybeUninit;

use super::gemm::{filled, uninit};

/// Lanes of the hand-unrolled reductions (one AVX register of f32).
pub const LANES: usize = 8;

/// `max` over a slice with `LANES` independent accumulators, so that it vectorises.
#[inline(always)]
pub fn max_of(xs: &[f32]) -> f32 {
    let mut acc = [f32::NEG_INFINITY; LANES];
    let chunks = xs.chunks_exact(LANES);
    let tail = chunks.remainder();
    for c in chunks {
        for j in 0..LANES {
            acc[j] = if c[j] > acc[j] { c[j] } else { acc[j] };
        }
    }
    let mut m = tail
        .iter()
        .fold(f32::NEG_INFINITY, |m, &x| if x > m { x } else { m });
    for a in acc {
        m = if a > m { a } else { m };
    }
    m
}

/// `sum` with `LANES` accumulators.
#[inline(always)]
pub fn sum_of(xs: &[f32]) -> f32 {
    let mut acc = [0.0f32; LANES];
    let chunks = xs.chunks_exact(LANES);
    let tail: f32 = chunks.remainder().iter().sum();
    for c in chunks {
        for j in 0..LANES {
            acc[j] += c[j];
        }
    }
    acc.iter().sum::<f32>() + tail
}

/// `sum(a * b)` with `LANES` accumulators.
#[inline(always)]
pub fn dot_of(a: &[f32], b: &[f32]) -> f32 {
    let mut acc = [0.0f32; LANES];
    let (ac, bc) = (a.chunks_exact(LANES), b.chunks_exact(LANES));
    let tail: f32 = ac
        .remainder()
        .iter()
        .zip(bc.remainder())
        .map(|(x, y)| x * y)
        .sum();
    for (x, y) in ac.zip(bc) {
        for j in 0..LANES {
            acc[j] += x[j] * y[j];
        }
    }
    acc.iter().sum::<f32>() + tail
}

/// `acc += v`, element by element (summing per-task partial results in task order).
pub fn add_into(acc: &mut [f32], v: &[f32]) {
    for (a, &x) in acc.iter_mut().zip(v) {
        *a += x;
    }
}

/// The element-wise sum of per-task partial results of `len` elements, added in task order (a
/// fixed order, so the sum does not depend on which thread computed which part).
pub fn sum_in_order(partials: Vec<Vec<f32>>, len: usize) -> Vec<f32> {
    let mut parts = partials.into_iter();
    let mut sum = parts.next().unwrap_or_else(|| vec![0.0; len]);
    for p in parts {
        add_into(&mut sum, &p);
    }
    sum
}

/// `f(x chunk, y chunk)` over `chunk`-element pieces on rayon's threads, into a new buffer of
/// `x.len()` (the element-wise kernels' forward). `f` must write every element of its output
/// chunk: the buffer is not zeroed first (a pass over it that `perf` counted as `memset`).
pub fn par_map(
    x: &[f32],
    chunk: usize,
    f: impl Fn(&[f32], &mut [MaybeUninit<f32>]) + Sync,
) -> Vec<f32> {
    use rayon::prelude::*;
    let mut y = uninit(x.len());
    y.spare_capacity_mut()[..x.len()]
        .par_chunks_mut(chunk)
        .zip(x.par_chunks(chunk))
        .for_each(|(yc, xc)| f(xc, yc));
    // SAFETY: the chunks cover the buffer and `f` writes all of each (its contract).
    unsafe { filled(y, x.len()) }
}

/// `f(a chunk, b chunk, out chunk)` over `chunk`-element pieces on rayon's threads (the
/// element-wise kernels' backward); `what` names the kernel if the sizes differ. `f` must write
/// every element of its output chunk, as for [`par_map`].
pub fn par_map2(
    a: &[f32],
    b: &[f32],
    chunk: usize,
    what: &str,
    f: impl Fn(&[f32], &[f32], &mut [MaybeUninit<f32>]) + Sync,
) -> Vec<f32> {
    use rayon::prelude::*;
    assert_eq!(a.len(), b.len(), "{what}: operand sizes differ");
    let mut out = uninit(a.len());
    out.spare_capacity_mut()[..a.len()]
        .par_chunks_mut(chunk)
        .zip(a.par_chunks(chunk).zip(b.par_chunks(chunk)))
        .for_each(|(oc, (ac, bc))| f(ac, bc, oc));
    // SAFETY: as in `par_map`.
    unsafe { filled(out, a.len()) }
}

pub(crate) use tvve_simd::simd_dispatched as dispatched;
