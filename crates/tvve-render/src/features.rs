//! The multi-view feature images the transformer sees, in RVT-2's channel semantics, laid out as
//! `[view][channel][row][col]` (NCHW per view, ready for a convolution).

/// Channels per pixel: xyz, rgb, depth, view index, row, column.
pub const FEATURE_CHANNELS: usize = 10;

/// Channel indices, in order.
pub mod channel {
    /// x / max|xyz| of the winning point (0 on empty pixels).
    pub const X: usize = 0;
    /// y / max|xyz|.
    pub const Y: usize = 1;
    /// z / max|xyz|.
    pub const Z: usize = 2;
    /// Red in [0, 1].
    pub const R: usize = 3;
    /// Green in [0, 1].
    pub const G: usize = 4;
    /// Blue in [0, 1].
    pub const B: usize = 5;
    /// Depth minus the view's mean valid depth; -1 on empty pixels.
    pub const DEPTH: usize = 6;
    /// The view index mapped to `linspace(-1, 1, views)`.
    pub const VIEW: usize = 7;
    /// The row mapped to `linspace(-1, 1, height)`.
    pub const ROW: usize = 8;
    /// The column mapped to `linspace(-1, 1, width)`.
    pub const COL: usize = 9;
}

/// Rendered views: `views x 10 x height x width` floats, plus which pixels a point covers.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct FeatureImages {
    pub(crate) views: usize,
    pub(crate) width: usize,
    pub(crate) height: usize,
    pub(crate) data: Vec<f32>,
    /// Per view and pixel, the index of the point shown there (u32::MAX when empty).
    pub(crate) point_index: Vec<u32>,
    /// The `(views, width, height)` whose constant pixel-location channels `data` holds, so a
    /// reused buffer of the same shape skips rewriting them.
    pub(crate) location_for: Option<(usize, usize, usize)>,
}

impl FeatureImages {
    /// Number of views.
    pub fn views(&self) -> usize {
        self.views
    }

    /// Image width.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Image height.
    pub fn height(&self) -> usize {
        self.height
    }

    /// All values, `[view][channel][row][col]`.
    pub fn data(&self) -> &[f32] {
        &self.data
    }

    /// Consumes the images, returning the flat buffer.
    pub fn into_data(self) -> Vec<f32> {
        self.data
    }

    /// One channel plane of one view, row-major.
    pub fn plane(&self, view: usize, channel: usize) -> &[f32] {
        let n = self.width * self.height;
        let start = (view * FEATURE_CHANNELS + channel) * n;
        &self.data[start..start + n]
    }

    /// The colour channels of one view as u8 RGB, row-major HWC (what an image file or a viewer
    /// takes).
    pub fn rgb_u8(&self, view: usize) -> Vec<u8> {
        let planes = [channel::R, channel::G, channel::B].map(|c| self.plane(view, c));
        let n = self.width * self.height;
        let mut out = Vec::with_capacity(3 * n);
        for i in 0..n {
            for p in &planes {
                out.push((p[i].clamp(0.0, 1.0) * 255.0).round() as u8);
            }
        }
        out
    }

    /// The value at `(view, channel, row, col)`.
    pub fn at(&self, view: usize, channel: usize, row: usize, col: usize) -> f32 {
        self.plane(view, channel)[row * self.width + col]
    }

    /// The index of the point shown at a pixel, `None` for an empty pixel.
    pub fn point_at(&self, view: usize, row: usize, col: usize) -> Option<usize> {
        let n = self.width * self.height;
        let i = self.point_index[view * n + row * self.width + col];
        (i != u32::MAX).then_some(i as usize)
    }

    /// Number of non-empty pixels of a view.
    pub fn covered_pixels(&self, view: usize) -> usize {
        let n = self.width * self.height;
        self.point_index[view * n..(view + 1) * n]
            .iter()
            .filter(|&&i| i != u32::MAX)
            .count()
    }

    /// Whether the pixel-location channels must be written for this shape.
    pub(crate) fn needs_location(&self, views: usize, width: usize, height: usize) -> bool {
        self.location_for != Some((views, width, height))
    }

    pub(crate) fn resize(&mut self, views: usize, width: usize, height: usize) {
        self.views = views;
        self.width = width;
        self.height = height;
        let n = views * width * height;
        self.data.resize(n * FEATURE_CHANNELS, 0.0);
        self.point_index.resize(n, u32::MAX);
    }
}
