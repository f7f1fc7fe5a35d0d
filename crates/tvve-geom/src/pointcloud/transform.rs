//! Uniform scale + translation between frames: RVT-2's `place_pc_in_cube` (world -> cube: centre
//! of the scene bounds to the origin, scale 2 / max extent) and the stage-2 zoom (`trans_pc`:
//! p' = factor * (p - loc)). They compose and invert exactly, so a prediction made in the zoomed
//! frame maps back to the world with one transform.

use std::marker::PhantomData;

use super::{Cube, Frame, Point, PointCloud, World};
use crate::{GeomError, SceneBounds};

/// `p_to = scale * p_from + offset`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Similarity<From: Frame, To: Frame> {
    scale: f64,
    offset: [f64; 3],
    frames: PhantomData<(From, To)>,
}

impl Similarity<World, Cube> {
    /// RVT-2 `place_pc_in_cube`: the bounds' midpoint goes to the origin and the largest side to
    /// length 2, so the whole scene lies in `[-1, 1]^3`. For RLBench: centre (0.2, 0, 1.1), 2/m.
    pub fn place_in_cube(bounds: &SceneBounds) -> Self {
        let scale = 2.0 / bounds.extent().max();
        let c = bounds.centre();
        Similarity::new_unchecked(scale, [-scale * c.x, -scale * c.y, -scale * c.z])
    }
}

impl Similarity<Cube, Cube> {
    /// Zoom by `factor` around `centre`: `p' = factor * (p - centre)` (RVT-2 stage 2 uses 4).
    pub fn zoom(centre: Point<Cube>, factor: f64) -> Result<Self, GeomError> {
        GeomError::check_positive("zoom factor", factor)?;
        for v in centre.xyz {
            GeomError::check_finite("zoom centre", v)?;
        }
        let c = centre.xyz;
        Ok(Similarity::new_unchecked(
            factor,
            [-factor * c[0], -factor * c[1], -factor * c[2]],
        ))
    }
}

impl<From: Frame, To: Frame> Similarity<From, To> {
    fn new_unchecked(scale: f64, offset: [f64; 3]) -> Self {
        Similarity {
            scale,
            offset,
            frames: PhantomData,
        }
    }

    /// The scale factor (cube units per source unit).
    pub fn scale(&self) -> f64 {
        self.scale
    }

    /// Maps a point.
    pub fn apply(&self, p: Point<From>) -> Point<To> {
        Point::new(std::array::from_fn(|i| {
            self.scale * p.xyz[i] + self.offset[i]
        }))
    }

    /// Maps every point of a cloud (colours unchanged).
    pub fn apply_cloud(&self, cloud: &PointCloud<From>) -> PointCloud<To> {
        let mut out = cloud.clone().assume_frame::<To>();
        for p in out.xyz_mut() {
            *p = std::array::from_fn(|i| (self.scale * p[i] as f64 + self.offset[i]) as f32);
        }
        out
    }

    /// The inverse map.
    pub fn inverse(&self) -> Similarity<To, From> {
        let s = 1.0 / self.scale;
        Similarity::new_unchecked(s, self.offset.map(|o| -o * s))
    }

    /// `self` first, then `next`.
    pub fn then<Next: Frame>(&self, next: &Similarity<To, Next>) -> Similarity<From, Next> {
        Similarity::new_unchecked(
            next.scale * self.scale,
            std::array::from_fn(|i| next.scale * self.offset[i] + next.offset[i]),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn rlbench_bounds_map_to_unit_cube() {
        let t = Similarity::place_in_cube(&SceneBounds::RLBENCH);
        let lo = t.apply(Point::new([-0.3, -0.5, 0.6]));
        let hi = t.apply(Point::new([0.7, 0.5, 1.6]));
        let c = t.apply(Point::new([0.2, 0.0, 1.1]));
        for i in 0..3 {
            assert!((lo.xyz[i] + 1.0).abs() < 1e-12 && (hi.xyz[i] - 1.0).abs() < 1e-12);
            assert!(c.xyz[i].abs() < 1e-12);
        }
        assert_eq!(t.scale(), 2.0);
    }

    #[test]
    fn zoom_rejects_bad_factor() {
        let c = Point::new([0.0; 3]);
        assert!(Similarity::zoom(c, 0.0).is_err());
        assert!(Similarity::zoom(c, f64::NAN).is_err());
        assert!(Similarity::zoom(Point::new([f64::NAN, 0.0, 0.0]), 4.0).is_err());
    }

    proptest! {
        #[test]
        fn place_zoom_compose_and_invert(p in prop::array::uniform3(-1.0f64..2.0),
                                         loc in prop::array::uniform3(-1.0f64..1.0),
                                         factor in 0.5f64..8.0) {
            let cube = Similarity::place_in_cube(&SceneBounds::RLBENCH);
            let zoom = Similarity::zoom(Point::new(loc), factor).unwrap();
            let both = cube.then(&zoom);
            let world = Point::<World>::new(p);
            let step = zoom.apply(cube.apply(world));
            let once = both.apply(world);
            let back = both.inverse().apply(once);
            for (i, &orig) in p.iter().enumerate() {
                prop_assert!((step.xyz[i] - once.xyz[i]).abs() < 1e-9);
                prop_assert!((back.xyz[i] - orig).abs() < 1e-9);
            }
            let cloud = PointCloud::<World>::new(vec![p.map(|v| v as f32)], vec![[0.0; 3]]).unwrap();
            let round = both.inverse().apply_cloud(&both.apply_cloud(&cloud));
            for (a, b) in round.xyz()[0].iter().zip(&cloud.xyz()[0]) {
                prop_assert!((a - b).abs() < 1e-5);
            }
        }
    }
}
