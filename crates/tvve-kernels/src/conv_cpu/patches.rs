//! The patch matrix of a convolution (`im2col`) and its transpose's scatter (`col2im`), for
//! the convolution kernel ([`super`]). The general form walks one (patch row, output row)
//! segment at a time.
//! The MVT's convex upsampler runs 3x3 "same" convolutions (stride 1, output the input's size)
//! on 14 x 14 maps, so its segments are 12-14 values long and their bookkeeping cost more than
//! the copies: `perf` put `im2col` and `col2im` at ~3.5 % of a `small` training step. Stride 1
//! gets its own paths: in a same convolution output pixel `p` of a patch row reads input
//! pixel `p + offset`, one contiguous copy per patch row with the outside columns zeroed after;
//! `col2im` adds whole row slices. Both move the same values, and `col2im` adds them in the
//! same order, as the general form: the results are bit for bit the same (tests below).

use super::ConvDims;
use crate::gemm::{filled, uninit};

/// Patch matrix columns `p0..p1` of one image `x: [c_in, h, w]`, row-major `[patch, p1 - p0]`.
pub(super) fn im2col(d: &ConvDims, x: &[f32], pixels: (usize, usize)) -> Vec<f32> {
    if d.stride == 1 && d.output() == Some((d.h, d.w)) {
        im2col_same(d, x, pixels)
    } else {
        im2col_segments(d, x, pixels)
    }
}

/// Adds the patch-matrix gradient `dcols: [patch, pixels]` of one image into `dx: [c_in, h, w]`.
pub(super) fn col2im(d: &ConvDims, dcols: &[f32], dx: &mut [f32]) {
    if d.stride == 1 {
        col2im_stride_1(d, dcols, dx);
    } else {
        col2im_segments(d, dcols, dx);
    }
}

/// The output columns `ox` whose kernel column `kx` reads inside the input (`0 <= ox s + kx -
/// pad < w`), as a range (empty when none do), among `wo` output columns.
fn inside_columns(d: &ConvDims, kx: usize, wo: usize) -> (usize, usize) {
    let lo = d.pad.saturating_sub(kx).div_ceil(d.stride);
    let hi = (d.w + d.pad).saturating_sub(kx).div_ceil(d.stride).min(wo);
    (lo.min(hi), hi)
}

/// The input row that kernel row `ky` reads for output row `oy`, or `None` in the padding.
fn input_row(d: &ConvDims, ky: usize, oy: usize) -> Option<usize> {
    (oy * d.stride + ky)
        .checked_sub(d.pad)
        .filter(|&iy| iy < d.h)
}

/// One row of the patch matrix: input channel `c`, kernel offset `(ky, kx)`, and the output
/// columns `lo..hi` whose reads fall inside the input.
#[derive(Debug, Clone, Copy)]
struct PatchRow {
    c: usize,
    ky: usize,
    kx: usize,
    lo: usize,
    hi: usize,
}

/// Calls `segment(row, oy, (ox0, ox1), at)` for every patch row and every output row `oy` that
/// output pixels `p0..p1` touch, the row's columns `ox0..ox1` lying at offset `at` of a
/// `[patch, p1 - p0]` patch block. The segments are listed once and the patch rows walked in
/// order, so the inner loops do no division (they cost ~2 ns per element with one per segment).
fn for_each_segment(
    d: &ConvDims,
    (p0, p1): (usize, usize),
    mut segment: impl FnMut(PatchRow, usize, (usize, usize), usize),
) {
    let wo = d.output().map_or(1, |(_, wo)| wo);
    let n = p1 - p0;
    let mut segments = Vec::new();
    let (mut oy, mut ox0, mut p) = (p0 / wo, p0 % wo, p0);
    while p < p1 {
        let ox1 = (ox0 + p1 - p).min(wo);
        segments.push((oy, (ox0, ox1), p - p0));
        p += ox1 - ox0;
        (oy, ox0) = (oy + 1, 0);
    }
    let mut base = 0;
    for c in 0..d.c_in {
        for ky in 0..d.kh {
            for kx in 0..d.kw {
                let (lo, hi) = inside_columns(d, kx, wo);
                let row = PatchRow { c, ky, kx, lo, hi };
                for &(oy, cols, at) in &segments {
                    segment(row, oy, cols, base + at);
                }
                base += n;
            }
        }
    }
}

/// [`im2col`] for any convolution: per (patch row, output row) the padding is zeroed and the
/// inside copied.
fn im2col_segments(d: &ConvDims, x: &[f32], (p0, p1): (usize, usize)) -> Vec<f32> {
    let mut cols = uninit(d.patch() * (p1 - p0));
    let out = cols.spare_capacity_mut();
    for_each_segment(d, (p0, p1), |row, oy, (ox0, ox1), at| {
        let dst = &mut out[at..at + ox1 - ox0];
        let Some(iy) = input_row(d, row.ky, oy) else {
            dst.iter_mut().for_each(|o| _ = o.write(0.0));
            return;
        };
        let src = &x[(row.c * d.h + iy) * d.w..][..d.w];
        let (a, b) = (row.lo.clamp(ox0, ox1) - ox0, row.hi.clamp(ox0, ox1) - ox0);
        let (left, rest) = dst.split_at_mut(a);
        let (inside, right) = rest.split_at_mut(b - a);
        left.iter_mut().chain(right).for_each(|o| _ = o.write(0.0));
        if !inside.is_empty() {
            let first = (ox0 + a) * d.stride + row.kx - d.pad;
            if d.stride == 1 {
                for (o, &v) in inside.iter_mut().zip(&src[first..]) {
                    o.write(v);
                }
            } else {
                for (j, o) in inside.iter_mut().enumerate() {
                    o.write(src[first + j * d.stride]);
                }
            }
        }
    });
    // SAFETY: the segments cover every (patch row, pixel) of the block once.
    unsafe { filled(cols, d.patch() * (p1 - p0)) }
}

/// [`col2im`] for any convolution, one output-row segment at a time.
fn col2im_segments(d: &ConvDims, dcols: &[f32], dx: &mut [f32]) {
    for_each_segment(d, (0, d.pixels()), |row, oy, (ox0, ox1), at| {
        let Some(iy) = input_row(d, row.ky, oy) else {
            return;
        };
        let dst = &mut dx[(row.c * d.h + iy) * d.w..][..d.w];
        let (lo, hi) = (row.lo.max(ox0), row.hi.min(ox1));
        for ox in lo..hi {
            dst[ox * d.stride + row.kx - d.pad] += dcols[at + ox - ox0];
        }
    });
}

/// [`im2col`] for a same convolution (stride 1, `ho = h`, `wo = w`): patch row `(c, ky, kx)`
/// of pixel `p = oy w + ox` is input pixel `p + (ky - pad) w + (kx - pad)` of channel `c`, so
/// each patch row is one contiguous copy (zeros where that index leaves the image, above and
/// below it), then the columns `ox` outside the kernel column's inside range are zeroed (the
/// copy wrapped them around from the neighbouring row).
fn im2col_same(d: &ConvDims, x: &[f32], (p0, p1): (usize, usize)) -> Vec<f32> {
    let (w, n) = (d.w, p1 - p0);
    let plane = d.h * w;
    let mut cols = uninit(d.patch() * n);
    let out = cols.spare_capacity_mut();
    let mut rows = out.chunks_exact_mut(n.max(1));
    for c in 0..d.c_in {
        let src = &x[c * plane..][..plane];
        for ky in 0..d.kh {
            for kx in 0..d.kw {
                let Some(dst) = rows.next() else { break };
                let (lo, hi) = inside_columns(d, kx, w);
                // Input pixel = output pixel + offset: the tile's pixels `a..b` read inside.
                let offset = (ky * w + kx) as isize - (d.pad * w + d.pad) as isize;
                let a = p0.max(offset.min(0).unsigned_abs()).min(p1);
                let b = p1.min(plane.saturating_sub_signed(offset)).max(a);
                let (head, rest) = dst.split_at_mut(a - p0);
                let (inside, tail) = rest.split_at_mut(b - a);
                head.iter_mut().chain(tail).for_each(|o| _ = o.write(0.0));
                if b > a {
                    let first = a.wrapping_add_signed(offset);
                    for (o, &v) in inside.iter_mut().zip(&src[first..first + (b - a)]) {
                        o.write(v);
                    }
                }
                if lo == 0 && hi == w {
                    continue;
                }
                let mut row = p0 - p0 % w;
                while row < p1 {
                    for ox in (0..lo).chain(hi..w) {
                        let p = row + ox;
                        if (p0..p1).contains(&p) {
                            dst[p - p0].write(0.0);
                        }
                    }
                    row += w;
                }
            }
        }
    }
    // SAFETY: every patch row's `n` values were written: the zeros outside `a..b`, the copy
    // inside it (the column fix-up only rewrites some of them).
    unsafe { filled(cols, d.patch() * n) }
}

/// [`col2im`] for stride 1: per patch row and output row, the inside columns as one slice
/// added onto the input row they read, in the general form's order.
fn col2im_stride_1(d: &ConvDims, dcols: &[f32], dx: &mut [f32]) {
    let Some((ho, wo)) = d.output() else { return };
    let pixels = ho * wo;
    let mut rows = dcols.chunks_exact(pixels.max(1));
    for c in 0..d.c_in {
        let plane = &mut dx[c * d.h * d.w..][..d.h * d.w];
        for ky in 0..d.kh {
            for kx in 0..d.kw {
                let Some(src) = rows.next() else { return };
                let (lo, hi) = inside_columns(d, kx, wo);
                if lo >= hi {
                    continue;
                }
                for oy in 0..ho {
                    let Some(iy) = input_row(d, ky, oy) else {
                        continue;
                    };
                    let dst = &mut plane[iy * d.w + lo + kx - d.pad..][..hi - lo];
                    for (o, &v) in dst.iter_mut().zip(&src[oy * wo + lo..][..hi - lo]) {
                        *o += v;
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn dims(c_in: usize, (h, w): (usize, usize), k: usize, stride: usize, pad: usize) -> ConvDims {
        ConvDims {
            batch: 1,
            c_in,
            h,
            w,
            c_out: 1,
            kh: k,
            kw: k,
            stride,
            pad,
        }
    }

    fn values(n: usize, seed: u64) -> Vec<f32> {
        let mut rng = tvve_geom::SeededRng::new(seed);
        (0..n).map(|_| rng.uniform(-1.0, 1.0) as f32).collect()
    }

    fn bits(v: &[f32]) -> Vec<u32> {
        v.iter().map(|x| x.to_bits()).collect()
    }

    proptest! {
        /// The stride-1 paths give the general form's values bit for bit: any kernel, padding
        /// and image size, whole images and pixel tiles that start and end mid-row.
        #[test]
        fn stride_1_paths_match_the_general_form(
            c_in in 1usize..4, h in 1usize..9, w in 1usize..9, k in 1usize..6,
            pad in 0usize..3, cut in 0.0f64..1.0, seed in 0u64..1000,
        ) {
            let d = dims(c_in, (h, w), k, 1, pad);
            prop_assume!(d.output().is_some());
            let pixels = d.pixels();
            let x = values(c_in * h * w, seed);
            let mid = (pixels as f64 * cut) as usize;
            for tile in [(0, pixels), (0, mid), (mid, pixels)] {
                prop_assert_eq!(bits(&im2col(&d, &x, tile)), bits(&im2col_segments(&d, &x, tile)));
            }
            let dcols = values(d.patch() * pixels, seed + 1);
            let start = values(c_in * h * w, seed + 2);
            let (mut fast, mut general) = (start.clone(), start);
            col2im(&d, &dcols, &mut fast);
            col2im_segments(&d, &dcols, &mut general);
            prop_assert_eq!(bits(&fast), bits(&general));
        }
    }

    /// The fast paths are the ones taken where they apply (so the property above covers them).
    #[test]
    fn same_convolutions_take_the_contiguous_path() {
        let same = dims(2, (5, 4), 3, 1, 1);
        assert_eq!(same.output(), Some((5, 4)));
        let x = values(40, 1);
        assert_eq!(
            bits(&im2col(&same, &x, (0, 20))),
            bits(&im2col_same(&same, &x, (0, 20)))
        );
        // Stride 2 keeps the general form.
        let strided = dims(2, (6, 6), 3, 2, 1);
        let x = values(72, 2);
        let pixels = strided.pixels();
        assert_eq!(
            bits(&im2col(&strided, &x, (0, pixels))),
            bits(&im2col_segments(&strided, &x, (0, pixels)))
        );
    }
}
