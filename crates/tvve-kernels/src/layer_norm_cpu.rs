//! The CPU kernels behind [`super::layer_norm`] on the `flex` backend. Under burn's autodiff a
//! layer norm is recorded as its decomposition (mean, subtract, square, mean, add, sqrt,
//! divide, scale, shift: `burn-backend`'s default `ModuleOps::layer_norm`), each a pass over
//! the `[tokens, width]` activations forward and more backward. Here the forward is one pass per
//! row that also keeps the row's mean and `1 / sqrt(var + eps)`, and the backward is one pass
//! per row with the closed form (`xhat = (x - mean) rstd`, `h = g gamma`):
//!
//! `dx = rstd (h - mean(h) - xhat mean(h xhat))`, `dgamma = sum_rows(g xhat)`,
//! `dbeta = sum_rows(g)`.
//!
//! The parameter gradients are summed per fixed block of rows and the blocks added in order, so
//! the result does not depend on how rayon splits the work (runs stay bit-reproducible).

use std::mem::MaybeUninit;

use rayon::prelude::*;

use super::gemm::{filled, uninit};
use super::simd::{LANES, add_into, dispatched, sum_of};

/// Elements per rayon task.
const TASK_ELEMS: usize = 1 << 15;

/// Rows per rayon task for rows of `d` values.
fn rows_per_task(d: usize) -> usize {
    (TASK_ELEMS / d.max(1)).max(1)
}

/// `sum((x - mean)^2)` with `LANES` accumulators.
#[inline(always)]
fn centred_squares(xs: &[f32], mean: f32) -> f32 {
    let mut acc = [0.0f32; LANES];
    let chunks = xs.chunks_exact(LANES);
    let tail: f32 = chunks
        .remainder()
        .iter()
        .map(|&x| (x - mean) * (x - mean))
        .sum();
    for c in chunks {
        for j in 0..LANES {
            let v = c[j] - mean;
            acc[j] += v * v;
        }
    }
    acc.iter().sum::<f32>() + tail
}

dispatched! {
    /// Normalises each row of `x` (rows of `gamma.len()` values) into `y`, and writes the row's
    /// `(mean, rstd)` into `stats`.
    fn rows_forward(x: &[f32], gamma: &[f32], beta: &[f32], eps: f32, y: &mut [MaybeUninit<f32>], stats: &mut [MaybeUninit<f32>]) {
        let d = gamma.len();
        let rows = x.chunks_exact(d).zip(y.chunks_exact_mut(d)).zip(stats.chunks_exact_mut(2));
        for ((xr, yr), st) in rows {
            let mean = sum_of(xr) / d as f32;
            let rstd = 1.0 / (centred_squares(xr, mean) / d as f32 + eps).sqrt();
            for (((o, &v), &g), &b) in yr.iter_mut().zip(xr).zip(gamma).zip(beta) {
                o.write((v - mean) * rstd * g + b);
            }
            st[0].write(mean);
            st[1].write(rstd);
        }
    }
}

dispatched! {
    /// The backward of [`rows_forward`] for a block of rows: `dx`, and the block's sums of
    /// `g xhat` and `g` added into `dgamma` and `dbeta`.
    fn rows_backward(
        x: &[f32], g: &[f32], gamma: &[f32], stats: &[f32],
        dx: &mut [MaybeUninit<f32>], dgamma: &mut [f32], dbeta: &mut [f32],
    ) {
        let d = gamma.len();
        let rows = x.chunks_exact(d).zip(g.chunks_exact(d)).zip(stats.chunks_exact(2)).zip(dx.chunks_exact_mut(d));
        for (((xr, gr), st), dr) in rows {
            let (mean, rstd) = (st[0], st[1]);
            let (mut sum_h, mut sum_hx) = (0.0f32, 0.0f32);
            for (((&v, &gv), &w), (dg, db)) in xr.iter().zip(gr).zip(gamma).zip(dgamma.iter_mut().zip(dbeta.iter_mut())) {
                let xhat = (v - mean) * rstd;
                let h = gv * w;
                sum_h += h;
                sum_hx += h * xhat;
                *dg += gv * xhat;
                *db += gv;
            }
            let (a, b) = (sum_h / d as f32, sum_hx / d as f32);
            for (((o, &v), &gv), &w) in dr.iter_mut().zip(xr).zip(gr).zip(gamma) {
                let xhat = (v - mean) * rstd;
                o.write(rstd * (gv * w - a - xhat * b));
            }
        }
    }
}

/// Layer norm of each row of `x` (rows of `gamma.len()` values): `(y, stats)` with `stats`
/// holding `(mean, rstd)` per row.
pub fn forward(x: &[f32], gamma: &[f32], beta: &[f32], eps: f32) -> (Vec<f32>, Vec<f32>) {
    let d = gamma.len();
    assert!(
        d > 0 && x.len().is_multiple_of(d) && beta.len() == d,
        "layer norm: {} values are not rows of {d} (beta {})",
        x.len(),
        beta.len()
    );
    let rows = x.len() / d;
    let (mut y, mut stats) = (uninit(x.len()), uninit(2 * rows));
    let per = rows_per_task(d);
    y.spare_capacity_mut()[..x.len()]
        .par_chunks_mut(per * d)
        .zip(stats.spare_capacity_mut()[..2 * rows].par_chunks_mut(per * 2))
        .zip(x.par_chunks(per * d))
        .for_each(|((yc, sc), xc)| rows_forward(xc, gamma, beta, eps, yc, sc));
    // SAFETY: the tasks' blocks cover both buffers, and `rows_forward` writes every value of
    // each row and both statistics of it.
    unsafe { (filled(y, x.len()), filled(stats, 2 * rows)) }
}

/// The gradients `(dx, dgamma, dbeta)` of [`forward`] for the output gradient `g`.
pub fn backward(
    x: &[f32],
    g: &[f32],
    gamma: &[f32],
    stats: &[f32],
) -> (Vec<f32>, Vec<f32>, Vec<f32>) {
    let d = gamma.len();
    assert!(
        d > 0
            && x.len().is_multiple_of(d)
            && g.len() == x.len()
            && stats.len() == 2 * (x.len() / d),
        "layer norm backward: sizes x {} g {} stats {} for rows of {d}",
        x.len(),
        g.len(),
        stats.len()
    );
    let per = rows_per_task(d);
    let mut dx = uninit(x.len());
    let partials: Vec<(Vec<f32>, Vec<f32>)> = dx.spare_capacity_mut()[..x.len()]
        .par_chunks_mut(per * d)
        .zip(x.par_chunks(per * d).zip(g.par_chunks(per * d)))
        .zip(stats.par_chunks(per * 2))
        .map(|((dc, (xc, gc)), sc)| {
            let (mut dgamma, mut dbeta) = (vec![0.0f32; d], vec![0.0f32; d]);
            rows_backward(xc, gc, gamma, sc, dc, &mut dgamma, &mut dbeta);
            (dgamma, dbeta)
        })
        .collect();
    let (mut dgamma, mut dbeta) = (vec![0.0f32; d], vec![0.0f32; d]);
    for (pg, pb) in partials {
        add_into(&mut dgamma, &pg);
        add_into(&mut dbeta, &pb);
    }
    // SAFETY: the tasks' blocks cover `dx`, and `rows_backward` writes every value of each row.
    (unsafe { filled(dx, x.len()) }, dgamma, dbeta)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// The textbook layer norm and its gradients in f64, for `x` rows of `d`.
    fn reference(x: &[f32], g: &[f32], gamma: &[f32], beta: &[f32], eps: f64) -> [Vec<f64>; 4] {
        let d = gamma.len();
        let (mut y, mut dx) = (vec![], vec![]);
        let (mut dgamma, mut dbeta) = (vec![0.0; d], vec![0.0; d]);
        for (xr, gr) in x.chunks(d).zip(g.chunks(d)) {
            let mean = xr.iter().map(|&v| v as f64).sum::<f64>() / d as f64;
            let var = xr.iter().map(|&v| (v as f64 - mean).powi(2)).sum::<f64>() / d as f64;
            let rstd = 1.0 / (var + eps).sqrt();
            let xhat: Vec<f64> = xr.iter().map(|&v| (v as f64 - mean) * rstd).collect();
            let h: Vec<f64> = (0..d).map(|i| gr[i] as f64 * gamma[i] as f64).collect();
            let a = h.iter().sum::<f64>() / d as f64;
            let b = h.iter().zip(&xhat).map(|(h, x)| h * x).sum::<f64>() / d as f64;
            for i in 0..d {
                y.push(xhat[i] * gamma[i] as f64 + beta[i] as f64);
                dx.push(rstd * (h[i] - a - xhat[i] * b));
                dgamma[i] += gr[i] as f64 * xhat[i];
                dbeta[i] += gr[i] as f64;
            }
        }
        [y, dx, dgamma, dbeta]
    }

    proptest! {
        /// Forward and all three gradients agree with the f64 formulas.
        #[test]
        fn kernels_match_the_formulas(rows in 1usize..40, d in 1usize..70, seed in 0u64..1000) {
            let mut rng = tvve_geom::SeededRng::new(seed);
            let mut draw = |n: usize, lo: f64, hi: f64| -> Vec<f32> {
                (0..n).map(|_| rng.uniform(lo, hi) as f32).collect()
            };
            let (x, g) = (draw(rows * d, -3.0, 5.0), draw(rows * d, -1.0, 1.0));
            let (gamma, beta) = (draw(d, 0.5, 1.5), draw(d, -0.5, 0.5));
            let (y, stats) = forward(&x, &gamma, &beta, 1e-5);
            let (dx, dgamma, dbeta) = backward(&x, &g, &gamma, &stats);
            let [ry, rdx, rdgamma, rdbeta] = reference(&x, &g, &gamma, &beta, 1e-5);
            // f32 rounding in dx grows with 1 / std: rows of nearly equal values are
            // ill-conditioned (the f64 reference differs by ~rstd * 1e-6 there).
            let rstd_max = stats.chunks(2).map(|s| s[1] as f64).fold(1.0, f64::max);
            for (name, got, want, tol) in [
                ("y", &y, &ry, 2e-4), ("dx", &dx, &rdx, 1e-4 * rstd_max),
                ("dgamma", &dgamma, &rdgamma, 2e-3), ("dbeta", &dbeta, &rdbeta, 1e-4),
            ] {
                for (i, (a, b)) in got.iter().zip(want.iter()).enumerate() {
                    let scale = 1.0f64.max(b.abs());
                    prop_assert!((*a as f64 - b).abs() <= tol * scale, "{name}[{i}]: {a} vs {b}");
                }
            }
        }
    }

    #[test]
    fn parameter_gradients_do_not_depend_on_the_split() {
        // 3000 rows of 64: several rayon tasks; the same sums twice, bit for bit.
        let mut rng = tvve_geom::SeededRng::new(5);
        let x: Vec<f32> = (0..3000 * 64)
            .map(|_| rng.uniform(-2.0, 2.0) as f32)
            .collect();
        let g: Vec<f32> = (0..3000 * 64)
            .map(|_| rng.uniform(-1.0, 1.0) as f32)
            .collect();
        let gamma = vec![1.0f32; 64];
        let (_, stats) = forward(&x, &gamma, &vec![0.0; 64], 1e-5);
        let a = backward(&x, &g, &gamma, &stats);
        let b = backward(&x, &g, &gamma, &stats);
        assert_eq!(a, b);
    }
}
