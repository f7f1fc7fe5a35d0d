//! The binary encoding (`Content-Type: application/x-tvve`), for camera-sized images that JSON
//! numbers would make ten times larger and slow to parse:
//!
//! ```text
//! "TVV1"                       4 bytes, magic
//! header length H              u32, little-endian
//! header                       H bytes of UTF-8 JSON: the JSON request, except that `rgb` and
//!                              `depth` are {"offset": bytes into the payload, "len": elements,
//!                              "dtype": "u8" | "f32"}
//! payload                      the rest of the body: the arrays, raw little-endian, no padding
//! ```
//!
//! Depth keeps NaN for invalid pixels here (it is IEEE-754 in the payload). The reply is JSON in
//! either encoding.

use super::json::parse;
use super::request::ActRequest;
use super::wire::WireRequest;
use crate::ApiError;

/// The first four bytes of a binary request.
pub const MAGIC: &[u8; 4] = b"TVV1";

/// Decodes a binary body.
pub fn decode_binary(body: &[u8]) -> Result<ActRequest, ApiError> {
    let (header, payload) = split_frame(body)?;
    parse::<WireRequest>(header, "header")?.resolve(Some(payload))
}

/// A binary body from a JSON header and its payload (for clients and tests).
pub fn encode_frame(header: &[u8], payload: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(8 + header.len() + payload.len());
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&(header.len() as u32).to_le_bytes());
    out.extend_from_slice(header);
    out.extend_from_slice(payload);
    out
}

/// `(header, payload)` of a frame.
fn split_frame(body: &[u8]) -> Result<(&[u8], &[u8]), ApiError> {
    let frame = |message: String| ApiError::malformed(Some("frame".into()), message);
    if body.len() < 8 {
        return Err(frame(format!(
            "a binary request starts with \"TVV1\" and a u32 header length; the body has {} bytes",
            body.len()
        )));
    }
    if &body[..4] != MAGIC {
        return Err(frame(format!(
            "magic is {:?}, expected \"TVV1\"",
            String::from_utf8_lossy(&body[..4])
        )));
    }
    let n = u32::from_le_bytes([body[4], body[5], body[6], body[7]]) as usize;
    let rest = &body[8..];
    if n > rest.len() {
        return Err(frame(format!(
            "header length {n} exceeds the {} bytes after the length field",
            rest.len()
        )));
    }
    Ok(rest.split_at(n))
}

#[cfg(test)]
mod tests {
    use super::super::json::decode_json;
    use super::*;
    use axum::http::StatusCode;
    use serde_json::json;

    fn header(rgb: serde_json::Value, depth: serde_json::Value) -> Vec<u8> {
        serde_json::to_vec(&json!({
            "cameras": [{"name": "front", "width": 2, "height": 1, "rgb": rgb, "depth": depth,
                "intrinsics": [1, 0, 1, 0, 1, 0.5, 0, 0, 1],
                "extrinsics": [[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]}],
            "gripper": {"open": false, "fingers": [0.01, 0.01]},
            "instruction": "open the drawer", "task": "open_drawer", "views": "fixed", "seed": 3
        }))
        .unwrap()
    }

    #[test]
    fn binary_and_json_decode_to_the_same_request() {
        let mut payload = vec![9u8, 1, 2, 3, 4, 5, 6]; // one byte of padding first
        payload.extend_from_slice(&1.5f32.to_le_bytes());
        payload.extend_from_slice(&f32::NAN.to_le_bytes());
        let body = encode_frame(
            &header(
                json!({"offset": 1, "len": 6, "dtype": "u8"}),
                json!({"offset": 7, "len": 2, "dtype": "f32"}),
            ),
            &payload,
        );
        let b = decode_binary(&body).unwrap();
        let j = decode_json(&header(json!([1, 2, 3, 4, 5, 6]), json!([1.5, null]))).unwrap();
        let bits = |r: &ActRequest| {
            r.cameras[0]
                .depth
                .iter()
                .map(|d| d.to_bits())
                .collect::<Vec<_>>()
        };
        assert_eq!(bits(&b), bits(&j));
        let (mut b, mut j) = (b, j);
        b.cameras[0].depth.clear();
        j.cameras[0].depth.clear();
        assert_eq!(b, j);
        assert_eq!(b.seed, 3);
    }

    #[test]
    fn bad_frames_and_references_name_the_problem() {
        let e = decode_binary(b"TVV2\0\0\0\0").unwrap_err();
        assert_eq!(
            (e.status, e.field.as_deref()),
            (StatusCode::BAD_REQUEST, Some("frame"))
        );
        let e = decode_binary(b"TVV1\xff\0\0\0{}").unwrap_err();
        assert!(e.message.contains("header length 255"), "{e}");

        let rgb = json!({"offset": 0, "len": 6, "dtype": "u8"});
        let past = encode_frame(
            &header(rgb.clone(), json!({"offset": 6, "len": 3, "dtype": "f32"})),
            &[0; 14],
        );
        let e = decode_binary(&past).unwrap_err();
        assert_eq!(e.field.as_deref(), Some("cameras[0].depth"), "{e}");
        assert!(e.message.contains("past the payload's 14 bytes"), "{e}");

        let dtype = encode_frame(
            &header(rgb.clone(), json!({"offset": 6, "len": 2, "dtype": "u8"})),
            &[0; 14],
        );
        let e = decode_binary(&dtype).unwrap_err();
        assert_eq!(e.field.as_deref(), Some("cameras[0].depth.dtype"), "{e}");

        let huge = encode_frame(
            &header(rgb, json!({"offset": 6, "len": usize::MAX, "dtype": "f32"})),
            &[0; 14],
        );
        assert!(decode_binary(&huge).is_err());

        // A reference in a JSON body.
        let e = decode_json(&header(
            json!({"offset": 0, "len": 6, "dtype": "u8"}),
            json!([1.0, 2.0]),
        ))
        .unwrap_err();
        assert_eq!(e.field.as_deref(), Some("cameras[0].rgb"), "{e}");
    }
}
