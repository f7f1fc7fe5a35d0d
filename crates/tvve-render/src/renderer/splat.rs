//! The splat pass of RVT-2: a pixel shows the nearest point among those whose splat covers it
//! (no blending). Computed one row at a time into a small buffer, so the feature pass can consume
//! it without a second full-size key image; RVT-2's radius gets a fused plus-shaped fast path.

use super::EMPTY;
use crate::RenderOptions;

/// Which neighbours a point covers.
#[derive(Debug, Clone, PartialEq)]
pub(super) enum Splat {
    /// The pixel itself and its 4-neighbours (RVT-2's 1.344 px at 224 px).
    Plus,
    /// Any other set of `(dy, dx)` offsets, the pixel itself included.
    Offsets(Vec<(isize, isize)>),
}

impl Splat {
    pub(super) fn new(options: &RenderOptions) -> Self {
        let offsets = options.splat_offsets();
        if offsets.len() == 5 && offsets.iter().all(|&(dy, dx)| dy.abs() + dx.abs() <= 1) {
            Splat::Plus
        } else {
            Splat::Offsets(offsets)
        }
    }

    /// The splatted keys of row `r` of a `width x height` z-buffer, into `row`.
    #[inline(always)]
    pub(super) fn row(&self, zbuf: &[u64], width: usize, height: usize, r: usize, row: &mut [u64]) {
        let centre = &zbuf[r * width..(r + 1) * width];
        match self {
            Splat::Plus => plus_row(zbuf, width, height, r, row),
            Splat::Offsets(offsets) => {
                row.copy_from_slice(centre);
                for &(dy, dx) in offsets {
                    let src_row = r as isize + dy;
                    if src_row < 0 || src_row >= height as isize || (dy == 0 && dx == 0) {
                        continue;
                    }
                    let src = &zbuf[src_row as usize * width..(src_row as usize + 1) * width];
                    let c0 = 0.max(-dx) as usize;
                    let c1 = (width as isize - 0.max(dx)).max(0) as usize;
                    for c in c0..c1 {
                        row[c] = row[c].min(src[(c as isize + dx) as usize]);
                    }
                }
            }
        }
    }
}

/// Min over centre, left, right, above and below; neighbours off the image count as empty.
#[inline(always)]
fn plus_row(zbuf: &[u64], width: usize, height: usize, r: usize, row: &mut [u64]) {
    let centre = &zbuf[r * width..(r + 1) * width];
    let above = (r > 0).then(|| &zbuf[(r - 1) * width..r * width]);
    let below = (r + 1 < height).then(|| &zbuf[(r + 1) * width..(r + 2) * width]);
    row.copy_from_slice(centre);
    if width > 1 {
        for c in 1..width {
            row[c] = row[c].min(centre[c - 1]);
        }
        for c in 0..width - 1 {
            row[c] = row[c].min(centre[c + 1]);
        }
    }
    for neighbour in [above, below].into_iter().flatten() {
        row.iter_mut()
            .zip(neighbour)
            .for_each(|(d, s)| *d = (*d).min(*s));
    }
    debug_assert!(row.len() == width && EMPTY == u64::MAX);
}
