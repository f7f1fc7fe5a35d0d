//! The two error types of the server: [`ApiError`], what a client gets back for one request
//! (an HTTP status and the JSON body `{"error": ..., "field": ...}` naming the offending field),
//! and [`ServeError`], why the server itself could not start or stopped.

use axum::Json;
use axum::http::StatusCode;
use axum::response::{IntoResponse, Response};
use serde::Serialize;
use thiserror::Error;

/// A request that could not be answered with an action. The server keeps serving after it.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[error("{status}: {message}{}", field.as_ref().map(|f| format!(" (field {f})")).unwrap_or_default())]
pub struct ApiError {
    /// The HTTP status.
    pub status: StatusCode,
    /// What is wrong, with the value that broke the rule.
    pub message: String,
    /// The request field at fault, as a path (`cameras[1].depth`); None when no field is.
    pub field: Option<String>,
}

/// The JSON body of an error reply.
#[derive(Debug, Serialize)]
struct ErrorBody<'a> {
    error: &'a str,
    #[serde(skip_serializing_if = "Option::is_none")]
    field: Option<&'a str>,
}

impl ApiError {
    /// An error with a status, a message and no field.
    pub fn new(status: StatusCode, message: impl Into<String>) -> Self {
        ApiError {
            status,
            message: message.into(),
            field: None,
        }
    }

    /// 422: a field that parsed but breaks a rule (shape, range, unknown task, ...).
    pub fn invalid(field: impl Into<String>, message: impl Into<String>) -> Self {
        ApiError {
            status: StatusCode::UNPROCESSABLE_ENTITY,
            message: message.into(),
            field: Some(field.into()),
        }
    }

    /// 400: a body that is not a request at all (not JSON, a broken binary frame).
    pub fn malformed(field: Option<String>, message: impl Into<String>) -> Self {
        ApiError {
            status: StatusCode::BAD_REQUEST,
            message: message.into(),
            field,
        }
    }

    /// The JSON body of this error.
    pub fn body(&self) -> serde_json::Value {
        serde_json::to_value(ErrorBody {
            error: &self.message,
            field: self.field.as_deref(),
        })
        .unwrap_or_else(|_| serde_json::json!({ "error": self.message }))
    }
}

impl IntoResponse for ApiError {
    fn into_response(self) -> Response {
        (self.status, Json(self.body())).into_response()
    }
}

/// Why the server could not start or stopped.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum ServeError {
    /// The run folder could not be loaded as a policy.
    #[error("loading run {run}: {source}")]
    Load {
        /// The run folder.
        run: String,
        /// The cause.
        #[source]
        source: tvve_run::RunError,
    },
    /// An option is out of range.
    #[error("option --{option}: {message}")]
    Option {
        /// The option's name.
        option: String,
        /// What is wrong, with the value.
        message: String,
    },
    /// Binding or serving the socket failed.
    #[error("{what} {addr}: {source}")]
    Io {
        /// What was being done.
        what: String,
        /// The address.
        addr: String,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// The model worker thread stopped unexpectedly.
    #[error("model worker: {0}")]
    Worker(String),
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn body_names_the_field_only_when_there_is_one() {
        let e = ApiError::invalid("cameras[1].depth", "expected 4096 values, got 4095");
        assert_eq!(e.status, StatusCode::UNPROCESSABLE_ENTITY);
        assert_eq!(
            e.body(),
            serde_json::json!({"error": "expected 4096 values, got 4095", "field": "cameras[1].depth"})
        );
        let e = ApiError::new(StatusCode::SERVICE_UNAVAILABLE, "queue full");
        assert_eq!(e.body(), serde_json::json!({"error": "queue full"}));
    }
}
