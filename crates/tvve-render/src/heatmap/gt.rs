//! Ground-truth heatmaps (RVT `generate_hm_from_pt`): a Gaussian of sigma 1.5 px around the
//! projection of the target point, zeroed below 3 sigma and normalised to sum 1. Unlike the
//! official TAVP code, which only asserts that the projection lies in [0, 224] (and records
//! -54 and 241 in a comment), a point outside a view yields an explicit `NotVisible`.

use nalgebra::Vector3;
use tvve_geom::Camera;

use crate::RenderError;

/// RVT's heatmap sigma in pixels.
pub const GT_SIGMA_PX: f32 = 1.5;

/// The target heatmap of one view.
#[derive(Debug, Clone, PartialEq)]
pub enum GtHeatmap {
    /// The point projects inside the image: a normalised truncated Gaussian (row-major).
    Visible {
        /// `width * height` values summing to 1.
        map: Vec<f32>,
        /// The continuous pixel position `(u, v)` of the point.
        uv: (f64, f64),
    },
    /// The point is behind the camera or projects outside the image; no target for this view.
    NotVisible,
}

impl GtHeatmap {
    /// The map, if visible.
    pub fn map(&self) -> Option<&[f32]> {
        match self {
            GtHeatmap::Visible { map, .. } => Some(map),
            GtHeatmap::NotVisible => None,
        }
    }
}

/// The target heatmap of `point` in every view, sigma in pixels (> 0).
pub fn gt_heatmaps(
    point: Vector3<f64>,
    cameras: &[Camera],
    sigma_px: f32,
) -> Result<Vec<GtHeatmap>, RenderError> {
    if !(sigma_px > 0.0 && sigma_px.is_finite()) {
        return Err(RenderError::NonPositive {
            what: "heatmap sigma_px".into(),
            value: sigma_px as f64,
        });
    }
    for v in point.iter() {
        tvve_geom::GeomError::check_finite("heatmap target point", *v)?;
    }
    Ok(cameras
        .iter()
        .map(|c| gt_heatmap(point, c, sigma_px))
        .collect())
}

fn gt_heatmap(point: Vector3<f64>, camera: &Camera, sigma: f32) -> GtHeatmap {
    let (w, h) = (camera.width(), camera.height());
    let Some(ip) = camera.project(point) else {
        return GtHeatmap::NotVisible;
    };
    if !(ip.u >= 0.0 && ip.v >= 0.0 && ip.u < w as f64 && ip.v < h as f64) {
        return GtHeatmap::NotVisible;
    }
    let mut map = vec![0.0f32; w * h];
    let sigma = sigma as f64;
    let reach = 3.0 * sigma;
    let inv = 1.0 / (2.0 * sigma * sigma);
    // Only pixels whose centre lies within 3 sigma can be non-zero.
    let c0 = ((ip.u - 0.5 - reach).floor().max(0.0)) as usize;
    let c1 = ((ip.u - 0.5 + reach).ceil().min(w as f64 - 1.0)) as usize;
    let r0 = ((ip.v - 0.5 - reach).floor().max(0.0)) as usize;
    let r1 = ((ip.v - 0.5 + reach).ceil().min(h as f64 - 1.0)) as usize;
    let threshold = (-4.5f64).exp();
    let mut sum = 0.0f64;
    for r in r0..=r1 {
        for c in c0..=c1 {
            let (du, dv) = (c as f64 + 0.5 - ip.u, r as f64 + 0.5 - ip.v);
            let g = (-(du * du + dv * dv) * inv).exp();
            if g >= threshold {
                map[r * w + c] = g as f32;
                sum += g;
            }
        }
    }
    // The pixel containing the point is always within 1 px, so sum > 0.
    let s = (1.0 / sum) as f32;
    map[r0 * w..(r1 + 1) * w].iter_mut().for_each(|v| *v *= s);
    GtHeatmap::Visible {
        map,
        uv: (ip.u, ip.v),
    }
}
