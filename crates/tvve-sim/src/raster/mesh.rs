//! Triangle meshes in an object's local frame, the primitive shapes of the simulator (cuboid,
//! sphere, cylinder, capsule, plane), and [`DrawItem`], a mesh placed in the world. Every closed
//! primitive is watertight by position, winds its triangles counter-clockwise seen from outside,
//! and carries outward unit normals.

use std::f32::consts::PI;

use tvve_geom::Pose;

use super::Material;

/// An indexed triangle mesh in its object's local frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Mesh {
    /// Vertex positions, metres, local frame.
    pub positions: Vec<[f32; 3]>,
    /// One unit normal per vertex (same length as `positions`).
    pub normals: Vec<[f32; 3]>,
    /// Vertex indices, counter-clockwise seen from the side the normals point to.
    pub triangles: Vec<[u32; 3]>,
}

/// One mesh instance to draw.
#[derive(Debug, Clone, Copy)]
pub struct DrawItem<'a> {
    /// The geometry, in its local frame.
    pub mesh: &'a Mesh,
    /// Local-to-world transform.
    pub pose: Pose,
    /// The surface colour, evaluated at world points.
    pub material: &'a Material,
    /// Written to the mask where this item is visible; 0 is reserved for "nothing".
    pub object_id: u32,
}

/// One point of a surface-of-revolution profile: radius, height, and the normal's radial and
/// axial components. A zero radius is a pole (one vertex instead of a ring).
#[derive(Clone, Copy)]
struct ProfilePoint {
    r: f32,
    z: f32,
    nr: f32,
    nz: f32,
}

impl Mesh {
    /// The number of triangles.
    pub fn triangle_count(&self) -> usize {
        self.triangles.len()
    }

    /// An axis-aligned box centred on the origin with half extents `half`, flat-shaded:
    /// 24 vertices (4 per face), 12 triangles.
    pub fn cuboid(half: [f32; 3]) -> Self {
        // (normal axis, sign, tangent u, tangent v) with u x v = sign * e_axis.
        const FACES: [(usize, f32, usize, usize); 6] = [
            (0, 1.0, 1, 2),
            (0, -1.0, 2, 1),
            (1, 1.0, 2, 0),
            (1, -1.0, 0, 2),
            (2, 1.0, 0, 1),
            (2, -1.0, 1, 0),
        ];
        let mut mesh = Mesh::with_capacity(24, 12);
        for (axis, sign, u, v) in FACES {
            let base = mesh.positions.len() as u32;
            let mut normal = [0.0; 3];
            normal[axis] = sign;
            for (su, sv) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
                let mut p = [0.0; 3];
                p[axis] = sign * half[axis];
                p[u] = su * half[u];
                p[v] = sv * half[v];
                mesh.positions.push(p);
                mesh.normals.push(normal);
            }
            mesh.triangles.push([base, base + 1, base + 2]);
            mesh.triangles.push([base, base + 2, base + 3]);
        }
        mesh
    }

    /// A UV sphere centred on the origin, smooth-shaded; `rings` latitude bands (at least 2) and
    /// `segments` longitude divisions (at least 3).
    pub fn sphere(radius: f32, rings: u32, segments: u32) -> Self {
        let rings = rings.max(2);
        let profile: Vec<ProfilePoint> = (0..=rings)
            .map(|i| {
                let (s, c) = (PI * i as f32 / rings as f32).sin_cos();
                ProfilePoint::on_sphere(radius, s, c, 0.0)
            })
            .collect();
        Mesh::revolve(&profile, segments)
    }

    /// A closed cylinder along local z from `-half_height` to `half_height`, smooth sides and flat
    /// caps; `segments` divisions around the axis (at least 3).
    pub fn cylinder(radius: f32, half_height: f32, segments: u32) -> Self {
        let h = half_height;
        let p = |r, z, nr, nz| ProfilePoint { r, z, nr, nz };
        Mesh::revolve(
            &[
                p(0.0, h, 0.0, 1.0),
                p(radius, h, 0.0, 1.0),
                p(radius, h, 1.0, 0.0),
                p(radius, -h, 1.0, 0.0),
                p(radius, -h, 0.0, -1.0),
                p(0.0, -h, 0.0, -1.0),
            ],
            segments,
        )
    }

    /// A capsule along local z: a cylinder of `half_height` with hemispherical ends of `radius`
    /// (total length `2 * (half_height + radius)`); `rings` latitude bands per hemisphere (at
    /// least 1) and `segments` divisions around the axis (at least 3).
    pub fn capsule(radius: f32, half_height: f32, rings: u32, segments: u32) -> Self {
        let rings = rings.max(1);
        let mut profile = Vec::with_capacity(2 * rings as usize + 2);
        for i in 0..=rings {
            let (s, c) = (0.5 * PI * i as f32 / rings as f32).sin_cos();
            profile.push(ProfilePoint::on_sphere(radius, s, c, half_height));
        }
        for i in 0..=rings {
            let (s, c) = (0.5 * PI * (1.0 + i as f32 / rings as f32)).sin_cos();
            profile.push(ProfilePoint::on_sphere(radius, s, c, -half_height));
        }
        Mesh::revolve(&profile, segments)
    }

    /// A rectangle in the local z = 0 plane, `[-half_x, half_x] x [-half_y, half_y]`, normal +z
    /// (2 triangles, counter-clockwise seen from +z).
    pub fn plane(half_x: f32, half_y: f32) -> Self {
        Mesh {
            positions: vec![
                [-half_x, -half_y, 0.0],
                [half_x, -half_y, 0.0],
                [half_x, half_y, 0.0],
                [-half_x, half_y, 0.0],
            ],
            normals: vec![[0.0, 0.0, 1.0]; 4],
            triangles: vec![[0, 1, 2], [0, 2, 3]],
        }
    }

    fn with_capacity(vertices: usize, triangles: usize) -> Self {
        Mesh {
            positions: Vec::with_capacity(vertices),
            normals: Vec::with_capacity(vertices),
            triangles: Vec::with_capacity(triangles),
        }
    }

    /// Revolves a top-to-bottom profile about local z. Consecutive profile points at the same
    /// position (a crease: same point, new normal) start a new ring without a band between.
    fn revolve(profile: &[ProfilePoint], segments: u32) -> Self {
        let n = segments.max(3);
        let mut mesh =
            Mesh::with_capacity(profile.len() * n as usize, 2 * profile.len() * n as usize);
        let mut prev: Option<(u32, bool, ProfilePoint)> = None;
        for &pp in profile {
            let base = mesh.positions.len() as u32;
            let pole = pp.r == 0.0;
            let count = if pole { 1 } else { n };
            for j in 0..count {
                let (s, c) = (2.0 * PI * j as f32 / n as f32).sin_cos();
                mesh.positions.push([pp.r * c, pp.r * s, pp.z]);
                mesh.normals.push([pp.nr * c, pp.nr * s, pp.nz]);
            }
            if let Some((a, a_pole, ap)) = prev
                && (ap.r != pp.r || ap.z != pp.z)
            {
                for j in 0..n {
                    let k = (j + 1) % n;
                    match (a_pole, pole) {
                        (true, true) => {}
                        (true, false) => mesh.triangles.push([a, base + j, base + k]),
                        (false, true) => mesh.triangles.push([a + j, base, a + k]),
                        (false, false) => {
                            mesh.triangles.push([a + j, base + j, base + k]);
                            mesh.triangles.push([a + j, base + k, a + k]);
                        }
                    }
                }
            }
            prev = Some((base, pole, pp));
        }
        mesh
    }
}

impl ProfilePoint {
    /// The point at polar angle (sine `s`, cosine `c`) of a sphere of `radius` centred at `z0`.
    fn on_sphere(radius: f32, s: f32, c: f32, z0: f32) -> Self {
        // Snap the poles' radius to exactly zero so they become single vertices.
        let s = if s.abs() < 1e-6 { 0.0 } else { s };
        ProfilePoint {
            r: radius * s,
            z: z0 + radius * c,
            nr: s,
            nz: c,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashMap;

    fn sub(a: [f32; 3], b: [f32; 3]) -> [f32; 3] {
        [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
    }

    fn cross(a: [f32; 3], b: [f32; 3]) -> [f32; 3] {
        [
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ]
    }

    fn dot(a: [f32; 3], b: [f32; 3]) -> f32 {
        a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
    }

    /// Every triangle is non-degenerate, winds counter-clockwise seen from the side its vertex
    /// normals point to, normals are unit, and (for closed meshes) every directed edge, by
    /// position, is matched by the opposite one: the surface is watertight and consistently wound.
    fn check(mesh: &Mesh, closed: bool) {
        assert_eq!(mesh.positions.len(), mesh.normals.len());
        for n in &mesh.normals {
            assert!((dot(*n, *n) - 1.0).abs() < 1e-5, "{n:?}");
        }
        let key = |p: [f32; 3]| p.map(|v| (v * 1e4).round() as i64);
        let mut edges: HashMap<([i64; 3], [i64; 3]), i32> = HashMap::new();
        for t in &mesh.triangles {
            let [a, b, c] = t.map(|i| mesh.positions[i as usize]);
            let g = cross(sub(b, a), sub(c, a));
            assert!(dot(g, g) > 0.0, "degenerate triangle {t:?}");
            let nsum = t.iter().fold([0.0; 3], |s, &i| {
                let n = mesh.normals[i as usize];
                [s[0] + n[0], s[1] + n[1], s[2] + n[2]]
            });
            assert!(
                dot(g, nsum) > 0.0,
                "triangle {t:?} winds against its normals"
            );
            for (p, q) in [(a, b), (b, c), (c, a)] {
                *edges.entry((key(p), key(q))).or_default() += 1;
                *edges.entry((key(q), key(p))).or_default() -= 1;
            }
        }
        if closed {
            assert!(edges.values().all(|&v| v == 0), "not watertight");
        }
    }

    #[test]
    fn cuboid_is_flat_shaded_closed_and_outward() {
        let m = Mesh::cuboid([0.1, 0.2, 0.3]);
        assert_eq!((m.positions.len(), m.triangle_count()), (24, 12));
        check(&m, true);
        for (p, n) in m.positions.iter().zip(&m.normals) {
            // The normal's axis is the coordinate at the face.
            let axis = n.iter().position(|v| v.abs() == 1.0).unwrap();
            assert_eq!(p[axis], n[axis] * [0.1, 0.2, 0.3][axis]);
        }
    }

    #[test]
    fn round_primitives_are_closed_outward_and_on_their_surface() {
        let s = Mesh::sphere(0.5, 8, 12);
        assert_eq!(s.positions.len(), 2 + 7 * 12);
        assert_eq!(s.triangle_count(), 2 * 12 + 2 * 6 * 12);
        check(&s, true);
        for (p, n) in s.positions.iter().zip(&s.normals) {
            assert!((dot(*p, *p).sqrt() - 0.5).abs() < 1e-5);
            assert!(dot(*p, *n) > 0.0);
        }
        let c = Mesh::cylinder(0.2, 0.3, 16);
        check(&c, true);
        assert_eq!(c.triangle_count(), 16 * 4);
        for p in &c.positions {
            let r = (p[0] * p[0] + p[1] * p[1]).sqrt();
            assert!((r - 0.2).abs() < 1e-5 || r == 0.0);
            assert!((p[2].abs() - 0.3).abs() < 1e-6);
        }
        let k = Mesh::capsule(0.1, 0.2, 4, 10);
        check(&k, true);
        let top = k.positions.iter().map(|p| p[2]).fold(f32::MIN, f32::max);
        assert!((top - 0.3).abs() < 1e-6);
        // Degenerate arguments are clamped, not panics.
        check(&Mesh::sphere(1.0, 0, 0), true);
        check(&Mesh::capsule(1.0, 0.0, 0, 1), true);
    }

    #[test]
    fn plane_faces_up() {
        let p = Mesh::plane(1.0, 2.0);
        check(&p, false);
        assert_eq!(p.triangle_count(), 2);
        assert!(p.normals.iter().all(|n| *n == [0.0, 0.0, 1.0]));
    }
}
