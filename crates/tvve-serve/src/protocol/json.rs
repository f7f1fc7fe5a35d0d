//! The JSON encoding (`Content-Type: application/json`): the whole request is one JSON document,
//! arrays as flat number lists, `null` for an invalid depth pixel (JSON has no NaN). Also the
//! JSON parsing both encodings share, which turns serde's errors into [`ApiError`]s naming the
//! field's path (`cameras[1].depth[7]`).

use serde::de::DeserializeOwned;
use serde_json::error::Category;

use super::request::ActRequest;
use super::wire::WireRequest;
use crate::ApiError;

/// Decodes a JSON body.
pub fn decode_json(body: &[u8]) -> Result<ActRequest, ApiError> {
    parse::<WireRequest>(body, "body")?.resolve(None)
}

/// Parses one JSON document (`what` names it in errors: `body`, `header`): syntax errors are
/// 400, a wrong or missing field 422, both with the field's path where there is one.
pub(crate) fn parse<T: DeserializeOwned>(bytes: &[u8], what: &str) -> Result<T, ApiError> {
    let mut de = serde_json::Deserializer::from_slice(bytes);
    let value = serde_path_to_error::deserialize(&mut de).map_err(|e| {
        let path = e.path().to_string();
        let inner = e.into_inner();
        error(what, &path, &inner)
    })?;
    de.end().map_err(|e| error(what, ".", &e))?;
    Ok(value)
}

fn error(what: &str, path: &str, e: &serde_json::Error) -> ApiError {
    let message = e.to_string();
    // serde reports a missing field at its parent; name the field itself.
    let missing = message
        .strip_prefix("missing field `")
        .and_then(|m| m.split('`').next());
    let field = match (named_path(path), missing) {
        (Some(p), Some(m)) => Some(format!("{p}.{m}")),
        (None, Some(m)) => Some(m.to_string()),
        (p, None) => p,
    };
    match e.classify() {
        Category::Data => ApiError::invalid(field.unwrap_or_else(|| what.to_string()), message),
        Category::Syntax | Category::Eof | Category::Io => {
            let hint = if message.starts_with("expected value") {
                " (JSON has no NaN or Infinity: send null for an invalid depth pixel)"
            } else {
                ""
            };
            ApiError::malformed(
                field.or_else(|| Some(what.to_string())),
                format!("{what} is not valid JSON: {message}{hint}"),
            )
        }
    }
}

/// `path` up to its first segment that names nothing: `?` (serde's mark for a key it could
/// not read, as in a body cut off inside a key) or an empty key (`{"": 1}`). `cameras[0].?`
/// names `cameras[0]`; `.`, `?` and `` name no field (the caller names the document).
fn named_path(path: &str) -> Option<String> {
    let known: Vec<&str> = path
        .split('.')
        .take_while(|s| !s.is_empty() && !s.starts_with('?'))
        .collect();
    (!known.is_empty()).then(|| known.join("."))
}

#[cfg(test)]
mod tests {
    use super::*;
    use axum::http::StatusCode;

    fn request(camera: &str) -> String {
        format!(
            r#"{{"cameras": [{camera}], "gripper": {{"open": true}}, "instruction": "open the drawer"}}"#
        )
    }

    const CAMERA: &str = r#"{"name": "front", "width": 2, "height": 1, "rgb": [1,2,3,4,5,6],
        "depth": [1.0, null], "intrinsics": {"fx": 1, "fy": 1, "cx": 1, "cy": 0.5},
        "extrinsics": [1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1]}"#;

    #[test]
    fn decodes_inline_arrays_and_null_depth() {
        let r = decode_json(request(CAMERA).as_bytes()).unwrap();
        assert_eq!(r.cameras[0].rgb, vec![1, 2, 3, 4, 5, 6]);
        assert_eq!(r.cameras[0].depth[0], 1.0);
        assert!(r.cameras[0].depth[1].is_nan());
        assert_eq!(r.cameras[0].intrinsics[0], [1.0, 0.0, 1.0]);
        assert_eq!(r.cameras[0].extrinsics[3], [0.0, 0.0, 0.0, 1.0]);
        assert_eq!(r.seed, 0);
        assert_eq!(r.step, 0, "the policy step defaults to the first");
        assert!(r.task.is_none());
        let with_step = request(CAMERA).replace(r#""instruction""#, r#""step": 3, "instruction""#);
        assert_eq!(decode_json(with_step.as_bytes()).unwrap().step, 3);
    }

    #[test]
    fn errors_name_the_field() {
        let missing = r#"{"cameras": [], "gripper": {"open": true}}"#;
        let e = decode_json(missing.as_bytes()).unwrap_err();
        assert_eq!(e.status, StatusCode::UNPROCESSABLE_ENTITY);
        assert_eq!(e.field.as_deref(), Some("instruction"), "{e}");

        let bad_rgb = CAMERA.replace("[1,2,3,4,5,6]", "[1,2,300,4,5,6]");
        let e = decode_json(request(&bad_rgb).as_bytes()).unwrap_err();
        assert_eq!(e.field.as_deref(), Some("cameras[0].rgb[2]"), "{e}");

        let no_name = CAMERA.replace(r#""name": "front","#, "");
        let e = decode_json(request(&no_name).as_bytes()).unwrap_err();
        assert_eq!(e.field.as_deref(), Some("cameras[0].name"), "{e}");

        let typo = CAMERA.replace("intrinsics", "instrinsics");
        let e = decode_json(request(&typo).as_bytes()).unwrap_err();
        assert!(e.message.contains("instrinsics"), "{e}");

        let nan = CAMERA.replace("0,0,0,1]", "0,0,NaN,1]");
        let e = decode_json(request(&nan).as_bytes()).unwrap_err();
        assert_eq!(e.status, StatusCode::BAD_REQUEST);
        assert!(
            e.field
                .as_deref()
                .unwrap()
                .starts_with("cameras[0].extrinsics"),
            "{e}"
        );
        assert!(e.message.contains("NaN"), "{e}");

        let e = decode_json(b"{\"cameras\": [").unwrap_err();
        assert_eq!(e.status, StatusCode::BAD_REQUEST);

        // Found by the fuzzer: a key serde cannot name was reported as field `?` or ``.
        let e = decode_json(b"{\"\"cameras\": []}").unwrap_err();
        assert_eq!(e.field.as_deref(), Some("body"), "{e}");
        assert!(e.message.contains("unknown field ``"), "{e}");
        let cut = request(CAMERA);
        let e = decode_json(&cut.as_bytes()[..cut.find("width").unwrap() + 2]).unwrap_err();
        assert_eq!(e.field.as_deref(), Some("cameras[0]"), "{e}");
        let e = decode_json(b"{\"cam").unwrap_err();
        assert_eq!(e.field.as_deref(), Some("body"), "{e}");
    }
}
