//! The pipelines above simulation, training and evaluation that the `tvve` command line calls
//! and tests can call too: [`demos`] (expert demonstrations from the built-in simulator, as
//! `tvve sim gen` writes them) and [`quickstart`] (demos -> the three training stages ->
//! closed-loop evaluation -> report, `tvve quickstart`). Training alone is tvve-train's
//! pipeline (`tvve_train::pipeline`). Progress goes to callbacks; nothing here draws bars,
//! parses flags or picks a device.

#![warn(missing_docs)]

pub mod demos;
mod error;
pub mod quickstart;

pub use error::PipelineError;
