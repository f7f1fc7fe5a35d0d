//! The TVVE policy server for a real robot (`tvve serve`): a robot posts its RGB-D images,
//! calibration, gripper state and instruction to `POST /act` and gets the next keyframe action
//! back, with the virtual cameras the policy chose and per-stage timings.
//!
//! A request's way through (one model step at a time, see [`queue`]):
//!
//! 1. [`server`] reads the body (413 past `--max-body-mb`) and picks the encoding from its
//!    `Content-Type`: JSON ([`protocol::json`]) or the binary frame ([`protocol::binary`]);
//!    both decode into one [`protocol::ActRequest`].
//! 2. [`validate`] checks every field (4xx naming it), chooses the task ([`task`]),
//!    back-projects each camera with its OpenCV calibration ([`camera`]) and fuses the cloud,
//!    cropped to the scene bounds.
//! 3. [`queue::Policy`] runs the step on the model worker (503 when the queue is full, 504 past
//!    the timeout), and the handler replies with a [`protocol::ActReply`].
//!
//! `GET /info` describes the loaded run and the limits ([`info`], [`options`]), `GET /healthz`
//! answers `{"status": "ok"}`. It does not train, evaluate, or pick a device: the caller passes
//! the burn `Device`.
//!
//! ```no_run
//! use std::net::SocketAddr;
//! use tvve_serve::{ServeOptions, Server};
//! let addr: SocketAddr = "127.0.0.1:8080".parse().unwrap();
//! let device = burn::tensor::Device::flex();
//! let server = Server::start("runs/first".as_ref(), device, addr, ServeOptions::default())?;
//! eprintln!("listening on http://{}", server.addr());
//! server.wait()?;
//! # Ok::<(), tvve_serve::ServeError>(())
//! ```
#![warn(missing_docs)]

pub mod camera;
mod error;
pub mod info;
pub mod options;
pub mod protocol;
pub mod queue;
pub mod server;
pub mod task;
pub mod validate;

pub use error::{ApiError, ServeError};
pub use options::ServeOptions;
pub use server::Server;
