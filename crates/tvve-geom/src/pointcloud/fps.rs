//! Farthest point sampling (the 2048-point MVEP input; TAVP uses `torch_cluster.fps` with a random
//! start): greedily add the point farthest from those chosen so far. O(n * m) with one distance
//! array, no allocation per step.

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
    let mut chosen = Vec::with_capacity(n);
    let mut dist = vec![f32::INFINITY; m];
    let mut current = rng.below(m);
    for _ in 0..take {
        chosen.push(current);
        let c = xyz[current];
        let mut best = (f32::NEG_INFINITY, 0usize);
        for (i, (p, d)) in xyz.iter().zip(dist.iter_mut()).enumerate() {
            let (dx, dy, dz) = (p[0] - c[0], p[1] - c[1], p[2] - c[2]);
            let d2 = dx * dx + dy * dy + dz * dz;
            if d2 < *d {
                *d = d2;
            }
            // Strict `>` keeps the lowest index on ties: deterministic.
            if *d > best.0 {
                best = (*d, i);
            }
        }
        current = best.1;
    }
    while chosen.len() < n {
        chosen.push(rng.below(m));
    }
    chosen
}

#[cfg(test)]
mod tests {
    use super::*;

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
