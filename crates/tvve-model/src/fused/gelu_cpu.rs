//! The CPU kernels behind [`super::gelu`] on the `flex` backend. burn's GELU is exact
//! (`x Phi(x)` with `erf`) but runs as five element-wise passes with a scalar `erf` under
//! autodiff, and its backward is the derivative of the *tanh approximation*
//! (`burn-backend`'s `ActivationOps::gelu_backward`), not of the function computed forward.
//! Here both directions are one pass with a vectorisable `erf`, and the backward is the exact
//! derivative `Phi(x) + x phi(x)`.

use super::simd::{dispatched, par_map, par_map2};
use super::softmax_cpu::exp_f32;

/// Elements per rayon task.
const TASK_ELEMS: usize = 1 << 15;

/// `erf(x)` to about 4e-7 absolute: Abramowitz & Stegun 7.1.26 (a rational polynomial in
/// `t = 1 / (1 + p |x|)` times `exp(-x^2)`), odd-extended, and below `|x| = 0.25`, where that
/// form loses digits to `1 - poly exp(-x^2)`, the Maclaurin series to `x^9`. Both are computed
/// and one selected, branch-free, so that it vectorises.
#[inline(always)]
pub fn erf_f32(x: f32) -> f32 {
    const P: f32 = 0.327_591_1;
    const A: [f32; 5] = [
        0.254_829_6,
        -0.284_496_74,
        1.421_413_7,
        -1.453_152_1,
        1.061_405_4,
    ];
    let ax = x.abs();
    let t = 1.0 / (1.0 + P * ax);
    let poly = t * (A[0] + t * (A[1] + t * (A[2] + t * (A[3] + t * A[4]))));
    let e = 1.0 - poly * exp_f32(-ax * ax);
    // 2 / sqrt(pi) (x - x^3/3 + x^5/10 - x^7/42 + x^9/216); the next term is < 2e-10 here.
    let x2 = ax * ax;
    let series = std::f32::consts::FRAC_2_SQRT_PI
        * ax
        * (1.0 + x2 * (-1.0 / 3.0 + x2 * (0.1 + x2 * (-1.0 / 42.0 + x2 * (1.0 / 216.0)))));
    let e = if ax < 0.25 { series } else { e };
    e.copysign(x)
}

const FRAC_1_SQRT_2: f32 = std::f32::consts::FRAC_1_SQRT_2;
/// `1 / sqrt(2 pi)`.
const FRAC_1_SQRT_2PI: f32 = 0.398_942_3;

dispatched! {
    /// `y = x Phi(x)`, `Phi(x) = (1 + erf(x / sqrt 2)) / 2`.
    fn forward_block(x: &[f32], y: &mut [f32]) {
        for (o, &v) in y.iter_mut().zip(x) {
            *o = 0.5 * v * (1.0 + erf_f32(v * FRAC_1_SQRT_2));
        }
    }
}

dispatched! {
    /// `dx = g (Phi(x) + x phi(x))`, `phi(x) = exp(-x^2 / 2) / sqrt(2 pi)`.
    fn backward_block(x: &[f32], g: &[f32], dx: &mut [f32]) {
        for ((o, &v), &gv) in dx.iter_mut().zip(x).zip(g) {
            let cdf = 0.5 * (1.0 + erf_f32(v * FRAC_1_SQRT_2));
            let pdf = FRAC_1_SQRT_2PI * exp_f32(-0.5 * v * v);
            *o = gv * (cdf + v * pdf);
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

    proptest! {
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
