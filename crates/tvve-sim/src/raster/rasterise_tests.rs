//! Tests of the rasteriser's private pieces (coverage, clipping).

use super::*;
use proptest::prelude::*;

/// How many times each pixel of a `size`^2 image is drawn by the given triangles (either
/// winding, fixed point).
fn coverage(tris: &[[[i64; 2]; 3]], size: usize) -> Vec<u32> {
    let mut count = vec![0u32; size * size];
    for &t in tris {
        let mut t = t;
        match orient(t[0], t[1], t[2]) {
            0 => continue,
            a if a < 0 => t.swap(1, 2),
            _ => {}
        }
        raster_triangle(t, size, size, |c, r, e| {
            assert!(e.iter().all(|&e| e >= 0));
            count[r * size + c] += 1;
        });
    }
    count
}

proptest! {
    /// A rectangle cut into a fan around an inner point (vertices on pixel centres, where
    /// edges hit sample points exactly) covers every pixel centre strictly inside it exactly
    /// once and nothing outside it: shared edges are neither skipped nor drawn twice.
    #[test]
    fn fans_cover_each_pixel_once(x0 in -3i64..10, y0 in -3i64..10, w in 1i64..14,
                                  h in 1i64..14, cx in 0.0f64..1.0, cy in 0.0f64..1.0,
                                  sub in prop::bool::ANY, flip in prop::bool::ANY) {
        let size = 16;
        let px = |i: i64| i * SUB + SUB / 2;
        let (x1, y1) = (x0 + w, y0 + h);
        let corners = [[px(x0), px(y0)], [px(x1), px(y0)], [px(x1), px(y1)], [px(x0), px(y1)]];
        let mut c = [px(x0) + (cx * (w * SUB) as f64) as i64,
                     px(y0) + (cy * (h * SUB) as f64) as i64];
        if !sub {
            // Snap the centre to a pixel centre too.
            c = [px((c[0] - SUB / 2).div_euclid(SUB)), px((c[1] - SUB / 2).div_euclid(SUB))];
        }
        let tris: Vec<_> = (0..4)
            .map(|k| {
                let (a, b) = (corners[k], corners[(k + 1) % 4]);
                if flip { [c, b, a] } else { [c, a, b] }
            })
            .collect();
        let count = coverage(&tris, size);
        for r in 0..size as i64 {
            for col in 0..size as i64 {
                let n = count[(r * size as i64 + col) as usize];
                let inside = col > x0 && col < x1 && r > y0 && r < y1;
                let outside = col < x0 || col > x1 || r < y0 || r > y1;
                prop_assert!(n <= 1, "pixel {col},{r} drawn {n} times");
                if inside {
                    prop_assert_eq!(n, 1, "pixel {},{} missed", col, r);
                }
                if outside {
                    prop_assert_eq!(n, 0);
                }
            }
        }
    }
}

#[test]
fn two_triangles_tile_the_image_without_gaps() {
    let s = 8 * SUB;
    let count = coverage(&[[[0, 0], [s, 0], [s, s]], [[0, 0], [s, s], [0, s]]], 8);
    assert!(count.iter().all(|&n| n == 1), "{count:?}");
}

#[test]
fn clipping_cuts_shared_edges_identically() {
    let pl = [0.0, 0.0, 1.0, -0.5];
    let v = |z: f32, x: f32| Vtx {
        p: [x, 0.3, z],
        n: [0.0, 0.0, -1.0],
    };
    let (a, b) = (v(0.1, -1.0), v(2.0, 0.7));
    let mut o1 = [Vtx::default(); MAX_POLY];
    let mut o2 = [Vtx::default(); MAX_POLY];
    let n1 = clip_polygon(&[a, b, v(3.0, 2.0)], &pl, &mut o1);
    let n2 = clip_polygon(&[b, a, v(3.0, -2.0)], &pl, &mut o2);
    assert_eq!((n1, n2), (4, 4));
    assert!(
        o1[..n1]
            .iter()
            .chain(&o2[..n2])
            .all(|v| v.p[2] >= 0.5 - 1e-6)
    );
    // Both keep b and share the cut of edge a-b bit for bit.
    let shared = o1[..n1]
        .iter()
        .filter(|v| o2[..n2].iter().any(|w| w.p == v.p))
        .count();
    assert_eq!(shared, 2);
}
