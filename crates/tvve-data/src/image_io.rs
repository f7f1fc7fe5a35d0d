//! 8-bit RGB PNG input and output (RLBench stores rgb, depth and mask images this way), with
//! errors that name the file. Writes are atomic (temp file + rename).
//!
//! Reading never trusts the header: an image whose declared size is more than its file could
//! hold (deflate expands at most 1032:1, a palette pixel at most 32-fold) or more than
//! [`MAX_PIXELS`] is refused before its buffer is allocated, and the decoder's own buffers are
//! capped by [`png::Limits`]. [`decode_depth_png`] and [`decode_mask_png`] are the depth and mask
//! readers over bytes, fuzzed in `tests/fuzz_parsers.rs`.

use std::fs::File;
use std::io::{BufWriter, Cursor};
use std::path::Path;

use crate::DataError;
use crate::codec::{decode_depth, decode_mask};

/// The most pixels an image may have (8192 x 8192; RLBench's are 128 x 128).
pub const MAX_PIXELS: u64 = 1 << 26;

/// How many output bytes one input byte may become at most: deflate's maximal ratio (1032:1)
/// times the widest expansion of a pixel (1-bit palette with transparency to 8-bit RGBA: 32x).
const MAX_EXPANSION: u64 = 1032 * 32;

/// The decoder's own buffers (rows, text chunks), in bytes.
const DECODER_LIMIT: usize = 16 << 20;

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
    let bytes = std::fs::read(path).map_err(DataError::io(path))?;
    decode_rgb_png(&bytes, path)
}

/// Decodes an 8-bit RGB (or RGBA, alpha dropped; 16-bit is cut to 8, palettes expanded) PNG
/// from `bytes`; `path` names the file in errors.
pub fn decode_rgb_png(bytes: &[u8], path: &Path) -> Result<RgbImage, DataError> {
    let png_err = |message: String| DataError::Png {
        path: path.to_path_buf(),
        message,
    };
    let mut decoder = png::Decoder::new_with_limits(
        Cursor::new(bytes),
        png::Limits {
            bytes: DECODER_LIMIT,
        },
    );
    decoder.set_transformations(png::Transformations::EXPAND | png::Transformations::STRIP_16);
    // The size is checked from the header alone, before the decoder sizes its row buffers.
    let header = decoder
        .read_header_info()
        .map_err(|e| png_err(e.to_string()))?;
    let (width, height) = header.size();
    let pixels = u64::from(width) * u64::from(height);
    if pixels > MAX_PIXELS {
        return Err(png_err(format!(
            "declares {width}x{height} pixels, more than the {MAX_PIXELS} allowed"
        )));
    }
    let mut reader = decoder.read_info().map_err(|e| png_err(e.to_string()))?;
    let size = reader
        .output_buffer_size()
        .ok_or_else(|| png_err(format!("declares {width}x{height} pixels: too large")))?;
    let can_hold = (bytes.len() as u64).saturating_mul(MAX_EXPANSION);
    if size as u64 > can_hold {
        return Err(png_err(format!(
            "declares {width}x{height} pixels ({size} bytes decoded), more than a {}-byte file can hold",
            bytes.len()
        )));
    }
    let (color, _) = reader.output_color_type();
    let channels = match color {
        png::ColorType::Rgb => 3,
        png::ColorType::Rgba => 4,
        other => return Err(png_err(format!("expected an RGB image, got {other:?}"))),
    };
    // The png crate (0.18) slices the palette in whole RGB entries and panics on a PLTE chunk
    // whose length is not a multiple of 3 (found by the fuzz test): refuse it here.
    if let Some(palette) = &reader.info().palette
        && (palette.is_empty() || !palette.len().is_multiple_of(3))
    {
        return Err(png_err(format!(
            "palette of {} bytes is not whole RGB entries",
            palette.len()
        )));
    }
    let mut buf = vec![0; size];
    let info = reader
        .next_frame(&mut buf)
        .map_err(|e| png_err(e.to_string()))?;
    let (width, height) = (info.width as usize, info.height as usize);
    let n = width * height;
    let Some(pixels) = buf.get(..channels * n) else {
        return Err(png_err(format!(
            "decoded {} bytes for {width}x{height} pixels",
            info.buffer_size()
        )));
    };
    let data = if channels == 3 {
        pixels.to_vec()
    } else {
        pixels
            .chunks_exact(4)
            .flat_map(|p| [p[0], p[1], p[2]])
            .collect()
    };
    Ok(RgbImage {
        width,
        height,
        data,
    })
}

/// A decoded depth image: `width x height` depths in metres, row 0 = top.
#[derive(Debug, Clone, PartialEq)]
pub struct DepthImage {
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    /// Metres per pixel.
    pub metres: Vec<f32>,
}

/// Decodes an RLBench depth PNG (24-bit normalised depth between `near` and `far`) from `bytes`.
/// An all-zero image (every pixel on the near plane: a broken capture) is an error, and so are
/// near/far planes that are not finite with `near < far`.
pub fn decode_depth_png(
    bytes: &[u8],
    near: f64,
    far: f64,
    path: &Path,
) -> Result<DepthImage, DataError> {
    let img = decode_rgb_png(bytes, path)?;
    depth_from_rgb(img, near, far, path)
}

pub(crate) fn depth_from_rgb(
    img: RgbImage,
    near: f64,
    far: f64,
    path: &Path,
) -> Result<DepthImage, DataError> {
    if !(near.is_finite() && far.is_finite() && near < far) {
        return Err(DataError::field(
            path,
            "near/far",
            format!("expected finite near < far, got near {near}, far {far}"),
        ));
    }
    if img.data.iter().all(|&b| b == 0) {
        return Err(DataError::AllZeroDepth {
            path: path.to_path_buf(),
        });
    }
    let metres = img
        .data
        .chunks_exact(3)
        .map(|p| decode_depth([p[0], p[1], p[2]], near, far))
        .collect();
    Ok(DepthImage {
        width: img.width,
        height: img.height,
        metres,
    })
}

/// A decoded mask image: one object handle per pixel, row 0 = top.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct MaskImage {
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    /// Object handle per pixel (`R + 256 G + 65536 B`).
    pub handles: Vec<u32>,
}

/// Decodes an RLBench mask PNG (object handles as RGB) from `bytes`.
pub fn decode_mask_png(bytes: &[u8], path: &Path) -> Result<MaskImage, DataError> {
    let img = decode_rgb_png(bytes, path)?;
    let handles = img
        .data
        .chunks_exact(3)
        .map(|p| decode_mask([p[0], p[1], p[2]]))
        .collect();
    Ok(MaskImage {
        width: img.width,
        height: img.height,
        handles,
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::codec::{encode_depth, encode_mask};

    fn encode(w: u32, h: u32, color: png::ColorType, data: &[u8]) -> Vec<u8> {
        let mut out = Vec::new();
        let mut enc = png::Encoder::new(&mut out, w, h);
        enc.set_color(color);
        enc.set_depth(png::BitDepth::Eight);
        let mut writer = enc.write_header().unwrap();
        writer.write_image_data(data).unwrap();
        writer.finish().unwrap();
        out
    }

    #[test]
    fn depth_and_mask_decode_from_bytes() {
        let path = Path::new("cam_depth/0.png");
        let depth: Vec<u8> = [0.5f32, 1.0, 2.0]
            .iter()
            .flat_map(|&d| encode_depth(d, 0.01, 4.5))
            .collect();
        let d =
            decode_depth_png(&encode(3, 1, png::ColorType::Rgb, &depth), 0.01, 4.5, path).unwrap();
        assert_eq!((d.width, d.height), (3, 1));
        assert!((d.metres[2] - 2.0).abs() < 1e-6, "{:?}", d.metres);
        let mask: Vec<u8> = [31u32, 88, 65_543]
            .iter()
            .flat_map(|&m| encode_mask(m))
            .collect();
        let m = decode_mask_png(&encode(3, 1, png::ColorType::Rgb, &mask), path).unwrap();
        assert_eq!(m.handles, [31, 88, 65_543]);
        let rgba = encode(1, 1, png::ColorType::Rgba, &[1, 2, 3, 4]);
        assert_eq!(decode_rgb_png(&rgba, path).unwrap().data, [1, 2, 3]);
    }

    #[test]
    fn bad_images_are_named_errors() {
        let path = Path::new("cam_depth/0.png");
        let gray = encode(2, 1, png::ColorType::Grayscale, &[1, 2]);
        let e = decode_rgb_png(&gray, path).unwrap_err().to_string();
        assert_eq!(e, "cam_depth/0.png: expected an RGB image, got Grayscale");
        let black = encode(1, 1, png::ColorType::Rgb, &[0, 0, 0]);
        let e = decode_depth_png(&black, 0.01, 4.5, path).unwrap_err();
        assert!(matches!(e, DataError::AllZeroDepth { .. }), "{e}");
        let one = encode(1, 1, png::ColorType::Rgb, &[0, 0, 9]);
        let e = decode_depth_png(&one, 2.0, 1.0, path)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("expected finite near < far, got near 2, far 1"),
            "{e}"
        );
        let e = decode_rgb_png(b"\x89PNG", path).unwrap_err().to_string();
        assert!(e.starts_with("cam_depth/0.png: "), "{e}");
    }
}
