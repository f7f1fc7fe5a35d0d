//! 8-bit RGB PNG input and output (RLBench stores rgb, depth and mask images this way), with
//! errors that name the file. Writes are atomic (temp file + rename).

use std::fs::File;
use std::io::{BufReader, BufWriter};
use std::path::Path;

use crate::DataError;

/// An 8-bit RGB image, row-major HWC, row 0 = top.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RgbImage {
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    /// `3 * width * height` bytes.
    pub data: Vec<u8>,
}

impl RgbImage {
    /// The pixel at `(row, col)`.
    pub fn pixel(&self, row: usize, col: usize) -> [u8; 3] {
        let i = 3 * (row * self.width + col);
        [self.data[i], self.data[i + 1], self.data[i + 2]]
    }
}

/// Reads an 8-bit RGB (or RGBA, alpha dropped) PNG.
pub fn read_rgb_png(path: &Path) -> Result<RgbImage, DataError> {
    let png_err = |message: String| DataError::Png {
        path: path.to_path_buf(),
        message,
    };
    let file = File::open(path).map_err(DataError::io(path))?;
    let mut decoder = png::Decoder::new(BufReader::new(file));
    decoder.set_transformations(png::Transformations::EXPAND | png::Transformations::STRIP_16);
    let mut reader = decoder.read_info().map_err(|e| png_err(e.to_string()))?;
    let mut buf = vec![
        0;
        reader
            .output_buffer_size()
            .ok_or_else(|| png_err("image too large".into()))?
    ];
    let info = reader
        .next_frame(&mut buf)
        .map_err(|e| png_err(e.to_string()))?;
    let (width, height) = (info.width as usize, info.height as usize);
    let data = match info.color_type {
        png::ColorType::Rgb => buf[..3 * width * height].to_vec(),
        png::ColorType::Rgba => buf[..4 * width * height]
            .chunks_exact(4)
            .flat_map(|p| [p[0], p[1], p[2]])
            .collect(),
        other => return Err(png_err(format!("expected an RGB image, got {other:?}"))),
    };
    Ok(RgbImage {
        width,
        height,
        data,
    })
}

/// Writes an 8-bit RGB PNG atomically.
pub fn write_rgb_png(path: &Path, image: &RgbImage) -> Result<(), DataError> {
    let tmp = path.with_extension("png.tmp");
    let result = (|| -> Result<(), String> {
        let file = File::create(&tmp).map_err(|e| e.to_string())?;
        let mut enc = png::Encoder::new(
            BufWriter::new(file),
            image.width as u32,
            image.height as u32,
        );
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        // Depth PNGs do not compress well; fast keeps demo generation quick.
        enc.set_compression(png::Compression::Fast);
        let mut writer = enc.write_header().map_err(|e| e.to_string())?;
        writer
            .write_image_data(&image.data)
            .map_err(|e| e.to_string())?;
        writer.finish().map_err(|e| e.to_string())?;
        std::fs::rename(&tmp, path).map_err(|e| e.to_string())
    })();
    result.map_err(|message| {
        let _ = std::fs::remove_file(&tmp);
        DataError::Png {
            path: path.to_path_buf(),
            message,
        }
    })
}
