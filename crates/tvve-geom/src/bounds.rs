//! Axis-aligned scene bounds in the world frame, in RLBench's `[x0, y0, z0, x1, y1, z1]` order.

use nalgebra::Vector3;

use crate::GeomError;

/// An axis-aligned box `[min, max]` in metres (world frame).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SceneBounds {
    min: [f64; 3],
    max: [f64; 3],
}

impl SceneBounds {
    /// RVT-2 / PerAct `SCENE_BOUNDS` for RLBench: `[-0.3, -0.5, 0.6, 0.7, 0.5, 1.6]`.
    pub const RLBENCH: SceneBounds = SceneBounds {
        min: [-0.3, -0.5, 0.6],
        max: [0.7, 0.5, 1.6],
    };

    /// Bounds from corners; each `min` must be finite and below its `max`.
    pub fn new(min: [f64; 3], max: [f64; 3]) -> Result<Self, GeomError> {
        for axis in 0..3 {
            GeomError::check_finite("bounds min", min[axis])?;
            GeomError::check_finite("bounds max", max[axis])?;
            if min[axis] >= max[axis] {
                return Err(GeomError::InvalidBounds {
                    axis,
                    min: min[axis],
                    max: max[axis],
                });
            }
        }
        Ok(SceneBounds { min, max })
    }

    /// Bounds from RLBench's flat order `[x0, y0, z0, x1, y1, z1]`.
    pub fn from_flat(v: [f64; 6]) -> Result<Self, GeomError> {
        Self::new([v[0], v[1], v[2]], [v[3], v[4], v[5]])
    }

    /// The lower corner.
    pub fn min(&self) -> [f64; 3] {
        self.min
    }

    /// The upper corner.
    pub fn max(&self) -> [f64; 3] {
        self.max
    }

    /// Side lengths per axis.
    pub fn extent(&self) -> Vector3<f64> {
        Vector3::from(self.max) - Vector3::from(self.min)
    }

    /// The midpoint (RVT-2's `place_pc_in_cube` centre, even with its "mean" option).
    pub fn centre(&self) -> Vector3<f64> {
        (Vector3::from(self.max) + Vector3::from(self.min)) / 2.0
    }

    /// Whether `p` lies inside, boundaries included.
    pub fn contains(&self, p: [f64; 3]) -> bool {
        (0..3).all(|i| p[i] >= self.min[i] && p[i] <= self.max[i])
    }

    /// The bounds grown by `margin[i]` metres on both sides of axis `i` (shrunk for a negative
    /// margin, never past the centre).
    pub fn expanded(&self, margin: [f64; 3]) -> Self {
        let c = self.centre();
        SceneBounds {
            min: std::array::from_fn(|i| (self.min[i] - margin[i]).min(c[i])),
            max: std::array::from_fn(|i| (self.max[i] + margin[i]).max(c[i])),
        }
    }

    /// `p` moved to the nearest point inside.
    pub fn clamp(&self, p: [f64; 3]) -> [f64; 3] {
        std::array::from_fn(|i| p[i].clamp(self.min[i], self.max[i]))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn expanded_grows_each_axis_and_never_inverts() {
        let b = SceneBounds::RLBENCH.expanded([1.0, 0.5, 0.1]);
        let close = |a: [f64; 3], b: [f64; 3]| (0..3).all(|i| (a[i] - b[i]).abs() < 1e-12);
        assert!(close(b.min(), [-1.3, -1.0, 0.5]), "{b:?}");
        assert!(close(b.max(), [1.7, 1.0, 1.7]), "{b:?}");
        let shrunk = SceneBounds::RLBENCH.expanded([-5.0; 3]);
        assert_eq!(shrunk.min(), shrunk.max());
    }

    #[test]
    fn rlbench_bounds_centre_and_extent() {
        let b = SceneBounds::RLBENCH;
        assert!((b.centre() - Vector3::new(0.2, 0.0, 1.1)).norm() < 1e-12);
        assert!((b.extent() - Vector3::new(1.0, 1.0, 1.0)).norm() < 1e-12);
        assert!(b.contains([0.0, 0.0, 1.0]) && !b.contains([0.0, 0.0, 0.5]));
    }

    #[test]
    fn rejects_inverted_or_nan() {
        let err = SceneBounds::new([0.0, 1.0, 0.0], [1.0, 0.5, 1.0]).unwrap_err();
        assert_eq!(
            err,
            GeomError::InvalidBounds {
                axis: 1,
                min: 1.0,
                max: 0.5
            }
        );
        assert!(SceneBounds::new([f64::NAN, 0.0, 0.0], [1.0; 3]).is_err());
    }
}
