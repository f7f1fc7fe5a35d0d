//! How the server runs: the scene bounds, the cameras it fuses, its queue, timeout and body
//! limit ([`ServeOptions`]), read by the server and reported by `GET /info`.

use std::time::Duration;

use tvve_geom::SceneBounds;

/// How the server runs.
#[derive(Debug, Clone, PartialEq)]
pub struct ServeOptions {
    /// Scene bounds the fused cloud is cropped to (world frame, metres).
    pub bounds: SceneBounds,
    /// If set, only these request cameras are fused.
    pub cameras: Option<Vec<String>>,
    /// Requests that may wait while one runs; more are answered 503 at once.
    pub queue: usize,
    /// From a request's arrival to its reply; past it the answer is 504.
    pub timeout: Duration,
    /// Largest request body; larger ones are answered 413.
    pub max_body_bytes: usize,
}

impl Default for ServeOptions {
    fn default() -> Self {
        ServeOptions {
            bounds: SceneBounds::RLBENCH,
            cameras: None,
            queue: 8,
            timeout: Duration::from_secs(30),
            max_body_bytes: 64 << 20,
        }
    }
}
