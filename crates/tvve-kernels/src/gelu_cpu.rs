//! The CPU kernels behind [`super::gelu`] on the `flex` backend. burn's GELU is exact
//! (`x Phi(x)` with `erf`) but runs as five element-wise passes with a scalar `erf` under
//! autodiff, and its backward is the derivative of the *tanh approximation*
//! (`burn-backend`'s `ActivationOps::gelu_backward`), not of the function computed forward.
//! Here both directions are one kernel with a vectorisable `erf`, and the backward is the exact
//! derivative `Phi(x) + x phi(x)`. Like [`super::exp`]'s rows, each chunk of values runs in two
//! passes (everything up to the exponentials' range reduction, then the rest), so that a loop
//! iteration's chain of dependent operations is shorter; each value's operations are the same,
//! so are the results, bit for bit.

use std::mem::MaybeUninit;

use super::exp::{CHUNK, exp_finish, exp_reduce};
use super::simd::{dispatched, par_map, par_map2};

/// Elements per rayon task.
const TASK_ELEMS: usize = 1 << 15;

/// Abramowitz & Stegun 7.1.26's constants: `t = 1 / (1 + P |x|)`, `sum A_i t^(i + 1)`.
const P: f32 = 0.327_591_1;
const A: [f32; 5] = [
    0.254_829_6,
    -0.284_496_74,
    1.421_413_7,
    -1.453_152_1,
    1.061_405_4,
];

/// `erf(x)` to about 4e-7 absolute: Abramowitz & Stegun 7.1.26 (a rational polynomial in
/// `t = 1 / (1 + p |x|)` times `exp(-x^2)`), odd-extended, and below `|x| = 0.25`, where that
/// form loses digits to `1 - poly exp(-x^2)`, the Maclaurin series to `x^9`. Both are computed
/// and one selected, branch-free, so that it vectorises. (The kernels compute it in two passes;
/// this is its one-value form, for the tests.)
#[cfg(test)]
fn erf_f32(x: f32) -> f32 {
    let parts = ErfParts::new(x);
    let (r, scale) = exp_reduce(parts.exp_arg());
    parts.finish(x, exp_finish(r, scale))
}

/// What [`erf_f32`] computes before its exponential `exp(-x^2)`.
#[derive(Clone, Copy)]
struct ErfParts {
    /// `|x|`.
    ax: f32,
    /// The rational polynomial in `t`.
    poly: f32,
    /// The Maclaurin series (used below `|x| = 0.25`).
    series: f32,
}

impl ErfParts {
    #[inline(always)]
    fn new(x: f32) -> Self {
        let ax = x.abs();
        let t = 1.0 / (1.0 + P * ax);
        let poly = t * (A[0] + t * (A[1] + t * (A[2] + t * (A[3] + t * A[4]))));
        // 2 / sqrt(pi) (x - x^3/3 + x^5/10 - x^7/42 + x^9/216); the next term is < 2e-10 here.
        let x2 = ax * ax;
        let series = std::f32::consts::FRAC_2_SQRT_PI
            * ax
            * (1.0 + x2 * (-1.0 / 3.0 + x2 * (0.1 + x2 * (-1.0 / 42.0 + x2 * (1.0 / 216.0)))));
        ErfParts { ax, poly, series }
    }

    /// The exponential's argument, `-x^2`.
    #[inline(always)]
    fn exp_arg(&self) -> f32 {
        -self.ax * self.ax
    }

    /// `erf(x)` from the parts and `exp(-x^2)`.
    #[inline(always)]
    fn finish(&self, x: f32, exp: f32) -> f32 {
        let e = 1.0 - self.poly * exp;
        let e = if self.ax < 0.25 { self.series } else { e };
        e.copysign(x)
    }
}

const FRAC_1_SQRT_2: f32 = std::f32::consts::FRAC_1_SQRT_2;
/// `1 / sqrt(2 pi)`.
const FRAC_1_SQRT_2PI: f32 = 0.398_942_3;

/// One chunk's values between a kernel's two passes, one array per quantity (so that both
/// passes load and store whole vectors): `erf(x / sqrt 2)`'s parts and the reduced argument
/// of its exponential, and the backward's second exponential (`phi(x)`'s).
struct Between {
    poly: [f32; CHUNK],
    series: [f32; CHUNK],
    erf_r: [f32; CHUNK],
    erf_scale: [f32; CHUNK],
    pdf_r: [f32; CHUNK],
    pdf_scale: [f32; CHUNK],
}

impl Between {
    #[inline(always)]
    fn new() -> Self {
        Between {
            poly: [0.0; CHUNK],
            series: [0.0; CHUNK],
            erf_r: [0.0; CHUNK],
            erf_scale: [0.0; CHUNK],
            pdf_r: [0.0; CHUNK],
            pdf_scale: [0.0; CHUNK],
        }
    }

    /// The first pass over a chunk `xc` of at most [`CHUNK`] inputs: what `erf(x / sqrt 2)`
    /// needs before its exponential, and with `pdf` also `exp(-x^2 / 2)`'s reduced argument.
    #[inline(always)]
    fn first_pass(&mut self, xc: &[f32], pdf: bool) {
        let n = xc.len();
        let (poly, series) = (&mut self.poly[..n], &mut self.series[..n]);
        let (erf_r, erf_scale) = (&mut self.erf_r[..n], &mut self.erf_scale[..n]);
        for (i, &v) in xc.iter().enumerate() {
            let parts = ErfParts::new(v * FRAC_1_SQRT_2);
            (poly[i], series[i]) = (parts.poly, parts.series);
            (erf_r[i], erf_scale[i]) = exp_reduce(parts.exp_arg());
        }
        if pdf {
            let (pdf_r, pdf_scale) = (&mut self.pdf_r[..n], &mut self.pdf_scale[..n]);
            for (i, &v) in xc.iter().enumerate() {
                (pdf_r[i], pdf_scale[i]) = exp_reduce(-0.5 * v * v);
            }
        }
    }

    /// For the second pass over the first `n` values: `(erf(x / sqrt 2), phi(x))` of value
    /// `i`, `x`, from [`Between::first_pass`] (`phi` only where it stored it).
    #[inline(always)]
    fn second_pass(&self, n: usize) -> impl Fn(usize, f32) -> (f32, f32) + '_ {
        let (poly, series) = (&self.poly[..n], &self.series[..n]);
        let (erf_r, erf_scale) = (&self.erf_r[..n], &self.erf_scale[..n]);
        let (pdf_r, pdf_scale) = (&self.pdf_r[..n], &self.pdf_scale[..n]);
        move |i, v| {
            let z = v * FRAC_1_SQRT_2;
            let parts = ErfParts {
                ax: z.abs(),
                poly: poly[i],
                series: series[i],
            };
            let erf = parts.finish(z, exp_finish(erf_r[i], erf_scale[i]));
            (erf, FRAC_1_SQRT_2PI * exp_finish(pdf_r[i], pdf_scale[i]))
        }
    }
}

dispatched! {
    /// `y = x Phi(x)`, `Phi(x) = (1 + erf(x / sqrt 2)) / 2`.
    fn forward_block(x: &[f32], y: &mut [MaybeUninit<f32>]) {
        let mut between = Between::new();
        for (xc, yc) in x.chunks(CHUNK).zip(y.chunks_mut(CHUNK)) {
            between.first_pass(xc, false);
            let values = between.second_pass(xc.len());
            for (i, (o, &v)) in yc.iter_mut().zip(xc).enumerate() {
                o.write(0.5 * v * (1.0 + values(i, v).0));
            }
        }
    }
}

dispatched! {
    /// `dx = g (Phi(x) + x phi(x))`, `phi(x) = exp(-x^2 / 2) / sqrt(2 pi)`.
    fn backward_block(x: &[f32], g: &[f32], dx: &mut [MaybeUninit<f32>]) {
        let mut between = Between::new();
        for ((xc, gc), dc) in x.chunks(CHUNK).zip(g.chunks(CHUNK)).zip(dx.chunks_mut(CHUNK)) {
            between.first_pass(xc, true);
            let values = between.second_pass(xc.len());
            for (i, ((o, &v), &gv)) in dc.iter_mut().zip(xc).zip(gc).enumerate() {
                let (erf, pdf) = values(i, v);
                o.write(gv * (0.5 * (1.0 + erf) + v * pdf));
            }
        }
    }
}

/// GELU of every element.
pub fn forward(x: &[f32]) -> Vec<f32> {
    par_map(x, TASK_ELEMS, forward_block)
}

/// The input gradient of [`forward`] for the output gradient `g`.
pub fn backward(x: &[f32], g: &[f32]) -> Vec<f32> {
    par_map2(x, g, TASK_ELEMS, "gelu backward", backward_block)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// `erf` in f64 by its Maclaurin series (|x| <= 3) or the continued fraction of `erfc`.
    fn erf_f64(x: f64) -> f64 {
        let ax = x.abs();
        let v = if ax <= 3.0 {
            let (mut term, mut sum) = (ax, ax);
            for n in 1..200 {
                term *= -ax * ax / n as f64;
                sum += term / (2 * n + 1) as f64;
            }
            2.0 / std::f64::consts::PI.sqrt() * sum
        } else {
            // erfc(x) = exp(-x^2)/sqrt(pi) * 1/(x + 1/2/(x + 1/(x + 3/2/(x + ...))))
            let mut f = ax;
            for k in (1..60).rev() {
                f = ax + (k as f64 / 2.0) / f;
            }
            1.0 - (-ax * ax).exp() / std::f64::consts::PI.sqrt() / f
        };
        v.copysign(x)
    }

    /// `erf` as the single expression the kernels computed before their two passes.
    fn erf_one_expression(x: f32) -> f32 {
        let ax = x.abs();
        let t = 1.0 / (1.0 + P * ax);
        let poly = t * (A[0] + t * (A[1] + t * (A[2] + t * (A[3] + t * A[4]))));
        let e = 1.0 - poly * super::super::exp::exp_f32(-ax * ax);
        let x2 = ax * ax;
        let series = std::f32::consts::FRAC_2_SQRT_PI
            * ax
            * (1.0 + x2 * (-1.0 / 3.0 + x2 * (0.1 + x2 * (-1.0 / 42.0 + x2 * (1.0 / 216.0)))));
        let e = if ax < 0.25 { series } else { e };
        e.copysign(x)
    }

    proptest! {
        /// The two-pass kernels give the one-expression values bit for bit, across chunk
        /// boundaries (values wide enough for `erf`'s and `exp`'s every branch).
        #[test]
        fn two_passes_give_the_one_expression_values(len in 0usize..700, seed in 0u64..1000) {
            let mut rng = tvve_geom::SeededRng::new(seed);
            let x: Vec<f32> = (0..len).map(|_| rng.uniform(-15.0, 15.0) as f32).collect();
            let g: Vec<f32> = (0..len).map(|_| rng.uniform(-2.0, 2.0) as f32).collect();
            let (y, dx) = (forward(&x), backward(&x, &g));
            for i in 0..len {
                let v = x[i];
                let cdf = 0.5 * (1.0 + erf_one_expression(v * FRAC_1_SQRT_2));
                prop_assert_eq!(y[i].to_bits(), (0.5 * v * (1.0 + erf_one_expression(v * FRAC_1_SQRT_2))).to_bits());
                let pdf = FRAC_1_SQRT_2PI * super::super::exp::exp_f32(-0.5 * v * v);
                prop_assert_eq!(dx[i].to_bits(), (g[i] * (cdf + v * pdf)).to_bits());
            }
        }

        #[test]
        fn erf_is_within_5e7_of_the_series(x in -6.0f32..6.0) {
            let want = erf_f64(x as f64);
            prop_assert!((erf_f32(x) as f64 - want).abs() < 5e-7, "erf({x}): {} vs {want}", erf_f32(x));
        }

        /// Forward is x Phi(x); backward is the derivative of exactly that function.
        #[test]
        fn gelu_and_its_derivative(x in -8.0f32..8.0, g in -2.0f32..2.0) {
            let phi = |v: f64| 0.5 * v * (1.0 + erf_f64(v / 2f64.sqrt()));
            let y = forward(&[x])[0] as f64;
            prop_assert!((y - phi(x as f64)).abs() < 1e-6 * (1.0 + (x as f64).abs()));
            let h = 1e-4;
            let slope = (phi(x as f64 + h) - phi(x as f64 - h)) / (2.0 * h);
            let dx = backward(&[x], &[g])[0] as f64;
            prop_assert!((dx - g as f64 * slope).abs() < 2e-6, "{dx} vs {}", g as f64 * slope);
        }
    }
}
