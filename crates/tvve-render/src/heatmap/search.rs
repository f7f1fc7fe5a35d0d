//! Heatmaps -> the most likely 3D point, without the dense grid^3 lattice.
//!
//! Best-first branch and bound over an octree of the voxel lattice: a cell's score is bounded by
//! the mean over views of the heatmap maximum over the pixels its voxel centres can read (the
//! bounding rectangle of its projected corners, widened by the bilinear taps, looked up in a
//! max-pyramid). Cells are split until they hold at most [`LEAF_VOXELS`] voxels, which are then
//! scored exactly; once an exact voxel tops the queue no other voxel can score higher, so the
//! answer equals the dense search (up to ties). Peaked heatmaps, the normal case, need a few
//! thousand cell visits instead of 11.2M voxels.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use nalgebra::Vector3;
use tvve_geom::Camera;

use super::pyramid::MaxPyramid;
use super::sample::{ViewSampler, score_point, voxel_centre};
use super::{MostLikelyPoint, check_grid};
use crate::RenderError;

/// The best voxel of the `grid^3` lattice over the cube `[-1, 1]^3`, for per-view heatmaps
/// (non-negative scores such as softmax probabilities; one row-major map per camera).
pub fn most_likely_point(
    maps: &[&[f32]],
    cameras: &[Camera],
    grid: usize,
) -> Result<MostLikelyPoint, RenderError> {
    check_grid(grid)?;
    let views = ViewSampler::build(maps, cameras)?;
    let pyramids: Vec<MaxPyramid> = views
        .iter()
        .map(|v| MaxPyramid::new(v.map, v.width, v.height))
        .collect();
    let n_views = views.len() as f64;
    let bound = |cell: &Cell| -> f64 {
        views
            .iter()
            .zip(&pyramids)
            .map(|(v, p)| view_bound(v, p, cell, grid) as f64)
            .sum::<f64>()
            / n_views
    };
    let root = Cell::new([0; 3], [grid; 3]);
    let mut heap = BinaryHeap::new();
    heap.push(Entry::new(bound(&root), false, root));
    let mut visited = 0usize;
    while let Some(entry) = heap.pop() {
        visited += 1;
        let cell = entry.cell;
        if entry.exact {
            return Ok(MostLikelyPoint::from_voxel(
                cell.lo,
                grid,
                entry.score,
                visited,
            ));
        }
        if cell.volume() <= LEAF_VOXELS {
            let (s, voxel) = best_voxel(&views, &cell, grid);
            visited += cell.volume();
            heap.push(Entry::new(s, true, voxel));
            continue;
        }
        for child in cell.split() {
            heap.push(Entry::new(bound(&child), false, child));
        }
    }
    unreachable!("the root cell always yields a voxel")
}

/// Cells of at most this many voxels are scored voxel by voxel instead of split further: at the
/// bottom of the octree a voxel's bound costs eight corner projections per view where its
/// exact score costs one, and near-flat heatmaps (an untrained network's) expand most small
/// cells near the optimum anyway.
const LEAF_VOXELS: usize = 64;

/// The best voxel of `cell` and its score; at equal scores the lowest index, the queue's own
/// tie order for exact voxels.
fn best_voxel(views: &[ViewSampler], cell: &Cell, grid: usize) -> (f64, Cell) {
    let mut best = (f64::NEG_INFINITY, *cell);
    for x in cell.lo[0]..cell.hi[0] {
        for y in cell.lo[1]..cell.hi[1] {
            for z in cell.lo[2]..cell.hi[2] {
                let voxel = Cell::new([x, y, z], [x + 1, y + 1, z + 1]);
                let s = score_point(views, voxel.centre_point(grid));
                if s > best.0 {
                    best = (s, voxel);
                }
            }
        }
    }
    best
}

/// Upper bound of one view's bilinear reads over the voxel centres of `cell`.
fn view_bound(view: &ViewSampler, pyramid: &MaxPyramid, cell: &Cell, grid: usize) -> f32 {
    let lo = cell.lo.map(|i| voxel_centre(i, grid));
    let hi = cell.hi.map(|i| voxel_centre(i - 1, grid));
    let (mut umin, mut umax, mut vmin, mut vmax) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for corner in 0..8 {
        let p = Vector3::new(
            if corner & 1 == 0 { lo[0] } else { hi[0] },
            if corner & 2 == 0 { lo[1] } else { hi[1] },
            if corner & 4 == 0 { lo[2] } else { hi[2] },
        );
        // A corner behind the camera: its points read nothing, the others anything.
        let Some((u, v)) = view.project(p) else {
            return pyramid.global_max().max(0.0);
        };
        umin = umin.min(u);
        umax = umax.max(u);
        vmin = vmin.min(v);
        vmax = vmax.max(v);
    }
    // Bilinear reads at u touch pixels floor(u - 0.5) and the one after.
    let c0 = (umin - 0.5).floor() as i64;
    let c1 = (umax - 0.5).floor() as i64 + 1;
    let r0 = (vmin - 0.5).floor() as i64;
    let r1 = (vmax - 0.5).floor() as i64 + 1;
    pyramid.upper_bound(r0, r1, c0, c1)
}

/// A box of voxels, `lo..hi` per axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Cell {
    lo: [usize; 3],
    hi: [usize; 3],
}

impl Cell {
    fn new(lo: [usize; 3], hi: [usize; 3]) -> Self {
        Cell { lo, hi }
    }

    fn volume(&self) -> usize {
        (0..3).map(|a| self.hi[a] - self.lo[a]).product()
    }

    fn centre_point(&self, grid: usize) -> Vector3<f64> {
        Vector3::from(self.lo.map(|i| voxel_centre(i, grid)))
    }

    /// Halves every axis longer than one voxel (2 to 8 children).
    fn split(&self) -> Vec<Cell> {
        let mut cells = vec![*self];
        for a in 0..3 {
            if self.hi[a] - self.lo[a] < 2 {
                continue;
            }
            let mid = self.lo[a] + (self.hi[a] - self.lo[a]) / 2;
            cells = cells
                .into_iter()
                .flat_map(|c| {
                    let (mut left, mut right) = (c, c);
                    left.hi[a] = mid;
                    right.lo[a] = mid;
                    [left, right]
                })
                .collect();
        }
        cells
    }
}

/// Queue order: higher score first; at equal score exact voxels, then smaller cells, then lower
/// voxel index, so that the search is deterministic and prefers the dense search's tie winner.
struct Entry {
    score: f64,
    exact: bool,
    cell: Cell,
}

impl Entry {
    fn new(score: f64, exact: bool, cell: Cell) -> Self {
        Entry { score, exact, cell }
    }
}

impl Ord for Entry {
    fn cmp(&self, other: &Self) -> Ordering {
        self.score
            .total_cmp(&other.score)
            .then(self.exact.cmp(&other.exact))
            .then(other.cell.volume().cmp(&self.cell.volume()))
            .then(other.cell.lo.cmp(&self.cell.lo))
    }
}

impl PartialOrd for Entry {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

impl PartialEq for Entry {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other) == Ordering::Equal
    }
}

impl Eq for Entry {}
