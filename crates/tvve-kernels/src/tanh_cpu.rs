//! The CPU kernels behind [`super::tanh`] on the `flex` backend (MVEP's attention pooling).
//! burn-flex's `tanh` calls libm's scalar `tanhf` per element (with its `expm1f`: ~2 % of a
//! `small` inference step in `perf`); here it is the Cephes single-precision form, which
//! vectorises, and the backward is `g (1 - y^2)` from the kept output.

use std::mem::MaybeUninit;

use super::exp::exp_f32;
use super::simd::{dispatched, par_map, par_map2};

/// Elements per rayon task.
const TASK_ELEMS: usize = 1 << 15;

/// `tanh(x)` to a few ulp: Cephes `tanhf`, an odd polynomial below `|x| = 0.625` (where
/// `1 - 2 / (exp(2x) + 1)` would lose digits) and that form above, both computed and one
/// selected, branch-free.
#[inline(always)]
pub fn tanh_f32(x: f32) -> f32 {
    let ax = x.abs();
    let z = x * x;
    let poly = (((-5.704_988_7e-3f32)
        .mul_add(z, 2.063_909e-2)
        .mul_add(z, -5.373_971_6e-2))
    .mul_add(z, 0.133_314_42)
    .mul_add(z, -0.333_332_8)
        * z)
        .mul_add(ax, ax);
    // exp(2|x|) overflows to the clamp above |x| = 44; 1 - 2 / big is 1 there.
    let wide = 1.0 - 2.0 / (exp_f32(2.0 * ax) + 1.0);
    let t = if ax < 0.625 { poly } else { wide };
    t.copysign(x)
}

dispatched! {
    /// `y = tanh(x)`.
    fn forward_block(x: &[f32], y: &mut [MaybeUninit<f32>]) {
        for (o, &v) in y.iter_mut().zip(x) {
            o.write(tanh_f32(v));
        }
    }
}

dispatched! {
    /// `dx = g (1 - y^2)`.
    fn backward_block(y: &[f32], g: &[f32], dx: &mut [MaybeUninit<f32>]) {
        for ((o, &t), &gv) in dx.iter_mut().zip(y).zip(g) {
            o.write(gv * (1.0 - t * t));
        }
    }
}

/// `tanh` of every element.
pub fn forward(x: &[f32]) -> Vec<f32> {
    par_map(x, TASK_ELEMS, forward_block)
}

/// The input gradient of [`forward`] from its output `y` and the output gradient `g`.
pub fn backward(y: &[f32], g: &[f32]) -> Vec<f32> {
    par_map2(y, g, TASK_ELEMS, "tanh backward", backward_block)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        /// Within 4e-7 relative of f64's `tanh`, on both sides of the polynomial's range and
        /// into saturation.
        #[test]
        fn tanh_matches_f64(x in -20.0f32..20.0) {
            let (got, want) = (tanh_f32(x) as f64, (x as f64).tanh());
            prop_assert!((got - want).abs() <= 4e-7 * want.abs(), "{x}: {got} vs {want}");
        }
    }

    #[test]
    fn tanh_is_odd_exact_at_zero_and_saturates() {
        assert_eq!(tanh_f32(0.0), 0.0);
        for x in [1e-6f32, 0.3, 0.624, 0.626, 2.0, 9.0] {
            assert_eq!(tanh_f32(-x), -tanh_f32(x));
        }
        assert_eq!(tanh_f32(50.0), 1.0);
        assert_eq!(tanh_f32(-1.0e4), -1.0);
        let tiny = 1e-6f32;
        assert!((tanh_f32(tiny) - tiny).abs() < 1e-12);
    }

    #[test]
    fn the_backward_is_one_minus_y_squared() {
        let x: Vec<f32> = (0..100_000)
            .map(|i| (i as f32 - 50_000.0) / 5_000.0)
            .collect();
        let y = forward(&x);
        let g: Vec<f32> = (0..x.len()).map(|i| (i % 7) as f32 - 3.0).collect();
        let dx = backward(&y, &g);
        for i in (0..x.len()).step_by(997) {
            let d = 1.0 - (x[i] as f64).tanh().powi(2);
            assert!((dx[i] as f64 - g[i] as f64 * d).abs() < 1e-5, "{}", x[i]);
        }
    }
}
