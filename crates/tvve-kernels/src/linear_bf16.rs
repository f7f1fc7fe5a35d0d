//! Linear layers in bfloat16 for inference (closed-loop evaluation and serving only): `y = x W + b`
//! with `x` and `W` rounded to bf16 and the products summed in f32 by AVX-512 BF16's
//! `vdpbf16ps`, which does two multiply-adds per f32 lane (32 per instruction, twice
//! AVX-512 f32 FMA's 16).
//!
//! The operands are converted on each call: `W` into panels of 16 output columns whose 32-bit
//! lanes hold the bf16 pair `(W[2p, n], W[2p + 1, n])`, `x` into rows of such pairs, so that a
//! pair of `x` broadcast to all lanes times a panel vector gives 16 outputs' share of two input
//! features. The conversion reads each operand once (`d_in x d_out` for the weights against the
//! product's `rows x d_in x d_out`), and keeps no state between calls. Rounding is to nearest
//! even; the sums are f32 in a fixed order for a given shape, so results do not depend on the
//! number of threads.
//!
//! Training never takes this path: the [`super::InferencePrecision`] is f32 unless a command
//! that only runs inference sets it.

use rayon::prelude::*;

use super::gemm::{filled, uninit};

/// Output columns per panel (one 512-bit vector of f32).
const PANEL: usize = 16;

/// Panels per tile: four accumulators per row.
const PANELS_PER_TILE: usize = 4;

/// Rows per tile: 4 x 4 accumulators, 4 weight vectors and a broadcast fit the 32 registers.
const TILE_ROWS: usize = 4;

/// Rows per rayon task (a multiple of [`TILE_ROWS`]).
const TASK_ROWS: usize = 64;

/// Products with fewer rows run in f32 ([`super::linear_cpu`]): converting the weights costs
/// about as much as a few rows of the product, which bf16 would not win back.
pub const MIN_ROWS: usize = 64;

/// `f32 -> bf16` with rounding to nearest even (NaN stays NaN), as `vcvtneps2bf16` does
/// (which also flushes subnormals to zero).
#[cfg(test)]
fn to_bf16(v: f32) -> u16 {
    let bits = v.to_bits();
    if v.is_nan() {
        return ((bits >> 16) | 0x40) as u16;
    }
    let round = 0x7fff + ((bits >> 16) & 1);
    (bits.wrapping_add(round) >> 16) as u16
}

/// `bf16 -> f32` (exact).
#[cfg(test)]
fn from_bf16(v: u16) -> f32 {
    f32::from_bits((v as u32) << 16)
}

/// Whether this CPU runs the bf16 path (AVX-512 F and BF16).
pub fn supported() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx512f")
            && std::arch::is_x86_feature_detected!("avx512bf16")
    }
    #[cfg(not(target_arch = "x86_64"))]
    false
}

/// `x W + b` for `x: [rows, d_in]`, `W: [d_in, d_out]` (row-major) and `b: [d_out]`, with `x`
/// and `W` in bf16. Panics where the CPU lacks AVX-512 BF16 ([`supported`]).
pub fn forward(x: &[f32], w: &[f32], b: &[f32], d_in: usize, d_out: usize) -> Vec<f32> {
    assert!(supported(), "linear_bf16: this CPU lacks AVX-512 BF16");
    assert!(d_in > 0 && d_out > 0, "linear_bf16: empty feature axis");
    assert_eq!(x.len() % d_in, 0, "linear_bf16: input size");
    assert_eq!(w.len(), d_in * d_out, "linear_bf16: weight size");
    assert_eq!(b.len(), d_out, "linear_bf16: bias size");
    let rows = x.len() / d_in;
    let pairs = d_in.div_ceil(2);
    let panels = d_out.div_ceil(PANEL);
    let mut packed_w = vec![0u32; panels * pairs * PANEL];
    packed_w
        .par_chunks_mut(pairs * PANEL)
        .enumerate()
        // SAFETY: `supported()` was asserted; `dst` is panel `panel` of `panels`.
        .for_each(|(panel, dst)| unsafe { avx512::pack_panel(w, d_in, d_out, panel, dst) });
    let mut bias = vec![0.0f32; panels * PANEL];
    bias[..d_out].copy_from_slice(b);
    let mut out = uninit(rows * d_out);
    out.spare_capacity_mut()[..rows * d_out]
        .par_chunks_mut(TASK_ROWS * d_out)
        .zip(x.par_chunks(TASK_ROWS * d_in))
        .for_each(|(out, x)| {
            let n = x.len() / d_in;
            let mut packed_x = vec![0u32; n * pairs];
            for (row, dst) in x.chunks_exact(d_in).zip(packed_x.chunks_exact_mut(pairs)) {
                // SAFETY: `supported()` was asserted; `dst` holds `pairs` lanes for `row`.
                unsafe { avx512::pack_row(row, dst) };
            }
            let shape = Shape {
                rows: n,
                pairs,
                panels,
                d_out,
            };
            // SAFETY: `supported()` was asserted; the buffers have the sizes `Shape` names
            // (`n` rows of `pairs` and of `d_out`, `panels` panels of `pairs x PANEL`).
            #[cfg(target_arch = "x86_64")]
            unsafe {
                avx512::rows(&shape, &packed_x, &packed_w, &bias, out.as_mut_ptr().cast())
            };
            #[cfg(not(target_arch = "x86_64"))]
            let _ = (shape, out, packed_x);
        });
    // SAFETY: every task wrote every element of its rows (each tile stores all its columns).
    unsafe { filled(out, rows * d_out) }
}

/// The sizes one task's product works with.
struct Shape {
    rows: usize,
    pairs: usize,
    panels: usize,
    d_out: usize,
}

#[cfg(target_arch = "x86_64")]
mod avx512 {
    use std::arch::x86_64::*;

    use super::{PANEL, PANELS_PER_TILE, Shape, TILE_ROWS};

    /// Panel `panel` of `W: [d_in, d_out]`: for each pair `p`, 16 lanes holding
    /// `(W[2p, n], W[2p + 1, n])` for the panel's columns `n`, zero past `d_in` and `d_out`.
    ///
    /// # Safety
    /// The CPU has AVX-512 F and BF16; `w` holds `d_in x d_out` values and `dst` `pairs x
    /// PANEL` lanes with `pairs = ceil(d_in / 2)`.
    #[target_feature(enable = "avx512f,avx512bw,avx512bf16")]
    pub(super) unsafe fn pack_panel(
        w: &[f32],
        d_in: usize,
        d_out: usize,
        panel: usize,
        dst: &mut [u32],
    ) {
        assert!(w.len() == d_in * d_out && dst.len() == d_in.div_ceil(2) * PANEL);
        let n0 = panel * PANEL;
        let valid = (d_out - n0).min(PANEL);
        let mask: __mmask16 = if valid == PANEL {
            u16::MAX
        } else {
            (1u16 << valid) - 1
        };
        // Row k's 16 columns as bf16 in the low halves of 32-bit lanes (zero past d_in).
        let row = |k: usize| {
            if k >= d_in {
                return _mm512_setzero_si512();
            }
            // SAFETY: columns n0..n0 + valid of row k are inside `w` (masked load).
            let v = unsafe { _mm512_maskz_loadu_ps(mask, w.as_ptr().add(k * d_out + n0)) };
            _mm512_cvtepu16_epi32(m256i(_mm512_cvtneps_pbh(v)))
        };
        for (p, lanes) in dst.chunks_exact_mut(PANEL).enumerate() {
            let pair = _mm512_or_si512(row(2 * p), _mm512_slli_epi32::<16>(row(2 * p + 1)));
            // SAFETY: `lanes` holds exactly one register.
            unsafe { _mm512_storeu_si512(lanes.as_mut_ptr().cast(), pair) };
        }
    }

    /// One row of `x` as bf16 pairs: the row's values in order as bf16, which is already the
    /// pair layout (`x[2p]` low, `x[2p + 1]` high), the last pair's high half zero for odd
    /// lengths.
    ///
    /// # Safety
    /// The CPU has AVX-512 F and BF16, and `dst` holds `ceil(row.len() / 2)` lanes.
    #[target_feature(enable = "avx512f,avx512bw,avx512bf16")]
    pub(super) unsafe fn pack_row(row: &[f32], dst: &mut [u32]) {
        assert_eq!(dst.len(), row.len().div_ceil(2));
        for (i, lanes) in dst.chunks_mut(PANEL).enumerate() {
            // 32 values -> 16 lanes; masked at the end of the row.
            let load = |at: usize| {
                let left = row.len().saturating_sub(at).min(PANEL);
                let mask: __mmask16 = if left == PANEL {
                    u16::MAX
                } else {
                    (1u16 << left) - 1
                };
                // SAFETY: `left` values from `at` are inside `row` (masked load).
                unsafe { _mm512_maskz_loadu_ps(mask, row.as_ptr().add(at.min(row.len()))) }
            };
            let at = 2 * PANEL * i;
            let v = m512i(_mm512_cvtne2ps_pbh(load(at + PANEL), load(at)));
            let mask: __mmask16 = if lanes.len() == PANEL {
                u16::MAX
            } else {
                (1u16 << lanes.len()) - 1
            };
            // SAFETY: `lanes.len()` lanes from its start are inside `dst` (masked store).
            unsafe { _mm512_mask_storeu_epi32(lanes.as_mut_ptr().cast(), mask, v) };
        }
    }

    /// All rows of one task: tiles of [`TILE_ROWS`] rows x [`PANELS_PER_TILE`] panels.
    ///
    /// # Safety
    /// The CPU has AVX-512 F and BF16; `x` holds `rows x pairs`, `w` `panels x pairs x PANEL`,
    /// `bias` `panels x PANEL` values and `out` is valid for writes of `rows x d_out`.
    #[target_feature(enable = "avx512f,avx512bf16")]
    pub(super) unsafe fn rows(s: &Shape, x: &[u32], w: &[u32], bias: &[f32], out: *mut f32) {
        assert!(x.len() == s.rows * s.pairs && w.len() == s.panels * s.pairs * PANEL);
        assert!(bias.len() == s.panels * PANEL);
        for p0 in (0..s.panels).step_by(PANELS_PER_TILE) {
            let np = (s.panels - p0).min(PANELS_PER_TILE);
            let mut r0 = 0;
            while r0 < s.rows {
                let nr = if s.rows - r0 >= TILE_ROWS {
                    TILE_ROWS
                } else {
                    1
                };
                // SAFETY: rows r0..r0 + nr and panels p0..p0 + np are in range (above), the
                // caller's promises cover the rest.
                unsafe {
                    match (nr, np) {
                        (4, 4) => tile::<4, 4>(s, x, w, bias, out, r0, p0),
                        (4, 3) => tile::<4, 3>(s, x, w, bias, out, r0, p0),
                        (4, 2) => tile::<4, 2>(s, x, w, bias, out, r0, p0),
                        (4, _) => tile::<4, 1>(s, x, w, bias, out, r0, p0),
                        (_, 4) => tile::<1, 4>(s, x, w, bias, out, r0, p0),
                        (_, 3) => tile::<1, 3>(s, x, w, bias, out, r0, p0),
                        (_, 2) => tile::<1, 2>(s, x, w, bias, out, r0, p0),
                        (_, _) => tile::<1, 1>(s, x, w, bias, out, r0, p0),
                    }
                }
                r0 += nr;
            }
        }
    }

    /// Rows `r0..r0 + R` x panels `p0..p0 + P`: `R x P` accumulators that start at the bias,
    /// take one `vdpbf16ps` per pair, and are stored (the last panel masked to `d_out`).
    ///
    /// # Safety
    /// As [`rows`], with `r0 + R <= rows` and `p0 + P <= panels`.
    #[inline]
    #[target_feature(enable = "avx512f,avx512bf16")]
    #[allow(clippy::too_many_arguments)]
    unsafe fn tile<const R: usize, const P: usize>(
        s: &Shape,
        x: &[u32],
        w: &[u32],
        bias: &[f32],
        out: *mut f32,
        r0: usize,
        p0: usize,
    ) {
        let panel_len = s.pairs * PANEL;
        let mut start = [_mm512_setzero_ps(); P];
        for (j, column) in start.iter_mut().enumerate() {
            // SAFETY: panel p0 + j < panels, and `bias` holds panels x PANEL values.
            *column = unsafe { _mm512_loadu_ps(bias.as_ptr().add((p0 + j) * PANEL)) };
        }
        let mut acc = [start; R];
        let xs = x.as_ptr();
        let ws = w.as_ptr();
        for p in 0..s.pairs {
            let mut wv = [_mm512_setzero_si512(); P];
            for (j, v) in wv.iter_mut().enumerate() {
                // SAFETY: (p0 + j) * panel_len + p * PANEL + PANEL <= panels x pairs x PANEL.
                *v = unsafe { _mm512_loadu_si512(ws.add((p0 + j) * panel_len + p * PANEL).cast()) };
            }
            for (r, row) in acc.iter_mut().enumerate() {
                // SAFETY: (r0 + r) * pairs + p < rows x pairs.
                let xv = _mm512_set1_epi32(unsafe { *xs.add((r0 + r) * s.pairs + p) } as i32);
                for (a, &v) in row.iter_mut().zip(&wv) {
                    *a = _mm512_dpbf16_ps(*a, m512bh(xv), m512bh(v));
                }
            }
        }
        for (r, row) in acc.iter().enumerate() {
            for (j, &a) in row.iter().enumerate() {
                let n0 = (p0 + j) * PANEL;
                let valid = (s.d_out - n0).min(PANEL);
                let mask: __mmask16 = if valid == PANEL {
                    u16::MAX
                } else {
                    (1u16 << valid) - 1
                };
                // SAFETY: row r0 + r < rows and columns n0..n0 + valid < d_out of `out`.
                unsafe { _mm512_mask_storeu_ps(out.add((r0 + r) * s.d_out + n0), mask, a) };
            }
        }
    }

    /// The same 512 bits as 32 bf16 values.
    #[inline(always)]
    fn m512bh(v: __m512i) -> __m512bh {
        // SAFETY: both are plain 512-bit vectors.
        unsafe { std::mem::transmute(v) }
    }

    /// The same 512 bits as integers.
    #[inline(always)]
    fn m512i(v: __m512bh) -> __m512i {
        // SAFETY: both are plain 512-bit vectors.
        unsafe { std::mem::transmute(v) }
    }

    /// The same 256 bits as integers.
    #[inline(always)]
    fn m256i(v: __m256bh) -> __m256i {
        // SAFETY: both are plain 256-bit vectors.
        unsafe { std::mem::transmute(v) }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Rounding to nearest even at the halfway points, and exact round trips of bf16 values.
    #[test]
    fn bf16_rounds_to_nearest_even() {
        assert_eq!(to_bf16(1.0), 0x3f80);
        // 1 + 2^-8 is halfway between 1 and 1 + 2^-7: ties to the even 1.0.
        assert_eq!(to_bf16(1.0 + 1.0 / 256.0), 0x3f80);
        // 1 + 3 * 2^-8 is halfway between 1 + 2^-7 (odd) and 1 + 2^-6: up to the even.
        assert_eq!(to_bf16(1.0 + 3.0 / 256.0), 0x3f82);
        assert_eq!(from_bf16(to_bf16(-2.5)), -2.5);
        assert!(from_bf16(to_bf16(f32::NAN)).is_nan());
        assert_eq!(from_bf16(to_bf16(f32::INFINITY)), f32::INFINITY);
    }

    /// The kernel equals an f64 product of the bf16-rounded operands to f32 rounding, at
    /// shapes that leave partial tiles, panels and pairs.
    #[test]
    fn matches_the_product_of_rounded_operands() {
        if !supported() {
            eprintln!("skipped: this CPU lacks AVX-512 BF16");
            return;
        }
        let mut state = 7u64;
        let mut rand = move || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((state >> 40) as f32 / (1u64 << 24) as f32) * 2.0 - 1.0
        };
        for (rows, d_in, d_out) in [(1, 1, 1), (5, 7, 17), (70, 33, 70), (131, 128, 64)] {
            let x: Vec<f32> = (0..rows * d_in).map(|_| rand()).collect();
            let w: Vec<f32> = (0..d_in * d_out).map(|_| rand()).collect();
            let b: Vec<f32> = (0..d_out).map(|_| rand()).collect();
            let y = forward(&x, &w, &b, d_in, d_out);
            let round = |v: f32| from_bf16(to_bf16(v)) as f64;
            for r in 0..rows {
                for n in 0..d_out {
                    let want: f64 = b[n] as f64
                        + (0..d_in)
                            .map(|k| round(x[r * d_in + k]) * round(w[k * d_out + n]))
                            .sum::<f64>();
                    let got = y[r * d_out + n] as f64;
                    let tol = 1e-5 * (1.0 + d_in as f64);
                    assert!(
                        (got - want).abs() <= tol,
                        "{rows}x{d_in}x{d_out} [{r}, {n}]: {got} vs {want}"
                    );
                }
            }
        }
    }
}
