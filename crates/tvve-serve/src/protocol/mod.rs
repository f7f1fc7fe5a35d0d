//! The `/act` protocol: the wire types both encodings share ([`wire`]), the JSON encoding
//! ([`json`]), the binary frame ([`binary`]), which one a request uses ([`encoding`]), the
//! decoded request ([`request`]) and the reply ([`reply`]).

pub mod binary;
pub mod encoding;
pub mod json;
pub mod reply;
pub mod request;
pub mod wire;

pub use binary::{MAGIC, decode_binary, encode_frame};
pub use encoding::{BINARY_CONTENT_TYPE, Encoding, JSON_CONTENT_TYPE};
pub use json::decode_json;
pub use reply::{ActReply, TimingsMs, ViewParams, VirtualCamera};
pub use request::{ActRequest, CameraFrame, GripperInput};
