//! Writing feature images as PNGs people can look at: the rgb channels, and depth as grayscale
//! (near = bright, empty = black). Files are written atomically (temp file + rename).

use std::fs::File;
use std::io::BufWriter;
use std::path::Path;

use anyhow::{Context, Result};
use tvve_render::{FeatureImages, channel};

/// Writes an 8-bit RGB or grayscale PNG atomically.
pub fn write_png(path: &Path, width: usize, height: usize, rgb: bool, data: &[u8]) -> Result<()> {
    let tmp = path.with_extension("png.tmp");
    let result = (|| -> Result<()> {
        let file = File::create(&tmp)?;
        let mut enc = png::Encoder::new(BufWriter::new(file), width as u32, height as u32);
        enc.set_color(if rgb {
            png::ColorType::Rgb
        } else {
            png::ColorType::Grayscale
        });
        enc.set_depth(png::BitDepth::Eight);
        let mut writer = enc.write_header()?;
        writer.write_image_data(data)?;
        writer.finish()?;
        std::fs::rename(&tmp, path)?;
        Ok(())
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result.with_context(|| format!("writing {}", path.display()))
}

/// The depth channel of one view as u8 grayscale: valid pixels from 255 (nearest) to 40
/// (farthest), empty pixels 0.
pub fn view_depth(images: &FeatureImages, view: usize) -> Vec<u8> {
    let d = images.plane(view, channel::DEPTH);
    let n = images.width() * images.height();
    let valid = |i: usize| {
        images
            .point_at(view, i / images.width(), i % images.width())
            .is_some()
    };
    let (mut lo, mut hi) = (f32::INFINITY, f32::NEG_INFINITY);
    for i in (0..n).filter(|&i| valid(i)) {
        lo = lo.min(d[i]);
        hi = hi.max(d[i]);
    }
    let span = (hi - lo).max(1e-6);
    (0..n)
        .map(|i| {
            if valid(i) {
                (255.0 - 215.0 * (d[i] - lo) / span).round() as u8
            } else {
                0
            }
        })
        .collect()
}
