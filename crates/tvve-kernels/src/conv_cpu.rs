//! The CPU kernel behind [`super::conv2d`] on the `flex` backend: a 2-D convolution (one group,
//! no dilation, the same stride and padding on both axes) as `im2col` + `gemm` per image, on
//! rayon's threads. burn-flex's convolution converted every input to channels-last and back on
//! the calling thread alone, and its backward ran as further convolutions; `perf` put the
//! MVT's convolutions (the patchify and the convex upsampler's) at ~4.5 % of a training step's
//! samples, nearly all on the main thread while the other core waited.
//!
//! Forward: one task per (image, block of output pixels) gathers its patch matrix
//! `cols: [c_in kh kw, pixels]` and runs `y = W cols + b` into the NCHW output, the bias
//! written first. Backward: one task per image rebuilds `cols` and computes its share of
//! `dW = g cols^T` and `db`, and (when the input needs it) `dcols = W^T g` scattered back into
//! `dx` (col2im); the per-image shares are summed in image order, so results do not depend on
//! the number of threads. A 1x1 convolution reads the input as its own patch matrix.

mod patches;

use rayon::prelude::*;

use super::gemm::{Product, SharedOut, Strided, filled, product, uninit};
use super::simd::add_into;
use patches::{col2im, im2col};

/// Multiply-adds a forward task aims at (as the linear kernel's row blocks).
const BLOCK_MACS: usize = 1 << 22;

/// The sizes of one convolution: `x: [batch, c_in, h, w]`, `weight: [c_out, c_in, kh, kw]`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ConvDims {
    /// Images.
    pub batch: usize,
    /// Input channels.
    pub c_in: usize,
    /// Input height.
    pub h: usize,
    /// Input width.
    pub w: usize,
    /// Output channels.
    pub c_out: usize,
    /// Kernel height.
    pub kh: usize,
    /// Kernel width.
    pub kw: usize,
    /// Stride on both axes.
    pub stride: usize,
    /// Zero padding on every side.
    pub pad: usize,
}

impl ConvDims {
    /// Output `(height, width)`, or `None` when the kernel does not fit the padded input.
    pub fn output(&self) -> Option<(usize, usize)> {
        let (ph, pw) = (self.h + 2 * self.pad, self.w + 2 * self.pad);
        if self.stride == 0 || self.kh == 0 || self.kw == 0 || ph < self.kh || pw < self.kw {
            return None;
        }
        Some((
            (ph - self.kh) / self.stride + 1,
            (pw - self.kw) / self.stride + 1,
        ))
    }

    /// Output pixels per image.
    pub(super) fn pixels(&self) -> usize {
        self.output().map_or(0, |(ho, wo)| ho * wo)
    }

    /// Rows of the patch matrix (`c_in kh kw`).
    pub(super) fn patch(&self) -> usize {
        self.c_in * self.kh * self.kw
    }

    /// The input is its own patch matrix.
    fn pointwise(&self) -> bool {
        self.kh == 1 && self.kw == 1 && self.stride == 1 && self.pad == 0
    }

    fn check(&self, x: &[f32], w: &[f32]) {
        assert!(
            self.output().is_some(),
            "conv2d: kernel larger than the input"
        );
        assert_eq!(
            x.len(),
            self.batch * self.c_in * self.h * self.w,
            "conv2d: input size"
        );
        assert_eq!(w.len(), self.c_out * self.patch(), "conv2d: weight size");
    }
}

/// `y = conv(x, W) + b` as `[batch, c_out, ho, wo]` for `x: [batch, c_in, h, w]`,
/// `w: [c_out, c_in, kh, kw]` and `b: [c_out]`.
pub fn forward(d: &ConvDims, x: &[f32], w: &[f32], b: &[f32]) -> Vec<f32> {
    d.check(x, w);
    assert_eq!(b.len(), d.c_out, "conv2d: bias size");
    let (pixels, k, c_out) = (d.pixels(), d.patch(), d.c_out);
    let per = (BLOCK_MACS / (c_out * k).max(1)).clamp(64, pixels.max(64));
    let tiles = pixels.div_ceil(per);
    let len = d.batch * c_out * pixels;
    let mut y = uninit(len);
    let out = SharedOut(y.as_mut_ptr());
    (0..d.batch * tiles).into_par_iter().for_each(|t| {
        let (img, tile) = (t / tiles, t % tiles);
        let (p0, p1) = (tile * per, ((tile + 1) * per).min(pixels));
        let xi = &x[img * d.c_in * d.h * d.w..][..d.c_in * d.h * d.w];
        let gathered;
        let cols = if d.pointwise() {
            Strided::rows(xi, p0, pixels)
        } else {
            gathered = im2col(d, xi, (p0, p1));
            Strided::rows(&gathered, 0, p1 - p0)
        };
        let dst = out.at(img * c_out * pixels + p0);
        // SAFETY: task `t` owns columns `p0..p1` of image `img`'s `[c_out, pixels]` output
        // block: it writes the bias into them, then the product accumulates onto them.
        unsafe {
            for (o, &bias) in b.iter().enumerate() {
                let row = dst.add(o * pixels);
                for j in 0..p1 - p0 {
                    row.add(j).write(bias);
                }
            }
            let how = Product {
                scale: 1.0,
                accumulate: true,
                parallel: false,
            };
            product(
                (c_out, p1 - p0, k),
                dst,
                pixels,
                Strided::rows(w, 0, k),
                cols,
                how,
            );
        }
    });
    // SAFETY: the tasks covered every (image, column block): all of `y`.
    unsafe { filled(y, len) }
}

/// The gradients `(dx, dW, db)` of [`forward`] for the output gradient `g`; `dx` is empty
/// unless `need_dx` (the input of a first layer needs none).
pub fn backward(
    d: &ConvDims,
    x: &[f32],
    w: &[f32],
    g: &[f32],
    need_dx: bool,
) -> (Vec<f32>, Vec<f32>, Vec<f32>) {
    d.check(x, w);
    let (pixels, k, c_out) = (d.pixels(), d.patch(), d.c_out);
    assert_eq!(
        g.len(),
        d.batch * c_out * pixels,
        "conv2d backward: gradient size"
    );
    let image = d.c_in * d.h * d.w;
    let mut dx = if need_dx {
        vec![0.0f32; d.batch * image]
    } else {
        Vec::new()
    };
    let plain = Product::scaled(1.0);
    let task = |img: usize, dxi: Option<&mut [f32]>| -> (Vec<f32>, Vec<f32>) {
        let xi = &x[img * image..][..image];
        let gi = &g[img * c_out * pixels..][..c_out * pixels];
        let gathered;
        let cols: &[f32] = if d.pointwise() {
            xi
        } else {
            gathered = im2col(d, xi, (0, pixels));
            &gathered
        };
        let db: Vec<f32> = gi.chunks_exact(pixels).map(|r| r.iter().sum()).collect();
        let mut dw = uninit(c_out * k);
        // SAFETY: `gi` is `[c_out, pixels]`, `cols^T` is read from `cols: [k, pixels]` as
        // `[pixels, k]`; the product writes all of `dw`.
        let dw = unsafe {
            product(
                (c_out, k, pixels),
                dw.as_mut_ptr(),
                k,
                Strided::rows(gi, 0, pixels),
                Strided::transposed(cols, 0, pixels),
                plain,
            );
            filled(dw, c_out * k)
        };
        if let Some(dxi) = dxi {
            let mut dcols = uninit(k * pixels);
            // SAFETY: `W^T` is read from `w: [c_out, k]` as `[k, c_out]`; the product writes
            // all of `dcols`.
            let dcols = unsafe {
                product(
                    (k, pixels, c_out),
                    dcols.as_mut_ptr(),
                    pixels,
                    Strided::transposed(w, 0, k),
                    Strided::rows(gi, 0, pixels),
                    plain,
                );
                filled(dcols, k * pixels)
            };
            if d.pointwise() {
                dxi.copy_from_slice(&dcols);
            } else {
                col2im(d, &dcols, dxi);
            }
        }
        (dw, db)
    };
    let shares: Vec<(Vec<f32>, Vec<f32>)> = if need_dx {
        dx.par_chunks_mut(image)
            .enumerate()
            .map(|(img, dxi)| task(img, Some(dxi)))
            .collect()
    } else {
        (0..d.batch)
            .into_par_iter()
            .map(|img| task(img, None))
            .collect()
    };
    let (mut dw, mut db) = (vec![0.0f32; c_out * k], vec![0.0f32; c_out]);
    for (sw, sb) in shares {
        add_into(&mut dw, &sw);
        add_into(&mut db, &sb);
    }
    (dx, dw, db)
}

#[cfg(test)]
mod tests {
    use burn::backend::Flex;
    use burn::backend::flex::FlexTensor;
    use burn::nn::PaddingConfig2d;
    use burn::nn::conv::{Conv2d, Conv2dConfig};
    use burn::tensor::{Device, Distribution, Tensor, TensorData};

    use super::super::assert_close as close;
    use super::super::decomposed::decomposed_conv2d_backward;
    use super::super::{FusedOps, conv_options, conv2d};
    use crate::to_vec;

    fn layer(c: [usize; 2], k: usize, stride: usize, pad: usize, device: &Device) -> Conv2d {
        Conv2dConfig::new(c, [k, k])
            .with_stride([stride, stride])
            .with_padding(PaddingConfig2d::Explicit(pad, pad, pad, pad))
            .init(device)
    }

    /// Output and the input, weight and bias gradients agree with burn-nn's `Conv2d` (burn's
    /// convolution and its autodiff) for 3x3 same-size, strided, 1x1 and patchify layers,
    /// and with an input that needs no gradient; one case splits each image into pixel blocks.
    #[test]
    fn fused_conv2d_matches_burn_nn_and_its_gradients() {
        let device = Device::flex().autodiff();
        device.seed(3);
        // (channels, kernel, stride, padding, input h x w, input needs a gradient)
        let cases = [
            ([4, 5], 3, 1, 1, [7, 6], true),
            ([3, 2], 3, 2, 1, [9, 8], true),
            ([6, 7], 1, 1, 0, [5, 4], true),
            ([3, 8], 4, 4, 0, [8, 12], false),
            // Two pixel blocks per image, the second starting mid-row (77 of 11 x 13).
            ([300, 20], 3, 1, 1, [11, 13], true),
        ];
        for (channels, k, stride, pad, [h, w], tracked) in cases {
            let conv = layer(channels, k, stride, pad, &device);
            let x: Tensor<4> =
                Tensor::random([2, channels[0], h, w], Distribution::Default, &device);
            let input = || {
                if tracked {
                    x.clone().require_grad()
                } else {
                    x.clone()
                }
            };
            let (xa, xb) = (input(), input());
            let ya = conv2d(&conv, xa.clone());
            let yb = conv.forward(xb.clone());
            let what = format!("{channels:?} k{k} s{stride} p{pad}");
            close(&to_vec(ya.clone()), &to_vec(yb.clone()), 1e-5, &what);
            let r: Tensor<4> = Tensor::random(ya.dims(), Distribution::Default, &device);
            let ga = (ya * r.clone()).sum().backward();
            let gb = (yb * r).sum().backward();
            if tracked {
                let (dxa, dxb) = (xa.grad(&ga).unwrap(), xb.grad(&gb).unwrap());
                close(&to_vec(dxa), &to_vec(dxb), 1e-4, &format!("{what} dx"));
            }
            let (dwa, dwb) = (
                conv.weight.grad(&ga).unwrap(),
                conv.weight.grad(&gb).unwrap(),
            );
            close(&to_vec(dwa), &to_vec(dwb), 1e-4, &format!("{what} dw"));
            let bias = conv.bias.as_ref().unwrap();
            let (dba, dbb) = (bias.grad(&ga).unwrap(), bias.grad(&gb).unwrap());
            close(&to_vec(dba), &to_vec(dbb), 1e-4, &format!("{what} db"));
        }
    }

    /// The standard-op backward (what the Vulkan backend runs) agrees with the kernel.
    #[test]
    fn the_decomposed_backward_matches_the_kernel() {
        let mut rng = tvve_geom::SeededRng::new(8);
        let mut draw =
            |n: usize| -> Vec<f32> { (0..n).map(|_| rng.uniform(-1.0, 1.0) as f32).collect() };
        let (x, w, b, g) = (
            draw(2 * 3 * 5 * 6),
            draw(4 * 3 * 9),
            draw(4),
            draw(2 * 4 * 3 * 3),
        );
        let t = |v: &Vec<f32>, shape: Vec<usize>| {
            FlexTensor::from_data(TensorData::new(v.clone(), shape))
        };
        let args = || {
            (
                t(&x, vec![2, 3, 5, 6]),
                t(&w, vec![4, 3, 3, 3]),
                t(&b, vec![4]),
                t(&g, vec![2, 4, 3, 3]),
            )
        };
        let (xa, wa, ba, ga) = args();
        let kernel = <Flex as FusedOps>::fused_conv2d_backward(xa, wa, ba, ga, 2, 1, true);
        let (xa, wa, ba, ga) = args();
        let standard = decomposed_conv2d_backward::<Flex>(xa, wa, ba, ga, conv_options(2, 1));
        let v = |t: FlexTensor| t.into_data().try_to_vec::<f32>().unwrap();
        close(&v(kernel.0), &v(standard.0), 1e-5, "dx");
        close(&v(kernel.1), &v(standard.1), 1e-5, "dw");
        close(&v(kernel.2), &v(standard.2), 1e-5, "db");
    }
}
