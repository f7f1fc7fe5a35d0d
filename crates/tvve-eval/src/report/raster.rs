//! A small RGB raster for the one figure that is a picture rather than a plot: the views figure
//! ([`super::views`]) shows rendered stage-2 views with their heatmaps pixel by pixel, which an
//! SVG would have to embed as an image anyway. Only pixels, filled rectangles and lines, saved
//! as PNG; it draws no text (the figure's captions are written beside it, in Markdown or on
//! stderr), so it needs no font. Every chart with axes is an SVG drawn with `plotters`
//! ([`super::charts`], `tvve_plot`).

use std::path::Path;

use tvve_run::{RunError, write_atomic};

/// An RGB colour.
pub type Rgb = [u8; 3];

/// The raster colour of series `i`, the same as the SVG plots'.
pub fn series_rgb(i: usize) -> Rgb {
    let c = tvve_plot::series_colour(i);
    [c.0, c.1, c.2]
}

/// An image being drawn.
pub struct Canvas {
    width: usize,
    height: usize,
    pixels: Vec<u8>,
}

impl Canvas {
    /// A white canvas.
    pub fn new(width: usize, height: usize) -> Self {
        Canvas {
            width,
            height,
            pixels: vec![255; width * height * 3],
        }
    }

    /// The colour at `(x, y)`, if inside.
    pub fn get(&self, x: usize, y: usize) -> Option<Rgb> {
        (x < self.width && y < self.height).then(|| {
            let i = (y * self.width + x) * 3;
            [self.pixels[i], self.pixels[i + 1], self.pixels[i + 2]]
        })
    }

    /// Sets one pixel (ignored outside).
    pub fn put(&mut self, x: i64, y: i64, c: Rgb) {
        if x >= 0 && y >= 0 && (x as usize) < self.width && (y as usize) < self.height {
            let i = (y as usize * self.width + x as usize) * 3;
            self.pixels[i..i + 3].copy_from_slice(&c);
        }
    }

    /// A filled rectangle, corners included.
    pub fn rect(&mut self, x0: i64, y0: i64, x1: i64, y1: i64, c: Rgb) {
        for y in y0.min(y1)..=y0.max(y1) {
            for x in x0.min(x1)..=x0.max(x1) {
                self.put(x, y, c);
            }
        }
    }

    /// A line (Bresenham), `thick` pixels wide.
    pub fn line(&mut self, a: (i64, i64), b: (i64, i64), c: Rgb, thick: i64) {
        let (mut x, mut y) = a;
        let (dx, dy) = ((b.0 - a.0).abs(), -(b.1 - a.1).abs());
        let (sx, sy) = (
            if a.0 < b.0 { 1 } else { -1 },
            if a.1 < b.1 { 1 } else { -1 },
        );
        let mut err = dx + dy;
        loop {
            self.rect(x, y, x + thick - 1, y + thick - 1, c);
            if (x, y) == b {
                break;
            }
            let e2 = 2 * err;
            if e2 >= dy {
                err += dy;
                x += sx;
            }
            if e2 <= dx {
                err += dx;
                y += sy;
            }
        }
    }

    /// Writes the PNG atomically.
    pub fn save(&self, path: &Path) -> Result<(), RunError> {
        let mut bytes = Vec::new();
        {
            let mut enc = png::Encoder::new(&mut bytes, self.width as u32, self.height as u32);
            enc.set_color(png::ColorType::Rgb);
            enc.set_depth(png::BitDepth::Eight);
            let mut w = enc
                .write_header()
                .map_err(|e| RunError::io(path, std::io::Error::other(e)))?;
            w.write_image_data(&self.pixels)
                .map_err(|e| RunError::io(path, std::io::Error::other(e)))?;
        }
        write_atomic(path, &bytes)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn draws_lines_inside_and_clips_outside() {
        let mut c = Canvas::new(20, 10);
        let ink = [40, 40, 40];
        c.line((0, 0), (19, 9), ink, 1);
        c.line((-5, -5), (50, 50), ink, 1); // clipped, no panic
        assert_eq!(c.get(0, 0), Some(ink));
        assert_eq!(c.get(19, 9), Some(ink));
        assert_eq!(c.get(19, 0), Some([255; 3]));
        c.rect(2, 2, 3, 3, series_rgb(1));
        assert_eq!(c.get(3, 3), Some(series_rgb(1)));
        assert_eq!(c.get(20, 0), None);
    }
}
