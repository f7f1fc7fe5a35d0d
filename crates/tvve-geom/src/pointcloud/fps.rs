//! Farthest point sampling (the 2048-point MVEP input; TAVP uses `torch_cluster.fps` with a random
//! start): greedily add the point farthest from those chosen so far. O(n * m) with one distance
//! array, no allocation per step, and each step one vectorised pass (the update of the distances
//! and the search for the farthest point together).

use crate::SeededRng;

/// Indices of `n` points chosen by farthest point sampling, starting from a seeded random point.
///
/// A cloud with fewer than `n` points (but at least one) gives all of its points in FPS order,
/// then seeded random repeats to reach `n`, as TAVP's `PointSampler` pads. An empty cloud gives
/// an empty result.
pub fn farthest_point_sampling(xyz: &[[f32; 3]], n: usize, seed: u64) -> Vec<usize> {
    let m = xyz.len();
    if m == 0 || n == 0 {
        return Vec::new();
    }
    let mut rng = SeededRng::new(seed);
    let take = n.min(m);
    let first = rng.below(m);
    let mut chosen = if m >= BLOCKED_FROM && m < u32::MAX as usize && within_range(xyz) {
        let mut chosen = super::fps_grid::picks(xyz, first, take);
        chosen.reserve(n - take);
        chosen
    } else {
        linear_picks(xyz, first, take, n)
    };
    while chosen.len() < n {
        chosen.push(rng.below(m));
    }
    chosen
}

/// Clouds of at least this many points take the blocked pass of [`super::fps_grid`]; below,
/// its sort and box tests cost about what they save.
const BLOCKED_FROM: usize = 2048;

/// Whether every coordinate is finite and small enough that no squared distance overflows (the
/// blocked pass's box test relies on finite distances).
fn within_range(xyz: &[[f32; 3]]) -> bool {
    xyz.iter().flatten().all(|v| v.abs() < 1e18)
}

/// `take` picks from `first` by one pass over all points per pick.
fn linear_picks(xyz: &[[f32; 3]], first: usize, take: usize, n: usize) -> Vec<usize> {
    let m = xyz.len();
    let mut chosen = Vec::with_capacity(n);
    // Coordinates as three arrays, so that one distance update is eight points per instruction.
    let xs: Vec<f32> = xyz.iter().map(|p| p[0]).collect();
    let ys: Vec<f32> = xyz.iter().map(|p| p[1]).collect();
    let zs: Vec<f32> = xyz.iter().map(|p| p[2]).collect();
    let mut dist = vec![f32::INFINITY; m];
    let mut current = first;
    for _ in 0..take {
        chosen.push(current);
        current = shrink_and_find_farthest(&xs, &ys, &zs, xyz[current], &mut dist);
    }
    chosen
}

/// Lowers each point's squared distance to the chosen set with the new pick `c`, and returns the
/// index of the largest distance (the lowest index among equals, so picks are deterministic).
/// With AVX2 this is one pass of eight points per instruction, [`shrink_avx2`], with AVX-512
/// sixteen, [`shrink_avx512`]; every path gives the same picks (same arithmetic, no FMA; a
/// property test holds them to the scalar loop).
fn shrink_and_find_farthest(
    xs: &[f32],
    ys: &[f32],
    zs: &[f32],
    c: [f32; 3],
    dist: &mut [f32],
) -> usize {
    use tvve_simd::SimdLevel;
    // SAFETY (both calls): the active level is at most the CPU's, so the CPU has its features.
    #[cfg(target_arch = "x86_64")]
    match SimdLevel::active() {
        SimdLevel::Avx512 => return unsafe { shrink_avx512(xs, ys, zs, c, dist) },
        SimdLevel::Avx2 => return unsafe { shrink_avx2(xs, ys, zs, c, dist) },
        SimdLevel::Portable => {}
    }
    shrink_tail(xs, ys, zs, c, dist, 0, (f32::NEG_INFINITY, 0))
}

/// The scalar update of points `start..` on top of the farthest `(distance, index)` so far:
/// strict `>` keeps the lowest index among equals. Distances are never NaN (they start at
/// infinity and only take smaller values), so the maximum is well defined.
fn shrink_tail(
    xs: &[f32],
    ys: &[f32],
    zs: &[f32],
    c: [f32; 3],
    dist: &mut [f32],
    start: usize,
    mut far: (f32, usize),
) -> usize {
    for i in start..dist.len() {
        let (dx, dy, dz) = (xs[i] - c[0], ys[i] - c[1], zs[i] - c[2]);
        let d2 = dx * dx + dy * dy + dz * dz;
        let v = if d2 < dist[i] { d2 } else { dist[i] };
        dist[i] = v;
        if v > far.0 {
            far = (v, i);
        }
    }
    far.1
}

/// [`shrink_and_find_farthest`] on AVX2: each of the eight lanes keeps its own maximum and the
/// block where it was reached, merged at the end (lowest index among equals), then the last
/// `len % 8` points in scalar. `_mm256_min_ps(d2, d)` is exactly `if d2 < d { d2 } else { d }`.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn shrink_avx2(xs: &[f32], ys: &[f32], zs: &[f32], c: [f32; 3], dist: &mut [f32]) -> usize {
    use std::arch::x86_64::*;
    const LANES: usize = 8;
    let m = dist.len();
    assert!(xs.len() == m && ys.len() == m && zs.len() == m);
    let body = m / LANES * LANES;
    let (cx, cy, cz) = (
        _mm256_set1_ps(c[0]),
        _mm256_set1_ps(c[1]),
        _mm256_set1_ps(c[2]),
    );
    let mut best = _mm256_set1_ps(f32::NEG_INFINITY);
    let mut block_of_best = _mm256_setzero_si256();
    let mut block = _mm256_setzero_si256();
    let one = _mm256_set1_epi32(1);
    for i in (0..body).step_by(LANES) {
        // SAFETY: i + LANES <= body <= m, the length of all four slices (asserted above).
        let v = unsafe {
            let dx = _mm256_sub_ps(_mm256_loadu_ps(xs.as_ptr().add(i)), cx);
            let dy = _mm256_sub_ps(_mm256_loadu_ps(ys.as_ptr().add(i)), cy);
            let dz = _mm256_sub_ps(_mm256_loadu_ps(zs.as_ptr().add(i)), cz);
            let d2 = _mm256_add_ps(
                _mm256_add_ps(_mm256_mul_ps(dx, dx), _mm256_mul_ps(dy, dy)),
                _mm256_mul_ps(dz, dz),
            );
            let v = _mm256_min_ps(d2, _mm256_loadu_ps(dist.as_ptr().add(i)));
            _mm256_storeu_ps(dist.as_mut_ptr().add(i), v);
            v
        };
        let farther = _mm256_cmp_ps::<_CMP_GT_OQ>(v, best);
        best = _mm256_blendv_ps(best, v, farther);
        block_of_best = _mm256_castps_si256(_mm256_blendv_ps(
            _mm256_castsi256_ps(block_of_best),
            _mm256_castsi256_ps(block),
            farther,
        ));
        block = _mm256_add_epi32(block, one);
    }
    let mut lane_best = [0f32; LANES];
    let mut lane_block = [0u32; LANES];
    // SAFETY: both arrays hold exactly one 256-bit register.
    unsafe {
        _mm256_storeu_ps(lane_best.as_mut_ptr(), best);
        _mm256_storeu_si256(lane_block.as_mut_ptr().cast(), block_of_best);
    }
    let mut far = (f32::NEG_INFINITY, 0usize);
    for j in 0..LANES {
        let i = lane_block[j] as usize * LANES + j;
        if lane_best[j] > far.0 || (lane_best[j] == far.0 && i < far.1) {
            far = (lane_best[j], i);
        }
    }
    shrink_tail(xs, ys, zs, c, dist, body, far)
}

/// [`shrink_and_find_farthest`] on AVX-512: [`shrink_avx2`]'s pass with sixteen lanes, the
/// compares in mask registers. `_mm512_min_ps` is `minps` lane by lane, as in AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma,avx512f,avx512bw,avx512dq,avx512vl")]
fn shrink_avx512(xs: &[f32], ys: &[f32], zs: &[f32], c: [f32; 3], dist: &mut [f32]) -> usize {
    use std::arch::x86_64::*;
    const LANES: usize = 16;
    let m = dist.len();
    assert!(xs.len() == m && ys.len() == m && zs.len() == m);
    let body = m / LANES * LANES;
    let (cx, cy, cz) = (
        _mm512_set1_ps(c[0]),
        _mm512_set1_ps(c[1]),
        _mm512_set1_ps(c[2]),
    );
    let mut best = _mm512_set1_ps(f32::NEG_INFINITY);
    let mut block_of_best = _mm512_setzero_si512();
    let mut block = _mm512_setzero_si512();
    let one = _mm512_set1_epi32(1);
    for i in (0..body).step_by(LANES) {
        // SAFETY: i + LANES <= body <= m, the length of all four slices (asserted above).
        let v = unsafe {
            let dx = _mm512_sub_ps(_mm512_loadu_ps(xs.as_ptr().add(i)), cx);
            let dy = _mm512_sub_ps(_mm512_loadu_ps(ys.as_ptr().add(i)), cy);
            let dz = _mm512_sub_ps(_mm512_loadu_ps(zs.as_ptr().add(i)), cz);
            let d2 = _mm512_add_ps(
                _mm512_add_ps(_mm512_mul_ps(dx, dx), _mm512_mul_ps(dy, dy)),
                _mm512_mul_ps(dz, dz),
            );
            let v = _mm512_min_ps(d2, _mm512_loadu_ps(dist.as_ptr().add(i)));
            _mm512_storeu_ps(dist.as_mut_ptr().add(i), v);
            v
        };
        let farther = _mm512_cmp_ps_mask::<_CMP_GT_OQ>(v, best);
        best = _mm512_mask_blend_ps(farther, best, v);
        block_of_best = _mm512_mask_blend_epi32(farther, block_of_best, block);
        block = _mm512_add_epi32(block, one);
    }
    let mut lane_best = [0f32; LANES];
    let mut lane_block = [0u32; LANES];
    // SAFETY: both arrays hold exactly one 512-bit register.
    unsafe {
        _mm512_storeu_ps(lane_best.as_mut_ptr(), best);
        _mm512_storeu_si512(lane_block.as_mut_ptr().cast(), block_of_best);
    }
    let mut far = (f32::NEG_INFINITY, 0usize);
    for j in 0..LANES {
        let i = lane_block[j] as usize * LANES + j;
        if lane_best[j] > far.0 || (lane_best[j] == far.0 && i < far.1) {
            far = (lane_best[j], i);
        }
    }
    shrink_tail(xs, ys, zs, c, dist, body, far)
}

#[cfg(test)]
mod tests {
    use proptest::prelude::*;

    use super::super::fps_reference::linear_reference;
    use super::*;

    /// The plain scalar loop (the implementation before the vectorised pass), with its seeded
    /// start and padding.
    fn scalar_reference(xyz: &[[f32; 3]], n: usize, seed: u64) -> Vec<usize> {
        let m = xyz.len();
        if m == 0 || n == 0 {
            return Vec::new();
        }
        let mut rng = SeededRng::new(seed);
        let mut chosen = linear_reference(xyz, rng.below(m), n.min(m));
        while chosen.len() < n {
            chosen.push(rng.below(m));
        }
        chosen
    }

    proptest! {
        /// The vectorised pass picks exactly what the scalar loop picks, ties included (points
        /// on a coarse grid repeat), at every length modulo the lane count.
        #[test]
        fn matches_the_scalar_loop(
            grid in proptest::collection::vec((0u8..6, 0u8..6, 0u8..6), 1..200),
            n in 1usize..64,
            seed in 0u64..1000,
        ) {
            let pts: Vec<[f32; 3]> = grid
                .iter()
                .map(|&(x, y, z)| [x as f32 * 0.1, y as f32 * 0.1, z as f32 * 0.1])
                .collect();
            prop_assert_eq!(
                farthest_point_sampling(&pts, n, seed),
                scalar_reference(&pts, n, seed)
            );
        }
    }

    #[test]
    fn each_pick_is_the_farthest_from_earlier_picks() {
        // Brute-force oracle: every pick maximises the distance to the nearest earlier pick.
        let mut rng = SeededRng::new(11);
        let pts: Vec<[f32; 3]> = (0..300)
            .map(|_| {
                [
                    rng.next_f64() as f32,
                    rng.next_f64() as f32,
                    rng.next_f64() as f32,
                ]
            })
            .collect();
        let d2 = |a: [f32; 3], b: [f32; 3]| (0..3).map(|i| (a[i] - b[i]).powi(2)).sum::<f32>();
        let idx = farthest_point_sampling(&pts, 40, 2);
        for k in 1..idx.len() {
            let nearest = |p: [f32; 3]| {
                idx[..k]
                    .iter()
                    .map(|&j| d2(p, pts[j]))
                    .fold(f32::INFINITY, f32::min)
            };
            let best = pts.iter().map(|&p| nearest(p)).fold(0.0, f32::max);
            assert_eq!(nearest(pts[idx[k]]), best, "pick {k}");
        }
        // A square's corners before its centre, from a corner start.
        let sq = [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [1.0, 1.0, 0.0],
            [0.5, 0.5, 0.0],
        ];
        for seed in 0..20 {
            let idx = farthest_point_sampling(&sq, 5, seed);
            if idx[0] != 4 {
                assert_eq!(idx[4], 4, "seed {seed}: {idx:?}");
            }
        }
    }

    /// Clouds from `BLOCKED_FROM` points up take the blocked pass; the picks, the padding and
    /// the seed's use are those of the scalar loop.
    #[test]
    fn large_clouds_match_the_scalar_loop() {
        let mut rng = SeededRng::new(5);
        let mut pts: Vec<[f32; 3]> = (0..BLOCKED_FROM + 77)
            .map(|_| [rng.next_f64(), rng.next_f64(), rng.next_f64() * 0.1].map(|v| v as f32))
            .collect();
        for seed in 0..3 {
            let want = scalar_reference(&pts, 300, seed);
            assert_eq!(
                farthest_point_sampling(&pts, 300, seed),
                want,
                "seed {seed}"
            );
        }
        // Fewer points than picks: every point in FPS order, then seeded repeats.
        pts.truncate(BLOCKED_FROM);
        let n = BLOCKED_FROM + 10;
        assert_eq!(
            farthest_point_sampling(&pts, n, 9),
            scalar_reference(&pts, n, 9)
        );
    }

    #[test]
    fn seeded_and_pads_small_clouds() {
        let pts: Vec<[f32; 3]> = (0..50).map(|i| [i as f32, (i * i) as f32, 0.0]).collect();
        assert_eq!(
            farthest_point_sampling(&pts, 10, 3),
            farthest_point_sampling(&pts, 10, 3)
        );
        let small = &pts[..3];
        let idx = farthest_point_sampling(small, 8, 1);
        assert_eq!(idx.len(), 8);
        let mut firsts = idx[..3].to_vec();
        firsts.sort();
        assert_eq!(firsts, vec![0, 1, 2]);
        assert!(idx.iter().all(|&i| i < 3));
        assert!(farthest_point_sampling(&[], 4, 0).is_empty());
    }
}
