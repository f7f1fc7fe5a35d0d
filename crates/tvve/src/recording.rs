//! `--rerun FILE.rrd` (eval, serve, viz): the step observer that records to a Rerun file when
//! this binary was built with the `rerun` feature, and a clear error when it was not.

use std::path::Path;

use anyhow::Result;
use tvve_model::pipeline::StepObserver;

/// A recording of every step to `path`, named `application` in the viewer.
#[cfg(feature = "rerun")]
pub fn rerun_observer(path: &Path, application: &'static str) -> Result<Box<dyn StepObserver>> {
    let recording = tvve_rerun::RerunRecording::create(path, application)?;
    eprintln!(
        "rerun: recording to {} (open it with `rerun {}`)",
        path.display(),
        path.display()
    );
    Ok(Box::new(recording))
}

/// Without the `rerun` feature: the error that says how to get it.
#[cfg(not(feature = "rerun"))]
pub fn rerun_observer(path: &Path, _application: &'static str) -> Result<Box<dyn StepObserver>> {
    anyhow::bail!(
        "--rerun {}: this tvve was built without Rerun support; rebuild with \
         `cargo build --release --features rerun` (or `cargo run --release --features rerun -- ...`)",
        path.display()
    )
}
