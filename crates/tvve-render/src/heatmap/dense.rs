//! The dense reference: score every voxel of the grid^3 lattice (RVT-2 `get_max_3d_frm_hm_cube`
//! builds and caches this 224^3 grid; TAVP recomputes it per sample). Kept as the oracle that the
//! fast search is tested against; O(grid^3 * views).

use nalgebra::Vector3;
use rayon::prelude::*;
use tvve_geom::Camera;

use super::sample::{ViewSampler, score_point, voxel_centre};
use super::{MostLikelyPoint, check_grid};
use crate::RenderError;

/// The best voxel by exhaustive search; ties go to the lowest `(x, y, z)` voxel index.
pub fn most_likely_point_dense(
    maps: &[&[f32]],
    cameras: &[Camera],
    grid: usize,
) -> Result<MostLikelyPoint, RenderError> {
    check_grid(grid)?;
    let views = ViewSampler::build(maps, cameras)?;
    let best = (0..grid)
        .into_par_iter()
        .map(|x| {
            let mut best = (f64::NEG_INFINITY, [x, 0, 0]);
            for y in 0..grid {
                for z in 0..grid {
                    let p = Vector3::new(
                        voxel_centre(x, grid),
                        voxel_centre(y, grid),
                        voxel_centre(z, grid),
                    );
                    let s = score_point(&views, p);
                    if s > best.0 {
                        best = (s, [x, y, z]);
                    }
                }
            }
            best
        })
        .reduce(
            || (f64::NEG_INFINITY, [usize::MAX; 3]),
            |a, b| {
                if b.0 > a.0 || (b.0 == a.0 && b.1 < a.1) {
                    b
                } else {
                    a
                }
            },
        );
    Ok(MostLikelyPoint::from_voxel(
        best.1,
        grid,
        best.0,
        grid * grid * grid,
    ))
}
