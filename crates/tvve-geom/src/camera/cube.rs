//! RVT-2's fixed orthographic cube views (`_get_cube_cameras`, `three_views` = top, front, right):
//! each looks at the origin through a 2x2 window. At 224 px they give (anchors note §2a)
//! top `u = 112x + 112, v = -112y + 112, depth = 1 - z`; front `u = 112y + 112, v = -112z + 112,
//! depth = 1 - x`; right `u = -112x + 112, v = -112z + 112, depth = 0.5 - y`.

use nalgebra::Vector3;

use super::{Camera, Projection, look_at};
use crate::GeomError;

/// Default view size of RVT-2 and TVVE.
pub const DEFAULT_VIEW_SIZE: usize = 224;

/// One of the three fixed views. ARP/TAVP call the same eyes top, left, front.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum CubeView {
    /// Eye (0, 0, 1), up (0, 1, 0).
    Top,
    /// Eye (1, 0, 0), up (0, 0, 1).
    Front,
    /// Eye (0, 0.5, 0), up (0, 0, 1).
    Right,
}

impl CubeView {
    /// The three views in RVT-2 order.
    pub const ALL: [CubeView; 3] = [CubeView::Top, CubeView::Front, CubeView::Right];

    /// Eye position in the cube frame.
    pub fn eye(self) -> Vector3<f64> {
        match self {
            CubeView::Top => Vector3::new(0.0, 0.0, 1.0),
            CubeView::Front => Vector3::new(1.0, 0.0, 0.0),
            CubeView::Right => Vector3::new(0.0, 0.5, 0.0),
        }
    }

    /// Up hint.
    pub fn up(self) -> Vector3<f64> {
        match self {
            CubeView::Top => Vector3::new(0.0, 1.0, 0.0),
            CubeView::Front | CubeView::Right => Vector3::new(0.0, 0.0, 1.0),
        }
    }

    /// Lower-case name (file names, CLI).
    pub fn name(self) -> &'static str {
        match self {
            CubeView::Top => "top",
            CubeView::Front => "front",
            CubeView::Right => "right",
        }
    }

    /// The orthographic camera of this view at `size` x `size` pixels.
    pub fn camera(self, size: usize) -> Result<Camera, GeomError> {
        let pose = look_at(self.eye(), Vector3::zeros(), self.up())?;
        Camera::new(
            pose,
            Projection::Orthographic { half_width: 1.0 },
            size,
            size,
        )
    }
}

/// The three fixed cameras (top, front, right) at `size` pixels.
pub fn cube_cameras(size: usize) -> Result<Vec<Camera>, GeomError> {
    CubeView::ALL.iter().map(|v| v.camera(size)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// The anchors' closed forms at 224 px for every view.
    fn expected(view: CubeView, p: Vector3<f64>) -> (f64, f64, f64) {
        let (x, y, z) = (p.x, p.y, p.z);
        match view {
            CubeView::Top => (112.0 * x + 112.0, -112.0 * y + 112.0, 1.0 - z),
            CubeView::Front => (112.0 * y + 112.0, -112.0 * z + 112.0, 1.0 - x),
            CubeView::Right => (-112.0 * x + 112.0, -112.0 * z + 112.0, 0.5 - y),
        }
    }

    #[test]
    fn a_point_on_each_axis_lands_where_the_formula_says() {
        let cams = cube_cameras(224).unwrap();
        for axis in 0..3 {
            for s in [-0.75, 0.5] {
                let mut p = Vector3::zeros();
                p[axis] = s;
                for (view, cam) in CubeView::ALL.iter().zip(&cams) {
                    let (u, v, d) = expected(*view, p);
                    let ip = cam.project(p);
                    if d < 0.0 {
                        assert!(ip.is_none(), "{view:?} {p}: behind the eye");
                        continue;
                    }
                    let ip = ip.unwrap();
                    assert!(
                        (ip.u - u).abs() < 1e-9 && (ip.v - v).abs() < 1e-9,
                        "{view:?} {p}"
                    );
                    assert!((ip.depth - d).abs() < 1e-9);
                }
            }
        }
    }

    proptest! {
        #[test]
        fn closed_forms_hold_everywhere(p in prop::array::uniform3(-1.0f64..1.0)) {
            let p = Vector3::from(p);
            for view in CubeView::ALL {
                let ip = view.camera(224).unwrap().project(p);
                let (u, v, d) = expected(view, p);
                if d < 0.0 {
                    prop_assert!(ip.is_none());
                } else {
                    let ip = ip.unwrap();
                    prop_assert!((ip.u - u).abs() < 1e-9 && (ip.v - v).abs() < 1e-9 && (ip.depth - d).abs() < 1e-9);
                }
            }
        }
    }
}
