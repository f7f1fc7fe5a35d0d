//! Reading the MVT's patch feature maps at image pixels: RVT-2 / ARP "local features"
//! (bilinear sample at the stage-2 pixel, GT in training, predicted at inference) and the
//! per-view spatial max-pool. Both feed the action head.

use burn::tensor::{Device, Int, Tensor, TensorData};

/// Bilinear sample of `features: [n, c, h, w]` at one image pixel per map. `pixels[i] = (u, v)`
/// in image pixels of a `patch`-pixel grid (pixel centres at `i + 0.5`); positions outside the
/// map are clamped to its border, so a target projected off-image still reads the nearest patch.
pub fn sample_at_pixels(features: Tensor<4>, pixels: &[(f64, f64)], patch: usize) -> Tensor<2> {
    let [n, c, h, w] = features.dims();
    assert_eq!(pixels.len(), n, "one pixel per feature map");
    let device = features.device();
    let mut index = Vec::with_capacity(n * 4);
    let mut weight = Vec::with_capacity(n * 4);
    for &(u, v) in pixels {
        // Patch centres sit at (j + 0.5) * patch pixels.
        let x = (u / patch as f64 - 0.5).clamp(0.0, (w - 1) as f64);
        let y = (v / patch as f64 - 0.5).clamp(0.0, (h - 1) as f64);
        let (x0, y0) = (x.floor() as usize, y.floor() as usize);
        let (x1, y1) = ((x0 + 1).min(w - 1), (y0 + 1).min(h - 1));
        let (fx, fy) = (x - x0 as f64, y - y0 as f64);
        for (yy, xx, wgt) in [
            (y0, x0, (1.0 - fx) * (1.0 - fy)),
            (y0, x1, fx * (1.0 - fy)),
            (y1, x0, (1.0 - fx) * fy),
            (y1, x1, fx * fy),
        ] {
            index.push((yy * w + xx) as i64);
            weight.push(wgt as f32);
        }
    }
    let flat = features.reshape([n, c, h * w]);
    let index =
        Tensor::<3, Int>::from_data(TensorData::new(index, [n, 1, 4]), &device).expand([n, c, 4]);
    let weight = weights_tensor(weight, n, &device);
    (flat.gather(2, index) * weight).sum_dim(2).reshape([n, c])
}

fn weights_tensor(weight: Vec<f32>, n: usize, device: &Device) -> Tensor<3> {
    Tensor::from_data(TensorData::new(weight, [n, 1, 4]), device)
}

/// Spatial max over each map: `[n, c, h, w]` -> `[n, c]`.
pub fn max_pool(features: Tensor<4>) -> Tensor<2> {
    let [n, c, h, w] = features.dims();
    features.reshape([n, c, h * w]).max_dim(2).reshape([n, c])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::layers::to_vec;

    #[test]
    fn bilinear_sample_interpolates_between_patch_centres() {
        let device = Device::flex();
        // One map, one channel, 2x2 patches of 4 px: values 0, 1 / 2, 3.
        let f = Tensor::<1>::from_floats([0.0, 1.0, 2.0, 3.0], &device).reshape([1, 1, 2, 2]);
        // Halfway between the four patch centres (2, 2), (6, 2), (2, 6), (6, 6).
        let mid = to_vec(sample_at_pixels(f.clone(), &[(4.0, 4.0)], 4));
        assert!((mid[0] - 1.5).abs() < 1e-6);
        // On a centre: exact value; off the map: clamped to the border.
        assert!((to_vec(sample_at_pixels(f.clone(), &[(6.0, 2.0)], 4))[0] - 1.0).abs() < 1e-6);
        assert!((to_vec(sample_at_pixels(f.clone(), &[(-50.0, 99.0)], 4))[0] - 2.0).abs() < 1e-6);
        assert_eq!(to_vec(max_pool(f)), vec![3.0]);
    }
}
