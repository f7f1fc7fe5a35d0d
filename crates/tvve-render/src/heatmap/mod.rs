//! Heatmaps: ground-truth targets of a 3D point in every view, and per-view heatmaps back to the
//! most likely 3D point (fast branch and bound, and the dense oracle it is tested against).

mod dense;
mod gt;
mod pyramid;
mod sample;
mod search;

pub use dense::most_likely_point_dense;
pub use gt::{GT_SIGMA_PX, GtHeatmap, gt_heatmaps};
pub use search::most_likely_point;

use nalgebra::Vector3;

use crate::RenderError;

/// The result of a heatmap search.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MostLikelyPoint {
    /// The voxel centre in the cube frame the cameras are posed in.
    pub point: Vector3<f64>,
    /// The voxel index `(x, y, z)` in the `grid^3` lattice.
    pub voxel: [usize; 3],
    /// Its score: the mean over views of the heatmap at its projection.
    pub score: f64,
    /// Voxels or cells examined (grid^3 for the dense search).
    pub evaluated: usize,
}

impl MostLikelyPoint {
    fn from_voxel(voxel: [usize; 3], grid: usize, score: f64, evaluated: usize) -> Self {
        MostLikelyPoint {
            point: Vector3::from(voxel.map(|i| sample::voxel_centre(i, grid))),
            voxel,
            score,
            evaluated,
        }
    }
}

fn check_grid(grid: usize) -> Result<(), RenderError> {
    if grid == 0 {
        return Err(RenderError::NonPositive {
            what: "heatmap search grid".into(),
            value: 0.0,
        });
    }
    Ok(())
}
