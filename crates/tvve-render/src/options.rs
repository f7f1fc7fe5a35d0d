//! Renderer settings.

/// How points are splatted into the views.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RenderOptions {
    /// A point also covers every pixel whose centre lies strictly closer than this many pixels
    /// to its own pixel centre, unless a nearer point covers it. RVT-2 uses 0.012 cube units at
    /// 112 px per unit = 1.344 px: a plus-shaped 3x3 fill. 0 disables splatting.
    pub splat_radius_px: f32,
}

impl RenderOptions {
    /// RVT-2's splat radius (0.012 cube units) scaled to a view of `size` pixels
    /// (`size / 2` pixels per cube unit in a 2x2 window).
    pub fn rvt2(size: usize) -> Self {
        RenderOptions {
            splat_radius_px: 0.012 * size as f32 / 2.0,
        }
    }

    /// The pixel offsets `(dy, dx)` a point covers, itself included.
    pub(crate) fn splat_offsets(&self) -> Vec<(isize, isize)> {
        let r = self.splat_radius_px.max(0.0);
        let k = r.ceil() as isize;
        let mut out = Vec::new();
        for dy in -k..=k {
            for dx in -k..=k {
                if dx == 0 && dy == 0 || ((dx * dx + dy * dy) as f32) < r * r {
                    out.push((dy, dx));
                }
            }
        }
        out
    }
}

impl Default for RenderOptions {
    /// RVT-2's setting at the default 224 px view.
    fn default() -> Self {
        Self::rvt2(224)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rvt2_radius_is_a_plus_at_224_px() {
        let mut o = RenderOptions::rvt2(224).splat_offsets();
        o.sort();
        assert_eq!(o, vec![(-1, 0), (0, -1), (0, 0), (0, 1), (1, 0)]);
        let none = RenderOptions {
            splat_radius_px: 0.0,
        }
        .splat_offsets();
        assert_eq!(none, vec![(0, 0)]);
        assert_eq!(
            RenderOptions {
                splat_radius_px: 1.5
            }
            .splat_offsets()
            .len(),
            9
        );
    }
}
