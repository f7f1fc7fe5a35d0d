//! A camera: a camera-to-world pose in OpenCV axes (x right, y down, z forward), a projection and
//! an image size. Continuous pixel coordinates put pixel `i`'s centre at `i + 0.5`, so the pixel
//! a point falls into is `floor(u)`; the renderer, the GT heatmaps and the 3D search all share this.

use nalgebra::Vector3;

use crate::pointcloud::{Frame, Point, Similarity};
use crate::{GeomError, Pose};

/// How camera coordinates map to pixels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Projection {
    /// Parallel projection of the window `[-half_width, half_width]^2` (camera x, y) onto the
    /// image; RVT-2's cube views and the official TAVP look-at views use a 2x2 window
    /// (`half_width = 1`).
    Orthographic {
        /// Half the window side in frame units.
        half_width: f64,
    },
    /// Symmetric perspective projection with square pixels.
    Perspective {
        /// Vertical field of view in degrees (0, 180).
        fov_y_deg: f64,
    },
    /// General pinhole intrinsics in pixels (real RGB-D cameras), pixel centres at `i + 0.5`.
    Pinhole {
        /// Focal length along u (columns), pixels, > 0.
        fx: f64,
        /// Focal length along v (rows), pixels, > 0.
        fy: f64,
        /// Principal point u.
        cx: f64,
        /// Principal point v.
        cy: f64,
    },
}

/// Where a point lands in an image: continuous pixel coordinates and its depth along the view.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImagePoint {
    /// Column coordinate; pixel column `floor(u)`.
    pub u: f64,
    /// Row coordinate; pixel row `floor(v)` (row 0 is the top).
    pub v: f64,
    /// Camera z (distance along the optical axis), frame units.
    pub depth: f64,
}

/// A calibrated camera.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    camera_to_world: Pose,
    projection: Projection,
    width: usize,
    height: usize,
}

impl Camera {
    /// A camera; every parameter is checked (finite, positive sizes and focal lengths).
    pub fn new(
        camera_to_world: Pose,
        projection: Projection,
        width: usize,
        height: usize,
    ) -> Result<Self, GeomError> {
        if width == 0 || height == 0 {
            return Err(GeomError::ZeroSize {
                what: "camera image".into(),
                width,
                height,
            });
        }
        for v in camera_to_world.translation.iter() {
            GeomError::check_finite("camera position", *v)?;
        }
        match projection {
            Projection::Orthographic { half_width } => {
                GeomError::check_positive("orthographic half_width", half_width)?;
            }
            Projection::Perspective { fov_y_deg } => {
                GeomError::check_positive("perspective fov_y_deg", fov_y_deg)?;
                if fov_y_deg >= 180.0 {
                    return Err(GeomError::NonFinite {
                        what: "perspective fov_y_deg (must be < 180)".into(),
                        value: fov_y_deg,
                    });
                }
            }
            Projection::Pinhole { fx, fy, cx, cy } => {
                GeomError::check_positive("intrinsics fx", fx)?;
                GeomError::check_positive("intrinsics fy", fy)?;
                GeomError::check_finite("intrinsics cx", cx)?;
                GeomError::check_finite("intrinsics cy", cy)?;
            }
        }
        Ok(Camera {
            camera_to_world,
            projection,
            width,
            height,
        })
    }

    /// The camera-to-world pose (OpenCV axes).
    pub fn camera_to_world(&self) -> &Pose {
        &self.camera_to_world
    }

    /// The projection.
    pub fn projection(&self) -> Projection {
        self.projection
    }

    /// Image width in pixels.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Image height in pixels.
    pub fn height(&self) -> usize {
        self.height
    }

    /// The same camera in the frame `map` leads to: the eye moved by `map`, an orthographic
    /// window scaled by its factor, angles kept, so it sees the mapped scene on the same pixels.
    /// This turns the cube-frame virtual cameras into world-frame ones for a viewer.
    pub fn through<From: Frame, To: Frame>(&self, map: &Similarity<From, To>) -> Camera {
        let eye = map.apply(Point::new(self.camera_to_world.translation.into()));
        let projection = match self.projection {
            Projection::Orthographic { half_width } => Projection::Orthographic {
                half_width: half_width * map.scale(),
            },
            other => other,
        };
        Camera {
            camera_to_world: Pose {
                rotation: self.camera_to_world.rotation,
                translation: eye.xyz.into(),
            },
            projection,
            ..*self
        }
    }

    /// The camera position in the frame it is posed in.
    pub fn eye(&self) -> Vector3<f64> {
        self.camera_to_world.translation
    }

    /// The pixel-space affine coefficients `(ax, bx, ay, by)` with `u = ax * s + bx` and
    /// `v = ay * t + by`, where `(s, t)` is `(x, y)` for orthographic and `(x/z, y/z)` otherwise.
    pub fn pixel_affine(&self) -> (f64, f64, f64, f64) {
        let (w, h) = (self.width as f64, self.height as f64);
        match self.projection {
            Projection::Orthographic { half_width } => {
                (w / 2.0 / half_width, w / 2.0, h / 2.0 / half_width, h / 2.0)
            }
            Projection::Perspective { fov_y_deg } => {
                let f = h / 2.0 / (fov_y_deg.to_radians() / 2.0).tan();
                (f, w / 2.0, f, h / 2.0)
            }
            Projection::Pinhole { fx, fy, cx, cy } => (fx, cx, fy, cy),
        }
    }

    /// Whether the projection divides by depth.
    pub fn is_perspective(&self) -> bool {
        !matches!(self.projection, Projection::Orthographic { .. })
    }

    /// The point in camera coordinates.
    pub fn to_camera(&self, p: Vector3<f64>) -> Vector3<f64> {
        self.camera_to_world.inverse().transform_point(p)
    }

    /// Projects a point; `None` if it is behind the camera (depth < 0, or <= 0 for perspective).
    /// Points in front but outside the image still get coordinates (see [`Self::pixel_of`]).
    pub fn project(&self, p: Vector3<f64>) -> Option<ImagePoint> {
        let c = self.to_camera(p);
        let (ax, bx, ay, by) = self.pixel_affine();
        if self.is_perspective() {
            if c.z <= 0.0 {
                return None;
            }
            Some(ImagePoint {
                u: ax * c.x / c.z + bx,
                v: ay * c.y / c.z + by,
                depth: c.z,
            })
        } else {
            if c.z < 0.0 {
                return None;
            }
            Some(ImagePoint {
                u: ax * c.x + bx,
                v: ay * c.y + by,
                depth: c.z,
            })
        }
    }

    /// The `(row, col)` pixel a point renders into, if it is in front and inside the image.
    pub fn pixel_of(&self, p: Vector3<f64>) -> Option<(usize, usize)> {
        let ip = self.project(p)?;
        let (col, row) = (ip.u.floor(), ip.v.floor());
        if col >= 0.0 && row >= 0.0 && col < self.width as f64 && row < self.height as f64 {
            Some((row as usize, col as usize))
        } else {
            None
        }
    }

    /// The point at continuous pixel `(u, v)` and `depth` (inverse of [`Self::project`]).
    pub fn unproject(&self, u: f64, v: f64, depth: f64) -> Vector3<f64> {
        let (ax, bx, ay, by) = self.pixel_affine();
        let (s, t) = ((u - bx) / ax, (v - by) / ay);
        let c = if self.is_perspective() {
            Vector3::new(s * depth, t * depth, depth)
        } else {
            Vector3::new(s, t, depth)
        };
        self.camera_to_world.transform_point(c)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rejects_bad_parameters_naming_them() {
        let ortho = Projection::Orthographic { half_width: 1.0 };
        assert!(matches!(
            Camera::new(Pose::IDENTITY, ortho, 0, 10),
            Err(GeomError::ZeroSize { .. })
        ));
        let bad = Projection::Pinhole {
            fx: f64::NAN,
            fy: 1.0,
            cx: 0.0,
            cy: 0.0,
        };
        let err = Camera::new(Pose::IDENTITY, bad, 4, 4).unwrap_err();
        assert!(err.to_string().contains("fx"), "{err}");
        let err = Camera::new(
            Pose::IDENTITY,
            Projection::Perspective { fov_y_deg: 0.0 },
            4,
            4,
        )
        .unwrap_err();
        assert!(err.to_string().contains("fov"), "{err}");
    }

    #[test]
    fn perspective_project_unproject_round_trip() {
        let cam = Camera::new(
            Pose::from_position_xyzw([0.1, -0.2, 0.3], [0.1, 0.2, 0.3, 0.9]).unwrap(),
            Projection::Perspective { fov_y_deg: 60.0 },
            64,
            48,
        )
        .unwrap();
        let p = cam.unproject(10.25, 30.5, 2.0);
        let ip = cam.project(p).unwrap();
        assert!((ip.u - 10.25).abs() < 1e-9 && (ip.v - 30.5).abs() < 1e-9);
        assert!((ip.depth - 2.0).abs() < 1e-9);
        // Behind the camera: no projection.
        let behind = cam.unproject(10.0, 10.0, -1.0);
        assert!(cam.project(behind).is_none());
    }

    proptest::proptest! {
        /// A camera through a similarity puts the mapped point on the same pixel, at the depth
        /// scaled by the factor (orthographic and perspective alike).
        #[test]
        fn through_a_similarity_keeps_pixels(
            x in -0.5f64..0.5, y in -0.5f64..0.5, z in -0.5f64..0.5,
            factor in 0.1f64..8.0, cx in -1.0f64..1.0, cy in -1.0f64..1.0, cz in -1.0f64..1.0,
            ortho in proptest::bool::ANY,
        ) {
            use crate::pointcloud::Cube;
            let pose = crate::camera::look_at(
                Vector3::new(0.3, -2.0, 0.4), Vector3::zeros(), Vector3::new(0.0, 0.0, 1.0),
            ).unwrap();
            let projection = if ortho {
                Projection::Orthographic { half_width: 1.0 }
            } else {
                Projection::Perspective { fov_y_deg: 40.0 }
            };
            let cam = Camera::new(pose, projection, 64, 64).unwrap();
            let map = Similarity::zoom(Point::<Cube>::new([cx, cy, cz]), factor).unwrap();
            let p = Point::<Cube>::new([x, y, z]);
            let a = cam.project(Vector3::from(p.xyz)).unwrap();
            let b = cam.through(&map).project(Vector3::from(map.apply(p).xyz)).unwrap();
            proptest::prop_assert!((a.u - b.u).abs() < 1e-9 && (a.v - b.v).abs() < 1e-9);
            proptest::prop_assert!((a.depth * factor - b.depth).abs() < 1e-9);
        }
    }
}
