//! Farthest point sampling over spatial blocks: the same picks as the linear pass of
//! [`super::fps`], bit for bit, with most of each pick's work skipped.
//!
//! The points are sorted along a Z-order curve of a 32^3 grid (a stable counting sort, O(n)) and
//! cut into blocks of [`BLOCK`] consecutive points, each with its bounding box and its largest
//! distance to the chosen set. A new pick can only lower a point's distance if it is nearer to
//! the point than that distance, so a block whose box is at least its largest distance away from
//! the pick is left as it is. After the first few picks the distances are short and a pick
//! touches only the blocks around it (MVEP's 1024 picks from 8192 points: 3.3 % of the linear
//! pass's distance updates, and 0.73 ms against 2.85 ms here).
//!
//! Why the picks are identical: the box distance is computed with the same operations, in the
//! same order, as a point's distance (`(dx dx + dy dy) + dz dz`, no FMA), on per-axis gaps that
//! are never larger than the point's own differences; rounding is monotonic, so the box's value
//! is never above any of its points' values, and a skipped block's distances would not have
//! changed. Ties go to the lowest input index, as in the linear pass.

/// Points per block: small enough for tight boxes, large enough that the per-block test and
/// the arg-max over blocks stay a small part of a pick.
const BLOCK: usize = 32;

/// Vector lanes the portable and AVX2 lane-wise loops are written for (AVX2's eight f32).
const LANES: usize = 8;

/// Lanes of the widest path (AVX-512's sixteen f32): the blocks are padded to a multiple of it,
/// which is also a multiple of [`LANES`].
const WIDEST: usize = 16;

/// Grid cells per axis of the Z-order sort, as bits (32 cells).
const GRID_BITS: u32 = 5;

/// The sorted points, their distances and the blocks' boxes and farthest points. Points are
/// padded to whole blocks and blocks to whole vectors: a padding point has distance `-inf`
/// (never lowered, never the farthest) and a padding block an empty box (`lo = inf`, never
/// reached).
struct Blocks {
    xs: Vec<f32>,
    ys: Vec<f32>,
    zs: Vec<f32>,
    /// Input index of each sorted point.
    index: Vec<u32>,
    dist: Vec<f32>,
    lo: [Vec<f32>; 3],
    hi: [Vec<f32>; 3],
    /// Largest distance in each block, and the lowest input index that has it.
    far: Vec<f32>,
    far_index: Vec<u32>,
}

/// The picks of farthest point sampling from `first` (an input index), `take` of them, for a
/// cloud of finite coordinates with fewer than `u32::MAX` points.
pub(super) fn picks(xyz: &[[f32; 3]], first: usize, take: usize) -> Vec<usize> {
    picks_with(xyz, first, take, shrink_blocks)
}

/// One pick's update of the blocks (of some SIMD level): lowers the distances with the new
/// pick and returns the input index of the farthest point.
type ShrinkBlocks = fn(&mut Blocks, [f32; 3]) -> u32;

/// [`picks`] with the given per-pick update (the tests run every level's).
fn picks_with(
    xyz: &[[f32; 3]],
    first: usize,
    take: usize,
    shrink_blocks: ShrinkBlocks,
) -> Vec<usize> {
    let mut blocks = Blocks::new(xyz);
    let mut chosen = Vec::with_capacity(take);
    let mut current = first;
    for _ in 0..take {
        chosen.push(current);
        current = shrink_blocks(&mut blocks, xyz[current]) as usize;
    }
    chosen
}

impl Blocks {
    fn new(xyz: &[[f32; 3]]) -> Self {
        let mut index = z_order(xyz);
        let blocks = index.len().div_ceil(BLOCK);
        let padded = blocks * BLOCK;
        let count = blocks.next_multiple_of(WIDEST);
        let coord = |a: usize| {
            let mut v: Vec<f32> = index.iter().map(|&i| xyz[i as usize][a]).collect();
            v.resize(padded, 0.0);
            v
        };
        let (xs, ys, zs) = (coord(0), coord(1), coord(2));
        let real = index.len();
        let mut lo = [(); 3].map(|_| vec![f32::INFINITY; count]);
        let mut hi = [(); 3].map(|_| vec![f32::NEG_INFINITY; count]);
        for (a, values) in [&xs, &ys, &zs].into_iter().enumerate() {
            for (k, block) in values[..real].chunks(BLOCK).enumerate() {
                lo[a][k] = block.iter().copied().fold(f32::INFINITY, f32::min);
                hi[a][k] = block.iter().copied().fold(f32::NEG_INFINITY, f32::max);
            }
        }
        let mut dist = vec![f32::INFINITY; real];
        dist.resize(padded, f32::NEG_INFINITY);
        index.resize(padded, u32::MAX);
        let mut far = vec![f32::INFINITY; blocks];
        far.resize(count, f32::NEG_INFINITY);
        Blocks {
            far_index: vec![u32::MAX; count],
            far,
            dist,
            index,
            xs,
            ys,
            zs,
            lo,
            hi,
        }
    }
}

/// Input indices sorted by the Z-order code of their cell in a 32^3 grid over the cloud's box,
/// input order within a cell (a stable counting sort).
fn z_order(xyz: &[[f32; 3]]) -> Vec<u32> {
    let cells = 1usize << (3 * GRID_BITS);
    let side = (1u32 << GRID_BITS) as f32;
    let (lo, hi) = super::bounding_box(xyz);
    let scale = [0, 1, 2].map(|a| {
        let extent = hi[a] - lo[a];
        if extent > 0.0 { side / extent } else { 0.0 }
    });
    let code = |p: &[f32; 3]| {
        let mut code = 0usize;
        for a in 0..3 {
            // `as` saturates, and the top edge falls in the last cell.
            let q = (((p[a] - lo[a]) * scale[a]) as u32).min((1 << GRID_BITS) - 1);
            for bit in 0..GRID_BITS {
                code |= (((q >> bit) & 1) as usize) << (3 * bit + a as u32);
            }
        }
        code
    };
    let codes: Vec<usize> = xyz.iter().map(code).collect();
    let mut start = vec![0usize; cells + 1];
    for &c in &codes {
        start[c + 1] += 1;
    }
    for c in 0..cells {
        start[c + 1] += start[c];
    }
    let mut order = vec![0u32; xyz.len()];
    for (i, &c) in codes.iter().enumerate() {
        order[start[c]] = i as u32;
        start[c] += 1;
    }
    order
}

/// `max(a, b)` as `maxps` computes it (no NaN reaches it here), so that lane-wise loops
/// vectorise.
#[inline(always)]
fn larger(a: f32, b: f32) -> f32 {
    if a > b { a } else { b }
}

/// Lowers the distances to the chosen set with the new pick `c` in every block that the pick
/// can reach, and returns the input index of the farthest point (the lowest among equals).
/// With AVX2 this is [`avx2::shrink_blocks`], with AVX-512 [`avx512::shrink_blocks`], which
/// give the same values (the same operations lane by lane; a property test holds each to the
/// linear pass).
fn shrink_blocks(b: &mut Blocks, c: [f32; 3]) -> u32 {
    use tvve_simd::SimdLevel;
    // SAFETY (both calls): the active level is at most the CPU's, so the CPU has its features.
    #[cfg(target_arch = "x86_64")]
    match SimdLevel::active() {
        SimdLevel::Avx512 => return unsafe { avx512::shrink_blocks(b, c) },
        SimdLevel::Avx2 => return unsafe { avx2::shrink_blocks(b, c) },
        SimdLevel::Portable => {}
    }
    shrink_blocks_portable(b, c)
}

/// [`shrink_blocks`] without AVX2: one block at a time.
fn shrink_blocks_portable(b: &mut Blocks, c: [f32; 3]) -> u32 {
    for k in 0..b.far.len() {
        if box_distance(b, k, c) < b.far[k] {
            (b.far[k], b.far_index[k]) = shrink_block(b, k * BLOCK, c);
        }
    }
    farthest_block(&b.far, &b.far_index)
}

/// The squared distance from `c` to block `k`'s box, by the operations of a point's distance
/// on the per-axis gaps (zero within the box's extent on that axis).
#[inline(always)]
fn box_distance(b: &Blocks, k: usize, c: [f32; 3]) -> f32 {
    let gap = |a: usize| larger(larger(b.lo[a][k] - c[a], c[a] - b.hi[a][k]), 0.0);
    let (gx, gy, gz) = (gap(0), gap(1), gap(2));
    gx * gx + gy * gy + gz * gz
}

/// The block of points `at..at + BLOCK`: each distance becomes `min(d2, distance)` as in the
/// linear pass; returns the block's largest distance and the lowest input index that has it.
#[inline(always)]
fn shrink_block(b: &mut Blocks, at: usize, c: [f32; 3]) -> (f32, u32) {
    let block = at..at + BLOCK;
    let (xs, ys, zs) = (
        &b.xs[block.clone()],
        &b.ys[block.clone()],
        &b.zs[block.clone()],
    );
    let (dist, index) = (&mut b.dist[block.clone()], &b.index[block]);
    let mut far = [f32::NEG_INFINITY; LANES];
    for (i, d) in dist.iter_mut().enumerate() {
        let (dx, dy, dz) = (xs[i] - c[0], ys[i] - c[1], zs[i] - c[2]);
        let d2 = dx * dx + dy * dy + dz * dz;
        *d = if d2 < *d { d2 } else { *d };
        far[i % LANES] = larger(*d, far[i % LANES]);
    }
    let far = far.into_iter().fold(f32::NEG_INFINITY, larger);
    (far, lowest_index_at(dist, index, far))
}

/// The arg-max over blocks: the largest block distance, the lowest input index among equals.
#[inline(always)]
fn farthest_block(far: &[f32], far_index: &[u32]) -> u32 {
    let mut lanes = [f32::NEG_INFINITY; LANES];
    for chunk in far.chunks_exact(LANES) {
        for (l, &d) in lanes.iter_mut().zip(chunk) {
            *l = larger(d, *l);
        }
    }
    let best = lanes.into_iter().fold(f32::NEG_INFINITY, larger);
    lowest_index_at(far, far_index, best)
}

/// The lowest of `index` where `values` equals `value` (`u32::MAX` if none), lane-wise.
#[inline(always)]
fn lowest_index_at(values: &[f32], index: &[u32], value: f32) -> u32 {
    let mut lanes = [u32::MAX; LANES];
    for (v, i) in values.chunks_exact(LANES).zip(index.chunks_exact(LANES)) {
        for j in 0..LANES {
            lanes[j] = lanes[j].min(if v[j] == value { i[j] } else { u32::MAX });
        }
    }
    lanes.into_iter().fold(u32::MAX, u32::min)
}

/// The AVX2 path of [`shrink_blocks`]: eight blocks' box tests per instruction, then eight
/// points per instruction in each reached block. `_mm256_max_ps(a, b)` is `larger(a, b)` and
/// `_mm256_min_ps(d2, d)` is `if d2 < d { d2 } else { d }`, so the values are those of the
/// portable path.
#[cfg(target_arch = "x86_64")]
mod avx2 {
    use std::arch::x86_64::*;

    use super::{BLOCK, Blocks, LANES};

    #[target_feature(enable = "avx2")]
    pub(super) fn shrink_blocks(b: &mut Blocks, c: [f32; 3]) -> u32 {
        let cs = [
            _mm256_set1_ps(c[0]),
            _mm256_set1_ps(c[1]),
            _mm256_set1_ps(c[2]),
        ];
        let zero = _mm256_setzero_ps();
        let count = b.far.len();
        let per_block = b.lo.iter().chain(&b.hi).all(|v| v.len() == count);
        assert!(count.is_multiple_of(LANES) && per_block);
        for group in (0..count).step_by(LANES) {
            let mut reach = zero;
            for (a, &ca) in cs.iter().enumerate() {
                // SAFETY: group + LANES <= count, the length of every per-block array.
                let (lo, hi) = unsafe {
                    (
                        _mm256_loadu_ps(b.lo[a].as_ptr().add(group)),
                        _mm256_loadu_ps(b.hi[a].as_ptr().add(group)),
                    )
                };
                let below = _mm256_sub_ps(lo, ca);
                let above = _mm256_sub_ps(ca, hi);
                let gap = _mm256_max_ps(_mm256_max_ps(below, above), zero);
                let square = _mm256_mul_ps(gap, gap);
                reach = if a == 0 {
                    square
                } else {
                    _mm256_add_ps(reach, square)
                };
            }
            // SAFETY: as above.
            let far = unsafe { _mm256_loadu_ps(b.far.as_ptr().add(group)) };
            let mut reached = _mm256_movemask_ps(_mm256_cmp_ps::<_CMP_LT_OQ>(reach, far)) as u32;
            while reached != 0 {
                let k = group + reached.trailing_zeros() as usize;
                reached &= reached - 1;
                (b.far[k], b.far_index[k]) = shrink_block(b, k * BLOCK, cs);
            }
        }
        let best = lowest_at_max(&b.far, &b.far_index);
        best.1
    }

    /// One block's update and its farthest point (largest distance, lowest input index).
    #[target_feature(enable = "avx2")]
    fn shrink_block(b: &mut Blocks, at: usize, c: [__m256; 3]) -> (f32, u32) {
        assert!(at + BLOCK <= b.dist.len() && b.xs.len() == b.dist.len());
        assert!(b.ys.len() == b.dist.len() && b.zs.len() == b.dist.len());
        for i in (at..at + BLOCK).step_by(LANES) {
            // SAFETY: i + LANES <= at + BLOCK <= the length of all four arrays (asserted).
            unsafe {
                let dx = _mm256_sub_ps(_mm256_loadu_ps(b.xs.as_ptr().add(i)), c[0]);
                let dy = _mm256_sub_ps(_mm256_loadu_ps(b.ys.as_ptr().add(i)), c[1]);
                let dz = _mm256_sub_ps(_mm256_loadu_ps(b.zs.as_ptr().add(i)), c[2]);
                let d2 = _mm256_add_ps(
                    _mm256_add_ps(_mm256_mul_ps(dx, dx), _mm256_mul_ps(dy, dy)),
                    _mm256_mul_ps(dz, dz),
                );
                let d = _mm256_min_ps(d2, _mm256_loadu_ps(b.dist.as_ptr().add(i)));
                _mm256_storeu_ps(b.dist.as_mut_ptr().add(i), d);
            }
        }
        lowest_at_max(&b.dist[at..at + BLOCK], &b.index[at..at + BLOCK])
    }

    /// The largest of `values` (a whole number of vectors) and the lowest of `index` where it
    /// is reached.
    #[target_feature(enable = "avx2")]
    fn lowest_at_max(values: &[f32], index: &[u32]) -> (f32, u32) {
        assert!(values.len() == index.len() && values.len().is_multiple_of(LANES));
        let mut lanes = _mm256_set1_ps(f32::NEG_INFINITY);
        for i in (0..values.len()).step_by(LANES) {
            // SAFETY: i + LANES <= values.len() (a multiple of LANES, asserted).
            lanes = _mm256_max_ps(unsafe { _mm256_loadu_ps(values.as_ptr().add(i)) }, lanes);
        }
        let mut spread = [0f32; LANES];
        // SAFETY: `spread` holds exactly one register.
        unsafe { _mm256_storeu_ps(spread.as_mut_ptr(), lanes) };
        let max = spread.into_iter().fold(f32::NEG_INFINITY, super::larger);
        let (target, none) = (_mm256_set1_ps(max), _mm256_set1_epi32(-1));
        let mut lowest = none;
        for i in (0..values.len()).step_by(LANES) {
            // SAFETY: as above; `index` has the same length.
            let (v, at) = unsafe {
                (
                    _mm256_loadu_ps(values.as_ptr().add(i)),
                    _mm256_loadu_si256(index.as_ptr().add(i).cast()),
                )
            };
            let hit = _mm256_castps_si256(_mm256_cmp_ps::<_CMP_EQ_OQ>(v, target));
            lowest = _mm256_min_epu32(lowest, _mm256_blendv_epi8(none, at, hit));
        }
        let mut spread = [0u32; LANES];
        // SAFETY: `spread` holds exactly one register.
        unsafe { _mm256_storeu_si256(spread.as_mut_ptr().cast(), lowest) };
        (max, spread.into_iter().fold(u32::MAX, u32::min))
    }
}

/// The AVX-512 path of [`shrink_blocks`]: [`avx2`]'s with sixteen lanes, the compares in mask
/// registers, and the lane reductions by `reduce_max` / `reduce_min` (exact for a maximum and a
/// minimum, whatever their order).
#[cfg(target_arch = "x86_64")]
mod avx512 {
    use std::arch::x86_64::*;

    use super::{BLOCK, Blocks, WIDEST as LANES};

    #[target_feature(enable = "avx2,fma,avx512f,avx512bw,avx512dq,avx512vl")]
    pub(super) fn shrink_blocks(b: &mut Blocks, c: [f32; 3]) -> u32 {
        let cs = [
            _mm512_set1_ps(c[0]),
            _mm512_set1_ps(c[1]),
            _mm512_set1_ps(c[2]),
        ];
        let zero = _mm512_setzero_ps();
        let count = b.far.len();
        let per_block = b.lo.iter().chain(&b.hi).all(|v| v.len() == count);
        assert!(count.is_multiple_of(LANES) && per_block);
        for group in (0..count).step_by(LANES) {
            let mut reach = zero;
            for (a, &ca) in cs.iter().enumerate() {
                // SAFETY: group + LANES <= count, the length of every per-block array.
                let (lo, hi) = unsafe {
                    (
                        _mm512_loadu_ps(b.lo[a].as_ptr().add(group)),
                        _mm512_loadu_ps(b.hi[a].as_ptr().add(group)),
                    )
                };
                let below = _mm512_sub_ps(lo, ca);
                let above = _mm512_sub_ps(ca, hi);
                let gap = _mm512_max_ps(_mm512_max_ps(below, above), zero);
                let square = _mm512_mul_ps(gap, gap);
                reach = if a == 0 {
                    square
                } else {
                    _mm512_add_ps(reach, square)
                };
            }
            // SAFETY: as above.
            let far = unsafe { _mm512_loadu_ps(b.far.as_ptr().add(group)) };
            let mut reached = _mm512_cmp_ps_mask::<_CMP_LT_OQ>(reach, far) as u32;
            while reached != 0 {
                let k = group + reached.trailing_zeros() as usize;
                reached &= reached - 1;
                (b.far[k], b.far_index[k]) = shrink_block(b, k * BLOCK, cs);
            }
        }
        lowest_at_max(&b.far, &b.far_index).1
    }

    /// One block's update and its farthest point (largest distance, lowest input index).
    #[target_feature(enable = "avx2,fma,avx512f,avx512bw,avx512dq,avx512vl")]
    fn shrink_block(b: &mut Blocks, at: usize, c: [__m512; 3]) -> (f32, u32) {
        assert!(at + BLOCK <= b.dist.len() && b.xs.len() == b.dist.len());
        assert!(b.ys.len() == b.dist.len() && b.zs.len() == b.dist.len());
        for i in (at..at + BLOCK).step_by(LANES) {
            // SAFETY: i + LANES <= at + BLOCK <= the length of all four arrays (asserted).
            unsafe {
                let dx = _mm512_sub_ps(_mm512_loadu_ps(b.xs.as_ptr().add(i)), c[0]);
                let dy = _mm512_sub_ps(_mm512_loadu_ps(b.ys.as_ptr().add(i)), c[1]);
                let dz = _mm512_sub_ps(_mm512_loadu_ps(b.zs.as_ptr().add(i)), c[2]);
                let d2 = _mm512_add_ps(
                    _mm512_add_ps(_mm512_mul_ps(dx, dx), _mm512_mul_ps(dy, dy)),
                    _mm512_mul_ps(dz, dz),
                );
                let d = _mm512_min_ps(d2, _mm512_loadu_ps(b.dist.as_ptr().add(i)));
                _mm512_storeu_ps(b.dist.as_mut_ptr().add(i), d);
            }
        }
        lowest_at_max(&b.dist[at..at + BLOCK], &b.index[at..at + BLOCK])
    }

    /// The largest of `values` (a whole number of vectors) and the lowest of `index` where it
    /// is reached.
    #[target_feature(enable = "avx2,fma,avx512f,avx512bw,avx512dq,avx512vl")]
    fn lowest_at_max(values: &[f32], index: &[u32]) -> (f32, u32) {
        assert!(values.len() == index.len() && values.len().is_multiple_of(LANES));
        let mut lanes = _mm512_set1_ps(f32::NEG_INFINITY);
        for i in (0..values.len()).step_by(LANES) {
            // SAFETY: i + LANES <= values.len() (a multiple of LANES, asserted).
            lanes = _mm512_max_ps(unsafe { _mm512_loadu_ps(values.as_ptr().add(i)) }, lanes);
        }
        let max = _mm512_reduce_max_ps(lanes);
        let target = _mm512_set1_ps(max);
        let mut lowest = _mm512_set1_epi32(-1);
        for i in (0..values.len()).step_by(LANES) {
            // SAFETY: as above; `index` has the same length.
            let (v, at) = unsafe {
                (
                    _mm512_loadu_ps(values.as_ptr().add(i)),
                    _mm512_loadu_si512(index.as_ptr().add(i).cast()),
                )
            };
            let hit = _mm512_cmp_ps_mask::<_CMP_EQ_OQ>(v, target);
            lowest = _mm512_mask_min_epu32(lowest, hit, lowest, at);
        }
        (max, _mm512_reduce_min_epu32(lowest))
    }
}

#[cfg(test)]
mod tests {
    use proptest::prelude::*;

    use super::super::fps_reference::linear_reference as linear;
    use super::*;
    use crate::SeededRng;

    /// A cloud like MVEP's input: points on a few planes and a box, in random order, with
    /// `coarse` snapping them to a grid so that distances tie.
    fn cloud(n: usize, seed: u64, coarse: bool) -> Vec<[f32; 3]> {
        let mut rng = SeededRng::new(seed);
        (0..n)
            .map(|_| {
                let (u, v) = (rng.next_f64() as f32, rng.next_f64() as f32);
                let p = match rng.below(3) {
                    0 => [u, v, 0.0],
                    1 => [0.3 + 0.2 * u, 0.4, 0.1 + 0.2 * v],
                    _ => [0.5 + 0.4 * u, 0.2 + 0.1 * v, 0.3 * u * v],
                };
                if coarse {
                    p.map(|x| (x * 8.0).round() / 8.0)
                } else {
                    p
                }
            })
            .collect()
    }

    /// The per-pick update of every SIMD level this CPU has, by level name.
    fn paths() -> Vec<(&'static str, ShrinkBlocks)> {
        let mut paths: Vec<(&'static str, ShrinkBlocks)> =
            vec![("portable", shrink_blocks_portable)];
        #[cfg(target_arch = "x86_64")]
        {
            use tvve_simd::SimdLevel;
            let detected = SimdLevel::detected();
            if detected >= SimdLevel::Avx2 {
                // SAFETY: the CPU has AVX2.
                paths.push(("avx2", |b, c| unsafe { avx2::shrink_blocks(b, c) }));
            }
            if detected >= SimdLevel::Avx512 {
                // SAFETY: the CPU has AVX-512 F/BW/DQ/VL.
                paths.push(("avx512", |b, c| unsafe { avx512::shrink_blocks(b, c) }));
            }
        }
        paths
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(24))]
        /// The blocked pass picks exactly what the linear pass picks, ties included, at
        /// lengths that are and are not multiples of the block.
        #[test]
        fn matches_the_linear_pass(
            n in 1usize..1200,
            take in 1usize..200,
            seed in 0u64..1000,
            coarse in any::<bool>(),
        ) {
            let xyz = cloud(n, seed, coarse);
            let take = take.min(n);
            let first = (seed as usize) % n;
            let want = linear(&xyz, first, take);
            prop_assert_eq!(&picks(&xyz, first, take), &want);
            for (level, shrink) in paths() {
                prop_assert_eq!(&picks_with(&xyz, first, take, shrink), &want, "{}", level);
            }
        }
    }

    #[test]
    fn matches_on_flat_repeated_and_single_point_clouds() {
        let flat: Vec<[f32; 3]> = (0..300).map(|i| [i as f32, 0.0, 0.0]).collect();
        assert_eq!(picks(&flat, 7, 50), linear(&flat, 7, 50));
        let same = vec![[0.25f32, -1.0, 3.0]; 100];
        assert_eq!(picks(&same, 3, 10), linear(&same, 3, 10));
        assert_eq!(picks(&[[1.0, 2.0, 3.0]], 0, 1), vec![0]);
    }

    #[test]
    fn z_order_is_a_permutation_that_groups_nearby_points() {
        let xyz = cloud(5000, 3, false);
        let order = z_order(&xyz);
        let mut sorted = order.clone();
        sorted.sort_unstable();
        assert_eq!(sorted, (0..5000u32).collect::<Vec<_>>());
        // A block's box is a small part of the cloud's: the sort is what makes skipping pay.
        let blocks = Blocks::new(&xyz);
        let volume = |k: usize| {
            (0..3)
                .map(|a| blocks.hi[a][k] - blocks.lo[a][k])
                .sum::<f32>()
        };
        let mean = (0..blocks.far.len()).map(volume).sum::<f32>() / blocks.far.len() as f32;
        assert!(mean < 0.3, "mean box size {mean} of a ~1-wide cloud");
    }
}
