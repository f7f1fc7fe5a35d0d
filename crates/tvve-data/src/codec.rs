//! RLBench's image codecs. Depth is stored as 24-bit RGB of the depth normalised between the
//! camera's near and far planes (`float_array_to_rgb_image` with scale 2^24 - 1, RLBench's
//! dataset generator with `depth_in_meters=False`); masks store object handles as
//! `R + 256 G + 65536 B`.

/// RLBench's `DEPTH_SCALE`: 2^24 - 1.
pub const DEPTH_SCALE: f64 = 16_777_215.0;

/// One pixel's stored RGB for a depth in metres, given the camera's near and far planes.
/// Depths outside [near, far] clamp; NaN (no return) is stored as `far`, as the simulator's
/// sensor reports a ray that hits nothing.
pub fn encode_depth(metres: f32, near: f64, far: f64) -> [u8; 3] {
    let m = if metres.is_nan() { far } else { metres as f64 };
    let normalised = (m - near) / (far - near);
    let v = (normalised * DEPTH_SCALE + 0.5)
        .floor()
        .clamp(0.0, DEPTH_SCALE) as u32;
    [(v >> 16) as u8, (v >> 8) as u8, v as u8]
}

/// Metres of one stored depth pixel (`get_stored_demos`: `near + d01 * (far - near)`).
pub fn decode_depth(rgb: [u8; 3], near: f64, far: f64) -> f32 {
    let v = (rgb[0] as u32) << 16 | (rgb[1] as u32) << 8 | rgb[2] as u32;
    (near + (v as f64 / DEPTH_SCALE) * (far - near)) as f32
}

/// The object handle of one mask pixel.
pub fn decode_mask(rgb: [u8; 3]) -> u32 {
    rgb[0] as u32 + 256 * rgb[1] as u32 + 65536 * rgb[2] as u32
}

/// One mask pixel for an object handle (handles above 2^24 - 1 are not representable and clamp).
pub fn encode_mask(handle: u32) -> [u8; 3] {
    let h = handle.min(0xFF_FFFF);
    [h as u8, (h >> 8) as u8, (h >> 16) as u8]
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn matches_rlbench_formula() {
        // Python: v = floor(0.5 * (2**24 - 1) + 0.5) = 8388608 -> (128, 0, 0)
        assert_eq!(encode_depth(2.255, 0.01, 4.5), [128, 0, 0]);
        assert_eq!(encode_depth(0.01, 0.01, 4.5), [0, 0, 0]);
        assert_eq!(encode_depth(9.0, 0.01, 4.5), [255, 255, 255]);
        assert_eq!(encode_depth(f32::NAN, 0.01, 4.5), [255, 255, 255]);
        assert!((decode_depth([255, 255, 255], 0.01, 4.5) - 4.5).abs() < 1e-6);
        assert_eq!(decode_mask([10, 1, 0]), 266);
        assert_eq!(encode_mask(266), [10, 1, 0]);
    }

    proptest! {
        /// Round trip within half a quantum: (far - near) / 2^24 / 2 = 0.13 um at RLBench's front camera.
        #[test]
        fn depth_round_trip(m in 0.01f32..4.5) {
            let back = decode_depth(encode_depth(m, 0.01, 4.5), 0.01, 4.5);
            prop_assert!((back - m).abs() < 1e-6, "{} -> {}", m, back);
        }

        #[test]
        fn mask_round_trip(h in 0u32..0xFF_FFFF) {
            prop_assert_eq!(decode_mask(encode_mask(h)), h);
        }
    }
}
