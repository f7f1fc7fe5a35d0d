//! Which encoding a request uses, from its `Content-Type`: `application/json` (also assumed
//! when the header is absent) or `application/x-tvve` (the binary frame). Anything else is 415.

use axum::http::StatusCode;

use super::binary::decode_binary;
use super::json::decode_json;
use super::request::ActRequest;
use crate::ApiError;

/// The JSON encoding's media type.
pub const JSON_CONTENT_TYPE: &str = "application/json";
/// The binary encoding's media type.
pub const BINARY_CONTENT_TYPE: &str = "application/x-tvve";

/// A request encoding.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Encoding {
    /// One JSON document.
    Json,
    /// `TVV1` + header length + JSON header + raw little-endian payload.
    Binary,
}

impl Encoding {
    /// The encoding a `Content-Type` value names (parameters such as `; charset=utf-8` are
    /// ignored).
    pub fn from_content_type(value: Option<&str>) -> Result<Self, ApiError> {
        let Some(value) = value else {
            return Ok(Encoding::Json);
        };
        let essence = value
            .split(';')
            .next()
            .unwrap_or("")
            .trim()
            .to_ascii_lowercase();
        match essence.as_str() {
            JSON_CONTENT_TYPE => Ok(Encoding::Json),
            BINARY_CONTENT_TYPE => Ok(Encoding::Binary),
            _ => Err(ApiError {
                status: StatusCode::UNSUPPORTED_MEDIA_TYPE,
                message: format!(
                    "`{value}` is not an encoding of /act: send {JSON_CONTENT_TYPE} or {BINARY_CONTENT_TYPE}"
                ),
                field: Some("Content-Type".into()),
            }),
        }
    }

    /// Decodes a body of this encoding.
    pub fn decode(self, body: &[u8]) -> Result<ActRequest, ApiError> {
        match self {
            Encoding::Json => decode_json(body),
            Encoding::Binary => decode_binary(body),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn content_types() {
        let ct = |v| Encoding::from_content_type(v);
        assert_eq!(ct(None).unwrap(), Encoding::Json);
        assert_eq!(
            ct(Some("application/json; charset=utf-8")).unwrap(),
            Encoding::Json
        );
        assert_eq!(ct(Some("Application/X-TVVE")).unwrap(), Encoding::Binary);
        let e = ct(Some("application/x-www-form-urlencoded")).unwrap_err();
        assert_eq!(e.status, StatusCode::UNSUPPORTED_MEDIA_TYPE);
        assert_eq!(e.field.as_deref(), Some("Content-Type"));
    }
}
