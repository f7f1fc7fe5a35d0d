//! The vectorisable single-precision exponential the fused kernels share, and a two-pass form
//! of it for whole rows.
//!
//! One exponential is a chain of ~15 dependent operations (~54 cycles on this project's
//! machine). A loop of them is bound by that latency, not by the FMA units: the out-of-order
//! window holds only a few iterations' worth of waiting operations. Cutting the chain in two,
//! the range reduction into a small buffer and then the polynomial from it, lets each pass
//! overlap more iterations. The operations and their order per element are unchanged, so the
//! values are bit for bit [`exp_f32`]'s. A scratch benchmark of the attention backward's
//! `exp(s - max) / sum` over `604 x 604` scores: 0.73 -> 0.53 ns per element (three passes ran
//! slower than two).

/// `exp(x)` to about 2 ulp for `x` in [-87.3, 88.7], 0 below, `f32::MAX`-ish above: the
/// Cephes single-precision polynomial after reducing `x = n ln 2 + r`, `|r| <= ln 2 / 2`.
/// The polynomial and the reduction are fused multiply-adds (`mul_add`): one instruction each
/// on the AVX2 and AVX-512 paths, and the same single rounding in the portable one (which computes
/// them exactly in software), so both paths still agree bit for bit.
#[inline(always)]
pub fn exp_f32(x: f32) -> f32 {
    let (r, scale) = exp_reduce(x);
    exp_finish(r, scale)
}

/// The first half of [`exp_f32`]: `r` and `2^n` for `x = n ln 2 + r` (`0` for `2^n` below the
/// range, so that the second half gives exactly `0.0` there).
#[inline(always)]
pub(super) fn exp_reduce(x: f32) -> (f32, f32) {
    const LOG2E: f32 = std::f32::consts::LOG2_E;
    // ln 2 split in a part exact in f32 and the rest, so `x - n ln 2` loses no bits.
    const LN2_HI: f32 = 0.693_359_4;
    const LN2_LO: f32 = -2.121_944_4e-4;
    // 1.5 * 2^23: adding it rounds to an integer held in the low mantissa bits.
    const ROUND: f32 = 12_582_912.0;
    let clamped = if x > 88.7 { 88.7 } else { x };
    let clamped = if clamped < -87.3 { -87.3 } else { clamped };
    let shifted = clamped.mul_add(LOG2E, ROUND);
    let n = shifted - ROUND;
    let k = (shifted.to_bits() as i32).wrapping_sub(ROUND.to_bits() as i32);
    let r = (-n).mul_add(LN2_LO, (-n).mul_add(LN2_HI, clamped));
    let scale = f32::from_bits(((k + 127) << 23) as u32);
    // The polynomial is positive and finite, so times 0 it is +0.0, the value below range.
    (r, if x < -87.3 { 0.0 } else { scale })
}

/// The second half of [`exp_f32`]: `e^r 2^n` from [`exp_reduce`]'s `(r, 2^n)`.
#[inline(always)]
pub(super) fn exp_finish(r: f32, scale: f32) -> f32 {
    let p = 1.987_569_2e-4f32.mul_add(r, 1.398_199_9e-3);
    let p = p.mul_add(r, 8.333_452e-3);
    let p = p.mul_add(r, 4.166_579_6e-2);
    let p = p.mul_add(r, 0.166_666_65);
    let p = p.mul_add(r, 0.5);
    (p * r).mul_add(r, r + 1.0) * scale
}

/// Elements per pass of [`exp_in_place`]'s two passes (its buffers: 2 KB on the stack).
pub(super) const CHUNK: usize = 256;

/// The reduced arguments of one chunk, between [`exp_in_place`]'s two passes.
pub struct ExpScratch {
    r: [f32; CHUNK],
    scale: [f32; CHUNK],
}

impl ExpScratch {
    /// Zeroed buffers (once per kernel call, reused for all its rows).
    #[inline(always)]
    pub fn new() -> Self {
        ExpScratch {
            r: [0.0; CHUNK],
            scale: [0.0; CHUNK],
        }
    }
}

/// `row[i] <- exp_f32(row[i] - shift) * factor` (bit for bit; `factor = 1` leaves the
/// exponentials as they are), in two passes per chunk of [`CHUNK`] values: see the module
/// comment. `#[inline(always)]` so that it compiles inside each caller's SIMD paths.
#[inline(always)]
pub fn exp_in_place(row: &mut [f32], shift: f32, factor: f32, scratch: &mut ExpScratch) {
    for chunk in row.chunks_mut(CHUNK) {
        let n = chunk.len();
        let (r, scale) = (&mut scratch.r[..n], &mut scratch.scale[..n]);
        for ((&v, r), s) in chunk.iter().zip(r.iter_mut()).zip(scale.iter_mut()) {
            (*r, *s) = exp_reduce(v - shift);
        }
        for ((v, &r), &s) in chunk.iter_mut().zip(r.iter()).zip(scale.iter()) {
            *v = exp_finish(r, s) * factor;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        /// The polynomial exponential is within 4 ulp-ish (3e-7 relative) of libm's.
        #[test]
        fn exp_matches_libm(x in -87.0f32..88.0) {
            let (a, b) = (exp_f32(x), x.exp());
            prop_assert!(((a - b) / b).abs() < 3e-7, "exp({x}) = {a} vs {b}");
        }

        /// The two-pass rows are the one-pass exponentials bit for bit, across chunk
        /// boundaries and out of range (masked scores sit at -1e4).
        #[test]
        fn two_passes_give_the_one_pass_values(
            len in 0usize..700, seed in 0u64..1000, shift in -5.0f32..5.0, factor in 0.01f32..2.0,
        ) {
            let mut rng = tvve_geom::SeededRng::new(seed);
            let row: Vec<f32> = (0..len)
                .map(|i| match i % 7 {
                    0 => -1.0e4,
                    1 => rng.uniform(80.0, 120.0) as f32,
                    _ => rng.uniform(-100.0, 10.0) as f32,
                })
                .collect();
            let mut two = row.clone();
            exp_in_place(&mut two, shift, factor, &mut ExpScratch::new());
            for (a, &x) in two.iter().zip(&row) {
                prop_assert_eq!(a.to_bits(), (exp_f32(x - shift) * factor).to_bits());
            }
        }
    }

    /// [`exp_f32`] as one expression, before it was cut in two halves: the split moved the
    /// below-range zero into the scale, which must not change a single value.
    fn one_expression(x: f32) -> f32 {
        const ROUND: f32 = 12_582_912.0;
        let clamped = if x > 88.7 { 88.7 } else { x };
        let clamped = if clamped < -87.3 { -87.3 } else { clamped };
        let shifted = clamped.mul_add(std::f32::consts::LOG2_E, ROUND);
        let n = shifted - ROUND;
        let k = (shifted.to_bits() as i32).wrapping_sub(ROUND.to_bits() as i32);
        let r = (-n).mul_add(-2.121_944_4e-4, (-n).mul_add(0.693_359_4, clamped));
        let p = 1.987_569_2e-4f32.mul_add(r, 1.398_199_9e-3);
        let p = p.mul_add(r, 8.333_452e-3);
        let p = p.mul_add(r, 4.166_579_6e-2);
        let p = p.mul_add(r, 0.166_666_65);
        let p = p.mul_add(r, 0.5);
        let e = (p * r).mul_add(r, r + 1.0) * f32::from_bits(((k + 127) << 23) as u32);
        if x < -87.3 { 0.0 } else { e }
    }

    proptest! {
        #[test]
        fn the_halves_compose_to_the_one_expression(x in -1.0e5f32..1.0e5) {
            prop_assert_eq!(exp_f32(x).to_bits(), one_expression(x).to_bits());
        }
    }

    #[test]
    fn below_the_range_is_exactly_zero() {
        assert_eq!(exp_f32(-1.0e4).to_bits(), 0.0f32.to_bits());
        assert_eq!(exp_f32(-87.4).to_bits(), 0.0f32.to_bits());
        assert!(exp_f32(-87.2) > 0.0);
    }
}
