//! Teacher forcing with rotation-bin noise: the rotation bins fed to the autoregressive head in
//! training are the true bins shifted by a few bins (ARP / RVT-2), so greedy decoding meets
//! inputs it saw in training. The loss still targets the true bins.

use tvve_geom::SeededRng;

/// ARP's offsets of a teacher-forced rotation bin, made symmetric (its table lists
/// `[-2, -1, 0, -1, -2]`, no positive entries): weights 1, 2, 4, 2, 1 for n = 2, in general a
/// triangle over `-n..=n`.
fn teacher_bin_offset(n: usize, rng: &mut SeededRng) -> i64 {
    let n = n as i64;
    let weights: Vec<i64> = (-n..=n).map(|o| 1 << (n - o.abs())).collect();
    let total: i64 = weights.iter().sum();
    let mut pick = rng.below(total as usize) as i64;
    for (o, w) in (-n..=n).zip(&weights) {
        if pick < *w {
            return o;
        }
        pick -= w;
    }
    0
}

/// The rotation bins fed to the autoregressive head in teacher forcing: the true bins, each
/// shifted by a seeded offset of at most `noise` bins (wrapping, as rotation bins are cyclic).
/// The loss still targets the true bins.
pub(crate) fn teacher_bins(truth: [usize; 3], bins: usize, noise: usize, seed: u64) -> [usize; 3] {
    if noise == 0 {
        return truth;
    }
    let mut rng = SeededRng::new(seed);
    truth.map(|v| (v as i64 + teacher_bin_offset(noise, &mut rng)).rem_euclid(bins as i64) as usize)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn teacher_bins_shift_by_at_most_the_noise_and_wrap() {
        assert_eq!(teacher_bins([0, 5, 71], 72, 0, 3), [0, 5, 71]);
        let mut counts = [0usize; 5];
        for seed in 0..4000 {
            let fed = teacher_bins([0, 36, 71], 72, 2, seed);
            for (f, t) in fed.iter().zip([0i64, 36, 71]) {
                let d = (*f as i64 - t + 36).rem_euclid(72) - 36;
                assert!(d.abs() <= 2, "{fed:?}");
                counts[(d + 2) as usize] += 1;
            }
        }
        // Weights 1 2 4 2 1 of 10: the true bin is fed 40 % of the time, every offset appears.
        let n: usize = counts.iter().sum();
        let share = |i: usize| counts[i] as f64 / n as f64;
        assert!((share(2) - 0.4).abs() < 0.03, "{counts:?}");
        assert!(
            (share(0) - 0.1).abs() < 0.02 && (share(4) - 0.1).abs() < 0.02,
            "{counts:?}"
        );
        assert_eq!(
            teacher_bins([3, 4, 5], 72, 2, 9),
            teacher_bins([3, 4, 5], 72, 2, 9)
        );
    }
}
