//! The oracle of the farthest point sampling tests: the plain scalar loop that the vectorised
//! pass (`fps`) and the blocked grid pass (`fps_grid`) must both pick exactly as.

/// `take` picks from `first` by the plain scalar loop: every point's distance lowered by
/// every pick (also the blocked pass's oracle).
pub(super) fn linear_reference(xyz: &[[f32; 3]], first: usize, take: usize) -> Vec<usize> {
    let mut dist = vec![f32::INFINITY; xyz.len()];
    let mut chosen = Vec::with_capacity(take);
    let mut current = first;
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
            if *d > best.0 {
                best = (*d, i);
            }
        }
        current = best.1;
    }
    chosen
}
