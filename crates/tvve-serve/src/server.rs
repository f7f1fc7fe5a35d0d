//! The HTTP server: routes (`POST /act`, `GET /info`, `GET /healthz`), the `/act` handler (body
//! size limit, decoding and validation on a blocking thread, the queue, the timeout) and the
//! [`Server`] handle that starts it on its own tokio runtime and stops it.

use std::net::SocketAddr;
use std::path::Path;
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::Instant;

use axum::body::Body;
use axum::extract::State;
use axum::http::header::{CONTENT_LENGTH, CONTENT_TYPE};
use axum::http::{HeaderMap, Method, StatusCode, Uri};
use axum::response::{IntoResponse, Response};
use axum::routing::{get, post};
use axum::{Json, Router};
use burn::tensor::Device;
use http_body_util::{BodyExt, LengthLimitError, Limited};
use tokio::sync::oneshot;
use tvve_model::pipeline::StepObserver;

use crate::info::info_document;
use crate::options::ServeOptions;
use crate::protocol::reply::{view_params, virtual_cameras};
use crate::protocol::{ActReply, Encoding, TimingsMs};
use crate::queue::Policy;
use crate::validate::{RequestRules, prepare};
use crate::{ApiError, ServeError};

struct AppState {
    policy: Policy,
    rules: RequestRules,
    options: ServeOptions,
    info: serde_json::Value,
}

/// A running server.
pub struct Server {
    addr: SocketAddr,
    shutdown: Option<oneshot::Sender<()>>,
    thread: Option<JoinHandle<Result<(), ServeError>>>,
}

impl Server {
    /// Loads `run` on `device` (on the model worker), binds `addr` and starts serving; returns
    /// once requests are accepted. Port 0 picks a free port ([`Server::addr`] tells which).
    pub fn start(
        run: &Path,
        device: Device,
        addr: SocketAddr,
        options: ServeOptions,
    ) -> Result<Server, ServeError> {
        Server::start_observed(run, device, addr, options, None)
    }

    /// [`Server::start`] with `observer` seeing every model step (e.g. a Rerun recording,
    /// finished when the server stops).
    pub fn start_observed(
        run: &Path,
        device: Device,
        addr: SocketAddr,
        options: ServeOptions,
        observer: Option<Box<dyn StepObserver>>,
    ) -> Result<Server, ServeError> {
        if options.timeout.is_zero() {
            return Err(ServeError::Option {
                option: "timeout-s".into(),
                message: "must be > 0".into(),
            });
        }
        if options.max_body_bytes == 0 {
            return Err(ServeError::Option {
                option: "max-body-mb".into(),
                message: "must be > 0".into(),
            });
        }
        let io = move |what: &str| {
            let what = what.to_string();
            move |source| ServeError::Io {
                what,
                addr: addr.to_string(),
                source,
            }
        };
        let policy = Policy::spawn(run, device, options.queue, observer)?;
        let listener = std::net::TcpListener::bind(addr).map_err(io("binding"))?;
        listener.set_nonblocking(true).map_err(io("configuring"))?;
        let local = listener
            .local_addr()
            .map_err(io("reading the address of"))?;
        let state = Arc::new(AppState {
            info: info_document(policy.info(), &options),
            rules: RequestRules {
                tasks: policy.info().tasks.clone(),
                bounds: options.bounds,
                cameras: options.cameras.clone(),
            },
            policy,
            options,
        });
        // Two threads accept and parse; decoding and fusion run on (at most four) blocking
        // threads; the model has its own thread.
        let runtime = tokio::runtime::Builder::new_multi_thread()
            .worker_threads(2)
            .max_blocking_threads(4)
            .thread_name("tvve-serve")
            .enable_all()
            .build()
            .map_err(io("starting the runtime for"))?;
        let (shutdown, stop) = oneshot::channel::<()>();
        let thread = std::thread::Builder::new()
            .name("tvve-serve-main".into())
            .spawn(move || {
                runtime.block_on(async move {
                    let listener =
                        tokio::net::TcpListener::from_std(listener).map_err(io("listening on"))?;
                    axum::serve(listener, router(state))
                        .with_graceful_shutdown(async {
                            let _ = stop.await;
                        })
                        .await
                        .map_err(io("serving"))
                })
            })
            .map_err(|e| ServeError::Worker(format!("cannot start the server thread: {e}")))?;
        Ok(Server {
            addr: local,
            shutdown: Some(shutdown),
            thread: Some(thread),
        })
    }

    /// The address it listens on.
    pub fn addr(&self) -> SocketAddr {
        self.addr
    }

    /// Blocks until the server stops (it only stops on an error or [`Server::stop`]).
    pub fn wait(mut self) -> Result<(), ServeError> {
        self.join()
    }

    /// Stops accepting, lets the requests in progress finish, and waits for the end.
    pub fn stop(mut self) -> Result<(), ServeError> {
        self.shutdown.take().map(|s| s.send(()));
        self.join()
    }

    fn join(&mut self) -> Result<(), ServeError> {
        match self.thread.take().map(JoinHandle::join) {
            Some(Ok(result)) => result,
            Some(Err(_)) => Err(ServeError::Worker("the server thread panicked".into())),
            None => Ok(()),
        }
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        self.shutdown.take().map(|s| s.send(()));
        let _ = self.join();
    }
}

fn router(state: Arc<AppState>) -> Router {
    Router::new()
        .route("/act", post(act))
        .route("/info", get(info))
        .route("/healthz", get(healthz))
        .fallback(not_found)
        .with_state(state)
}

async fn healthz() -> Json<serde_json::Value> {
    Json(serde_json::json!({ "status": "ok" }))
}

async fn info(State(state): State<Arc<AppState>>) -> Json<serde_json::Value> {
    Json(state.info.clone())
}

async fn not_found(method: Method, uri: Uri) -> ApiError {
    ApiError::new(
        StatusCode::NOT_FOUND,
        format!("no route {method} {uri}; this server has POST /act, GET /info, GET /healthz"),
    )
}

async fn act(State(state): State<Arc<AppState>>, headers: HeaderMap, body: Body) -> Response {
    let arrived = Instant::now();
    match answer(&state, &headers, body, arrived).await {
        Ok(reply) => Json(reply).into_response(),
        Err(e) => e.into_response(),
    }
}

async fn answer(
    state: &Arc<AppState>,
    headers: &HeaderMap,
    body: Body,
    arrived: Instant,
) -> Result<ActReply, ApiError> {
    let content_type = match headers.get(CONTENT_TYPE) {
        Some(v) => Some(v.to_str().map_err(|_| {
            ApiError::malformed(Some("Content-Type".into()), "not a text header value")
        })?),
        None => None,
    };
    let encoding = Encoding::from_content_type(content_type)?;
    let bytes = read_body(headers, body, state.options.max_body_bytes).await?;

    let shared = state.clone();
    let (prepared, point_cloud_ms) = tokio::task::spawn_blocking(move || {
        let t = Instant::now();
        let request = encoding.decode(&bytes)?;
        prepare(request, &shared.rules).map(|p| (p, ms_since(t)))
    })
    .await
    .map_err(|e| {
        ApiError::new(
            StatusCode::INTERNAL_SERVER_ERROR,
            format!("decoding failed: {e}"),
        )
    })??;

    let points = prepared.cloud.len();
    let task = prepared.task.clone();
    let cameras_used = prepared.cameras_used.clone();
    let deadline = arrived + state.options.timeout;
    let result = state.policy.submit(prepared, deadline)?;
    let timed_out = || {
        ApiError::new(
            StatusCode::GATEWAY_TIMEOUT,
            format!(
                "no action within the server's timeout of {} s (queue wait and model step); \
                 the request was dropped",
                state.options.timeout.as_secs_f64()
            ),
        )
    };
    let done = match tokio::time::timeout_at(deadline.into(), result).await {
        Ok(Ok(done)) => done?,
        // The worker drops a request whose deadline passed while it waited.
        Ok(Err(_)) if Instant::now() >= deadline => return Err(timed_out()),
        Ok(Err(_)) => {
            return Err(ApiError::new(
                StatusCode::SERVICE_UNAVAILABLE,
                "the model worker stopped before this request's turn",
            ));
        }
        Err(_) => return Err(timed_out()),
    };
    let action = &done.action;
    Ok(ActReply {
        action: action.to_vector(),
        task: task.name,
        task_inferred: task.inferred,
        cameras_used,
        points,
        virtual_cameras: virtual_cameras(action),
        view_params: view_params(action),
        timings_ms: TimingsMs::new(
            &action.timings,
            point_cloud_ms,
            done.queue_wait_ms,
            ms_since(arrived),
        ),
    })
}

/// The body, at most `limit` bytes: a larger `Content-Length` is refused before reading.
async fn read_body(
    headers: &HeaderMap,
    body: Body,
    limit: usize,
) -> Result<axum::body::Bytes, ApiError> {
    let too_large = |got: String| ApiError {
        status: StatusCode::PAYLOAD_TOO_LARGE,
        message: format!(
            "the body ({got}) is over this server's limit of {limit} bytes (--max-body-mb)"
        ),
        field: Some("body".into()),
    };
    let declared = headers
        .get(CONTENT_LENGTH)
        .and_then(|v| v.to_str().ok())
        .and_then(|v| v.parse::<u64>().ok());
    if let Some(n) = declared.filter(|&n| n > limit as u64) {
        return Err(too_large(format!("{n} bytes")));
    }
    match Limited::new(body, limit).collect().await {
        Ok(collected) => Ok(collected.to_bytes()),
        Err(e) if e.downcast_ref::<LengthLimitError>().is_some() => {
            Err(too_large("chunked, longer".into()))
        }
        Err(e) => Err(ApiError::malformed(
            Some("body".into()),
            format!("reading the body failed: {e}"),
        )),
    }
}

fn ms_since(t: Instant) -> f64 {
    t.elapsed().as_secs_f64() * 1e3
}
