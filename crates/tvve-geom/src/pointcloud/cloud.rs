//! A coloured point cloud (xyz + rgb in [0, 1]) in a known frame, with the clean-up steps of the
//! data path: drop non-finite points, crop to scene bounds.

use std::marker::PhantomData;

use super::{Frame, World};
use crate::{GeomError, SceneBounds};

/// Points and colours as parallel arrays (structure of arrays keeps the renderer's loop tight).
#[derive(Debug, Clone, PartialEq)]
pub struct PointCloud<F: Frame> {
    xyz: Vec<[f32; 3]>,
    rgb: Vec<[f32; 3]>,
    frame: PhantomData<F>,
}

impl<F: Frame> Default for PointCloud<F> {
    fn default() -> Self {
        Self::with_capacity(0)
    }
}

impl<F: Frame> PointCloud<F> {
    /// A cloud from positions and colours (rgb in [0, 1]); the two must have equal lengths.
    pub fn new(xyz: Vec<[f32; 3]>, rgb: Vec<[f32; 3]>) -> Result<Self, GeomError> {
        if xyz.len() != rgb.len() {
            return Err(GeomError::LengthMismatch {
                what: "point cloud rgb (one colour per point)".into(),
                expected: xyz.len(),
                got: rgb.len(),
            });
        }
        Ok(PointCloud {
            xyz,
            rgb,
            frame: PhantomData,
        })
    }

    /// An empty cloud with room for `n` points.
    pub fn with_capacity(n: usize) -> Self {
        PointCloud {
            xyz: Vec::with_capacity(n),
            rgb: Vec::with_capacity(n),
            frame: PhantomData,
        }
    }

    /// Removes every point, keeping the allocation (for buffers reused across samples).
    pub fn clear(&mut self) {
        self.xyz.clear();
        self.rgb.clear();
    }

    /// Sets the number of points: new points are zero (black, at the origin), for callers that
    /// then fill [`Self::xyz_mut`] and [`Self::rgb_mut`] in place.
    pub fn resize(&mut self, n: usize) {
        self.xyz.resize(n, [0.0; 3]);
        self.rgb.resize(n, [0.0; 3]);
    }

    /// Appends one point.
    pub fn push(&mut self, xyz: [f32; 3], rgb: [f32; 3]) {
        self.xyz.push(xyz);
        self.rgb.push(rgb);
    }

    /// Appends all points of `other`.
    pub fn extend(&mut self, other: &PointCloud<F>) {
        self.xyz.extend_from_slice(&other.xyz);
        self.rgb.extend_from_slice(&other.rgb);
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.xyz.len()
    }

    /// Whether there are no points.
    pub fn is_empty(&self) -> bool {
        self.xyz.is_empty()
    }

    /// Positions in frame `F`.
    pub fn xyz(&self) -> &[[f32; 3]] {
        &self.xyz
    }

    /// Colours, rgb in [0, 1].
    pub fn rgb(&self) -> &[[f32; 3]] {
        &self.rgb
    }

    /// Mutable positions (for in-place transforms).
    pub fn xyz_mut(&mut self) -> &mut [[f32; 3]] {
        &mut self.xyz
    }

    /// Mutable colours (for colour augmentation).
    pub fn rgb_mut(&mut self) -> &mut [[f32; 3]] {
        &mut self.rgb
    }

    /// The points at `indices`, in that order (indices may repeat).
    pub fn select(&self, indices: &[usize]) -> PointCloud<F> {
        PointCloud {
            xyz: indices.iter().map(|&i| self.xyz[i]).collect(),
            rgb: indices.iter().map(|&i| self.rgb[i]).collect(),
            frame: PhantomData,
        }
    }

    /// Keeps the points for which `keep(xyz, rgb)` holds.
    pub fn retain(&mut self, mut keep: impl FnMut(&[f32; 3], &[f32; 3]) -> bool) {
        let mut w = 0;
        for r in 0..self.xyz.len() {
            if keep(&self.xyz[r], &self.rgb[r]) {
                self.xyz[w] = self.xyz[r];
                self.rgb[w] = self.rgb[r];
                w += 1;
            }
        }
        self.xyz.truncate(w);
        self.rgb.truncate(w);
    }

    /// Drops points with a NaN or infinite coordinate or colour (invalid depth is NaN by
    /// convention); returns how many were dropped.
    pub fn drop_non_finite(&mut self) -> usize {
        let before = self.len();
        self.retain(|p, c| p.iter().chain(c.iter()).all(|v| v.is_finite()));
        before - self.len()
    }

    /// Relabels the frame without touching the coordinates. Only for callers that know the
    /// coordinates already are in `G` (e.g. a file written in the cube frame).
    pub fn assume_frame<G: Frame>(self) -> PointCloud<G> {
        PointCloud {
            xyz: self.xyz,
            rgb: self.rgb,
            frame: PhantomData,
        }
    }
}

/// Per-axis minimum and maximum of `xyz` (`inf` and `-inf` for an empty slice).
pub fn bounding_box(xyz: &[[f32; 3]]) -> ([f32; 3], [f32; 3]) {
    let mut lo = [f32::INFINITY; 3];
    let mut hi = [f32::NEG_INFINITY; 3];
    for p in xyz {
        for a in 0..3 {
            lo[a] = lo[a].min(p[a]);
            hi[a] = hi[a].max(p[a]);
        }
    }
    (lo, hi)
}

impl PointCloud<World> {
    /// Keeps the points inside `bounds` (RVT-2 `move_pc_in_bound`), returning how many were
    /// dropped. An empty result is an error: no view can be rendered from it.
    pub fn crop(&mut self, bounds: &SceneBounds) -> Result<usize, GeomError> {
        let before = self.len();
        let (lo, hi) = (bounds.min(), bounds.max());
        self.retain(|p, _| (0..3).all(|i| (p[i] as f64) >= lo[i] && (p[i] as f64) <= hi[i]));
        if self.is_empty() {
            return Err(GeomError::EmptyCloud {
                stage: "crop to scene bounds".into(),
                before,
            });
        }
        Ok(before - self.len())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cloud(points: &[[f32; 3]]) -> PointCloud<World> {
        PointCloud::new(points.to_vec(), vec![[0.5; 3]; points.len()]).unwrap()
    }

    #[test]
    fn bounding_box_is_per_axis() {
        let (lo, hi) = bounding_box(&[[1.0, -2.0, 3.0], [-1.0, 5.0, 3.0], [0.0, 0.0, 4.0]]);
        assert_eq!((lo, hi), ([-1.0, -2.0, 3.0], [1.0, 5.0, 4.0]));
        let (lo, hi) = bounding_box(&[]);
        assert!(
            lo.iter().all(|v| *v == f32::INFINITY) && hi.iter().all(|v| *v == f32::NEG_INFINITY)
        );
    }

    #[test]
    fn drops_and_counts_non_finite_points() {
        let mut c = cloud(&[
            [0.0; 3],
            [f32::NAN, 0.0, 0.0],
            [0.0, f32::INFINITY, 1.0],
            [1.0; 3],
        ]);
        assert_eq!(c.drop_non_finite(), 2);
        assert_eq!(c.xyz(), &[[0.0; 3], [1.0; 3]]);
    }

    #[test]
    fn crop_keeps_inside_and_empty_is_a_typed_error() {
        let mut c = cloud(&[[0.0, 0.0, 1.0], [0.0, 0.0, 0.1], [0.5, 0.4, 1.5]]);
        assert_eq!(c.crop(&SceneBounds::RLBENCH).unwrap(), 1);
        assert_eq!(c.len(), 2);
        let mut far = cloud(&[[5.0, 5.0, 5.0]]);
        assert_eq!(
            far.crop(&SceneBounds::RLBENCH).unwrap_err(),
            GeomError::EmptyCloud {
                stage: "crop to scene bounds".into(),
                before: 1
            }
        );
    }

    #[test]
    fn length_mismatch_is_an_error() {
        assert!(PointCloud::<World>::new(vec![[0.0; 3]; 2], vec![[0.0; 3]]).is_err());
    }
}
