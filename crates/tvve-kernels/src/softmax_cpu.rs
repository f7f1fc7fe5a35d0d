//! The CPU kernels behind [`super::softmax`] on the `flex` backend: one pass per softmax
//! group with a vectorisable exponential. burn-flex's own fused softmax calls the scalar libm
//! `expf` per element (its comment: macerator has no SIMD exp), which left the exponentials at
//! ~6 % of a `small` training step; here `exp` is a branch-free polynomial that the compiler
//! vectorises (AVX-512 or AVX2 where the CPU has it, chosen at run time as in `tvve-render`), over each
//! row in two passes ([`super::exp`]).
//!
//! A tensor is seen as `[outer, len, inner]` around the softmax axis (`len` long): with
//! `inner == 1` (the last axis: attention scores) each row is contiguous; otherwise (the convex
//! upsampler's 9 neighbours) the kernel vectorises across `inner`. No transposed copy either way.

use rayon::prelude::*;

use super::exp::{ExpScratch, exp_f32, exp_in_place};
use super::simd::{dispatched, dot_of, max_of, sum_of};

/// Elements per rayon task (a few L2-sized pieces of work per thread on a 2-core machine).
const TASK_ELEMS: usize = 1 << 15;

/// `row <- exp(row - max(row))`, returning the max and the sum of the new values. Separate
/// passes (max, the two-pass exponentials, then [`sum_of`]): written as one loop with lane
/// accumulators, the compiler no longer vectorised the exponential (`perf`: 15 % of a `small`
/// inference step, from 8.5 %).
#[inline(always)]
fn exp_shifted_sum(row: &mut [f32], scratch: &mut ExpScratch) -> (f32, f32) {
    let m = max_of(row);
    exp_in_place(row, m, 1.0, scratch);
    (m, sum_of(row))
}

dispatched! {
    /// Softmax of each contiguous row of `len` values.
    fn rows_forward(x: &[f32], y: &mut [f32], len: usize) {
        let mut scratch = ExpScratch::new();
        for (xr, yr) in x.chunks_exact(len).zip(y.chunks_exact_mut(len)) {
            yr.copy_from_slice(xr);
            let inv = 1.0 / exp_shifted_sum(yr, &mut scratch).1;
            for o in yr.iter_mut() {
                *o *= inv;
            }
        }
    }
}

dispatched! {
    /// Softmax over the middle axis of `[groups, len, inner]` blocks; `scratch` holds `2 inner`.
    fn strided_forward(x: &[f32], y: &mut [f32], len: usize, inner: usize, scratch: &mut [f32]) {
        let (m, s) = scratch.split_at_mut(inner);
        for (xg, yg) in x.chunks_exact(len * inner).zip(y.chunks_exact_mut(len * inner)) {
            m.fill(f32::NEG_INFINITY);
            for xr in xg.chunks_exact(inner) {
                for (a, &v) in m.iter_mut().zip(xr) {
                    *a = if v > *a { v } else { *a };
                }
            }
            s.fill(0.0);
            for (xr, yr) in xg.chunks_exact(inner).zip(yg.chunks_exact_mut(inner)) {
                for (((o, &v), &a), t) in yr.iter_mut().zip(xr).zip(m.iter()).zip(s.iter_mut()) {
                    *o = exp_f32(v - a);
                    *t += *o;
                }
            }
            for v in s.iter_mut() {
                *v = 1.0 / *v;
            }
            for yr in yg.chunks_exact_mut(inner) {
                for (o, &t) in yr.iter_mut().zip(s.iter()) {
                    *o *= t;
                }
            }
        }
    }
}

dispatched! {
    /// `dx = y (g - sum(g y))` for each contiguous row of `len` values.
    fn rows_backward(y: &[f32], g: &[f32], dx: &mut [f32], len: usize) {
        for ((yr, gr), dr) in y.chunks_exact(len).zip(g.chunks_exact(len)).zip(dx.chunks_exact_mut(len)) {
            let dot = dot_of(yr, gr);
            for ((o, &a), &b) in dr.iter_mut().zip(yr).zip(gr) {
                *o = a * (b - dot);
            }
        }
    }
}

dispatched! {
    /// The backward over the middle axis of `[groups, len, inner]` blocks; `scratch`: `inner`.
    fn strided_backward(y: &[f32], g: &[f32], dx: &mut [f32], len: usize, inner: usize, scratch: &mut [f32]) {
        let block = len * inner;
        for ((yg, gg), dg) in y.chunks_exact(block).zip(g.chunks_exact(block)).zip(dx.chunks_exact_mut(block)) {
            scratch.fill(0.0);
            for (yr, gr) in yg.chunks_exact(inner).zip(gg.chunks_exact(inner)) {
                for ((t, &a), &b) in scratch.iter_mut().zip(yr).zip(gr) {
                    *t += a * b;
                }
            }
            for ((yr, gr), dr) in yg.chunks_exact(inner).zip(gg.chunks_exact(inner)).zip(dg.chunks_exact_mut(inner)) {
                for (((o, &a), &b), &t) in dr.iter_mut().zip(yr).zip(gr).zip(scratch.iter()) {
                    *o = a * (b - t);
                }
            }
        }
    }
}

dispatched! {
    /// Softmax of each contiguous row of `len` values, in place (the attention kernel's
    /// scores), with each row's max and `1 / sum` written to `stats` (two values per row):
    /// what [`rows_from_stats`] needs to give the same probabilities again.
    pub(super) fn rows_in_place(s: &mut [f32], len: usize, stats: &mut [f32]) {
        let mut scratch = ExpScratch::new();
        for (row, st) in s.chunks_exact_mut(len).zip(stats.chunks_exact_mut(2)) {
            let (m, sum) = exp_shifted_sum(row, &mut scratch);
            let inv = 1.0 / sum;
            for v in row.iter_mut() {
                *v *= inv;
            }
            (st[0], st[1]) = (m, inv);
        }
    }
}

dispatched! {
    /// The probabilities of [`rows_in_place`] again, from the same scores and its `stats`:
    /// `exp(s - max) * (1 / sum)`, the same two roundings, so bit for bit the same values.
    pub(super) fn rows_from_stats(s: &mut [f32], len: usize, stats: &[f32]) {
        let mut scratch = ExpScratch::new();
        for (row, st) in s.chunks_exact_mut(len).zip(stats.chunks_exact(2)) {
            exp_in_place(row, st[0], st[1], &mut scratch);
        }
    }
}

dispatched! {
    /// The unnormalised softmax of each contiguous row of `len` values, in place, with
    /// `1 / sum` of each row in `inv`: the attention kernel's inference path scales its
    /// `dk`-wide output rows by `inv` instead of its `s2`-wide score rows.
    pub(super) fn rows_exp_in_place(s: &mut [f32], len: usize, inv: &mut [f32]) {
        let mut scratch = ExpScratch::new();
        for (row, i) in s.chunks_exact_mut(len).zip(inv.iter_mut()) {
            *i = 1.0 / exp_shifted_sum(row, &mut scratch).1;
        }
    }
}

dispatched! {
    /// `g <- y (g - sum(g y))` for each contiguous row of `len` values, in place in `g`.
    pub(super) fn rows_backward_in_place(y: &[f32], g: &mut [f32], len: usize) {
        for (yr, gr) in y.chunks_exact(len).zip(g.chunks_exact_mut(len)) {
            let dot = dot_of(yr, gr);
            for (o, &a) in gr.iter_mut().zip(yr) {
                *o = a * (*o - dot);
            }
        }
    }
}

/// Whole softmax groups per rayon task.
fn groups_per_task(group: usize) -> usize {
    (TASK_ELEMS / group.max(1)).max(1)
}

/// Softmax of `x` viewed as `[outer, len, inner]` over its middle axis.
pub fn forward(x: &[f32], len: usize, inner: usize) -> Vec<f32> {
    let mut y = vec![0.0f32; x.len()];
    if len == 0 || x.is_empty() {
        return y;
    }
    let group = len * inner;
    let chunk = groups_per_task(group) * group;
    y.par_chunks_mut(chunk)
        .zip(x.par_chunks(chunk))
        .for_each(|(yc, xc)| {
            if inner == 1 {
                rows_forward(xc, yc, len);
            } else {
                let mut scratch = vec![0.0f32; 2 * inner];
                strided_forward(xc, yc, len, inner, &mut scratch);
            }
        });
    y
}

/// The input gradient of [`forward`] from its output `y` and output gradient `g`.
pub fn backward(y: &[f32], g: &[f32], len: usize, inner: usize) -> Vec<f32> {
    assert_eq!(
        y.len(),
        g.len(),
        "softmax backward: output and gradient sizes differ"
    );
    let mut dx = vec![0.0f32; y.len()];
    if len == 0 || y.is_empty() {
        return dx;
    }
    let group = len * inner;
    let chunk = groups_per_task(group) * group;
    dx.par_chunks_mut(chunk)
        .zip(y.par_chunks(chunk).zip(g.par_chunks(chunk)))
        .for_each(|(dc, (yc, gc))| {
            if inner == 1 {
                rows_backward(yc, gc, dc, len);
            } else {
                let mut scratch = vec![0.0f32; inner];
                strided_backward(yc, gc, dc, len, inner, &mut scratch);
            }
        });
    dx
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        /// Forward and backward agree with the textbook formulas on any layout.
        #[test]
        fn kernels_match_the_formulas(
            outer in 1usize..4, len in 1usize..20, inner in 1usize..12, seed in 0u64..1000,
        ) {
            let n = outer * len * inner;
            let mut rng = tvve_geom::SeededRng::new(seed);
            let x: Vec<f32> = (0..n).map(|_| rng.uniform(-8.0, 8.0) as f32).collect();
            let g: Vec<f32> = (0..n).map(|_| rng.uniform(-1.0, 1.0) as f32).collect();
            let y = forward(&x, len, inner);
            let dx = backward(&y, &g, len, inner);
            for o in 0..outer {
                for i in 0..inner {
                    let at = |k: usize| o * len * inner + k * inner + i;
                    let m = (0..len).map(|k| x[at(k)]).fold(f32::NEG_INFINITY, f32::max);
                    let z: f64 = (0..len).map(|k| ((x[at(k)] - m) as f64).exp()).sum();
                    let dot: f64 = (0..len).map(|k| (g[at(k)] * y[at(k)]) as f64).sum();
                    for k in 0..len {
                        let want = ((x[at(k)] - m) as f64).exp() / z;
                        prop_assert!((y[at(k)] as f64 - want).abs() < 1e-6);
                        let want_dx = y[at(k)] as f64 * (g[at(k)] as f64 - dot);
                        prop_assert!((dx[at(k)] as f64 - want_dx).abs() < 1e-6);
                    }
                }
            }
        }
    }

    proptest! {
        /// The attention backward's recomputed probabilities are the forward's, bit for bit
        /// (its gradients then match what keeping the probabilities gave).
        #[test]
        fn probabilities_from_stats_are_bit_identical(
            rows in 1usize..6, len in 1usize..40, seed in 0u64..1000,
        ) {
            let mut rng = tvve_geom::SeededRng::new(seed);
            let scores: Vec<f32> = (0..rows * len).map(|_| rng.uniform(-30.0, 30.0) as f32).collect();
            let (mut p, mut stats) = (scores.clone(), vec![0.0; 2 * rows]);
            rows_in_place(&mut p, len, &mut stats);
            let mut again = scores;
            rows_from_stats(&mut again, len, &stats);
            for (a, b) in p.iter().zip(&again) {
                prop_assert_eq!(a.to_bits(), b.to_bits());
            }
        }
    }

    #[test]
    fn masked_scores_get_exactly_zero_weight() {
        let y = forward(&[0.0, -1.0e4, 1.0, -1.0e4], 4, 1);
        assert_eq!((y[1], y[3]), (0.0, 0.0));
        assert!((y[0] + y[2] - 1.0).abs() < 1e-6);
    }
}
