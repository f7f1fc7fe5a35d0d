//! Farthest point sampling at the SIMD level of the test binary that includes this module
//! (`fps_at_portable_level`, `fps_at_avx2_level`, `fps_at_avx512_level`): the linear pass of
//! small clouds and the blocked pass of large ones, held to a brute-force oracle that recomputes
//! each point's distance to every earlier pick. A binary whose level the CPU lacks says so and
//! passes without running.

use tvve_geom::{SeededRng, farthest_point_sampling};
/// Fixes this process at the binary's level (`crate::level`) before the first dispatch;
/// `false` where the CPU lacks the level.
fn at_level() -> bool {
    tvve_simd::force_level_or_skip(crate::level())
}

/// FPS by definition: after the seeded first point, each pick is the point whose nearest
/// earlier pick is farthest (the lowest index among equals), then seeded repeats up to `n`.
fn brute_force(xyz: &[[f32; 3]], n: usize, seed: u64) -> Vec<usize> {
    let m = xyz.len();
    let mut rng = SeededRng::new(seed);
    let mut chosen = vec![rng.below(m)];
    let d2 = |p: [f32; 3], c: [f32; 3]| {
        let (dx, dy, dz) = (p[0] - c[0], p[1] - c[1], p[2] - c[2]);
        dx * dx + dy * dy + dz * dz
    };
    while chosen.len() < n.min(m) {
        let nearest = |p: [f32; 3]| {
            chosen
                .iter()
                .map(|&j| d2(p, xyz[j]))
                .fold(f32::INFINITY, f32::min)
        };
        let mut best = (f32::NEG_INFINITY, 0);
        for (i, &p) in xyz.iter().enumerate() {
            let d = nearest(p);
            if d > best.0 {
                best = (d, i);
            }
        }
        chosen.push(best.1);
    }
    while chosen.len() < n {
        chosen.push(rng.below(m));
    }
    chosen
}

/// `m` seeded points in a flat box; `coarse` puts them on a grid of repeated values (ties).
fn cloud(m: usize, seed: u64, coarse: bool) -> Vec<[f32; 3]> {
    let mut rng = SeededRng::new(seed);
    (0..m)
        .map(|_| {
            let p = [rng.next_f64(), rng.next_f64(), rng.next_f64() * 0.2];
            p.map(|v| {
                if coarse {
                    (v * 5.0).round() as f32 / 5.0
                } else {
                    v as f32
                }
            })
        })
        .collect()
}

/// Small clouds take the linear pass: the picks are the oracle's at every length modulo the
/// sixteen lanes, with ties, and with padding when there are fewer points than picks.
#[test]
fn linear_pass_matches_the_oracle() {
    if !at_level() {
        return;
    }
    for (m, n, coarse) in [
        (1, 3, false),
        (9, 9, true),
        (203, 64, false),
        (500, 90, true),
        (40, 55, false),
        (16 * 7 + 15, 40, true),
    ] {
        let pts = cloud(m, m as u64, coarse);
        assert_eq!(
            farthest_point_sampling(&pts, n, 7),
            brute_force(&pts, n, 7),
            "{m} points, {n} picks"
        );
    }
}

/// Clouds from 2048 points take the blocked pass; its picks are the oracle's too.
#[test]
fn blocked_pass_matches_the_oracle() {
    if !at_level() {
        return;
    }
    for (m, coarse) in [(2048 + 77, false), (3000, true), (4096 + 32 * 9, false)] {
        let pts = cloud(m, 3, coarse);
        assert_eq!(
            farthest_point_sampling(&pts, 200, 1),
            brute_force(&pts, 200, 1),
            "{m} points"
        );
    }
}
