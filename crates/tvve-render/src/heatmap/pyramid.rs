//! A max-pyramid of one heatmap: level k holds the maximum of each 2^k x 2^k block, so an upper
//! bound of the map over any pixel rectangle costs at most four reads.

/// Max-mipmap levels of a row-major map; level 0 is the map itself.
pub(crate) struct MaxPyramid {
    levels: Vec<(usize, usize, Vec<f32>)>,
}

impl MaxPyramid {
    pub(crate) fn new(map: &[f32], width: usize, height: usize) -> Self {
        let mut levels = vec![(width, height, map.to_vec())];
        while let Some((w, h, prev)) = levels.last().filter(|(w, h, _)| *w > 1 || *h > 1) {
            let (nw, nh) = (w.div_ceil(2), h.div_ceil(2));
            let mut next = vec![f32::NEG_INFINITY; nw * nh];
            for r in 0..*h {
                for c in 0..*w {
                    let slot = &mut next[(r / 2) * nw + c / 2];
                    *slot = slot.max(prev[r * w + c]);
                }
            }
            levels.push((nw, nh, next));
        }
        MaxPyramid { levels }
    }

    /// The maximum of the whole map.
    pub(crate) fn global_max(&self) -> f32 {
        self.levels.last().map_or(0.0, |(_, _, v)| v[0])
    }

    /// An upper bound of the map over the inclusive pixel rectangle rows `r0..=r1`, columns
    /// `c0..=c1` (may reach outside the image, where the map counts as 0).
    pub(crate) fn upper_bound(&self, r0: i64, r1: i64, c0: i64, c1: i64) -> f32 {
        let (w, h, _) = &self.levels[0];
        let (w, h) = (*w as i64, *h as i64);
        if r1 < 0 || c1 < 0 || r0 >= h || c0 >= w {
            return 0.0;
        }
        let outside = r0 < 0 || c0 < 0 || r1 >= h || c1 >= w;
        let (r0, r1) = (r0.max(0) as usize, r1.min(h - 1) as usize);
        let (c0, c1) = (c0.max(0) as usize, c1.min(w - 1) as usize);
        let mut k = 0;
        while (r1 >> k) - (r0 >> k) > 1 || (c1 >> k) - (c0 >> k) > 1 {
            k += 1;
        }
        let (lw, _, level) = &self.levels[k];
        let mut m = if outside { 0.0 } else { f32::NEG_INFINITY };
        for r in [r0 >> k, r1 >> k] {
            for c in [c0 >> k, c1 >> k] {
                m = m.max(level[r * lw + c]);
            }
        }
        m
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use tvve_geom::SeededRng;

    #[test]
    fn bound_is_at_least_the_true_rectangle_max() {
        let (w, h) = (37, 23);
        let mut rng = SeededRng::new(4);
        let map: Vec<f32> = (0..w * h).map(|_| rng.next_f64() as f32).collect();
        let pyr = MaxPyramid::new(&map, w, h);
        for _ in 0..500 {
            let r0 = rng.below(h + 4) as i64 - 2;
            let c0 = rng.below(w + 4) as i64 - 2;
            let r1 = r0 + rng.below(10) as i64;
            let c1 = c0 + rng.below(10) as i64;
            let mut truth = f32::NEG_INFINITY;
            for r in r0..=r1 {
                for c in c0..=c1 {
                    let inside = r >= 0 && c >= 0 && r < h as i64 && c < w as i64;
                    truth = truth.max(if inside {
                        map[r as usize * w + c as usize]
                    } else {
                        0.0
                    });
                }
            }
            assert!(pyr.upper_bound(r0, r1, c0, c1) >= truth);
        }
        let max = map.iter().copied().fold(f32::NEG_INFINITY, f32::max);
        assert_eq!(pyr.global_max(), max);
    }
}
