//! `tvve serve`: the policy server for a real robot (tvve-serve) over a trained run folder.
//! Flags and glue only: parse, build `ServeOptions`, pick the device, start, wait.

use std::net::SocketAddr;
use std::path::PathBuf;
use std::time::Duration;

use anyhow::{Context, Result, bail};
use clap::Args;
use tvve_geom::{PointCloud, SceneBounds};
use tvve_serve::{ServeOptions, Server};

/// `tvve serve` flags.
#[derive(Debug, Clone, Args)]
pub struct ServeArgs {
    /// Run folder written by `tvve train` (config.toml, vocabulary.json, tasks.json,
    /// checkpoints/latest).
    #[arg(long)]
    pub run: PathBuf,
    /// Address to listen on (port 0 picks a free one; the address is printed on stderr).
    #[arg(long, default_value = "127.0.0.1:8080")]
    pub addr: SocketAddr,
    /// Scene bounds `x0,y0,z0,x1,y1,z1` in the world frame (metres), or `rlbench`.
    #[arg(long, default_value = "rlbench", allow_hyphen_values = true)]
    pub bounds: String,
    /// Fuse only these request cameras (comma-separated names); the others are ignored.
    /// Default: every camera of the request.
    #[arg(long, value_delimiter = ',')]
    pub cameras: Option<Vec<String>>,
    /// Requests that may wait while one runs; more are answered 503 at once.
    #[arg(long, default_value_t = 8)]
    pub queue: usize,
    /// Seconds from a request's arrival to its reply; past it the answer is 504.
    #[arg(long, default_value_t = 30.0, allow_negative_numbers = true)]
    pub timeout_s: f64,
    /// Largest request body in MiB; larger ones are answered 413.
    #[arg(long, default_value_t = 64.0, allow_negative_numbers = true)]
    pub max_body_mb: f64,
    /// Record every step to a Rerun file: the fused cloud, both stages' camera frusta with
    /// their views and heatmaps, and the action, one `episode` per request (needs a build
    /// with `--features rerun`; open it with `rerun FILE.rrd`).
    #[arg(long, value_name = "FILE.rrd")]
    pub rerun: Option<PathBuf>,
    #[command(flatten)]
    pub device: crate::compute::DeviceArg,
    #[command(flatten)]
    pub precision: crate::compute::PrecisionArg,
}

/// Runs the server until it fails or the process is stopped.
pub fn run(args: &ServeArgs) -> Result<()> {
    let options = options(args)?;
    args.precision.apply(&args.device)?;
    let device = args.device.burn_device()?;
    eprintln!("loading {} ...", args.run.display());
    let observer = match &args.rerun {
        Some(path) => Some(crate::recording::rerun_observer(path, "tvve serve")?),
        None => None,
    };
    let server = Server::start_observed(&args.run, device, args.addr, options, observer)
        .with_context(|| format!("tvve serve --run {}", args.run.display()))?;
    eprintln!(
        "listening on http://{} (POST /act, GET /info, GET /healthz)",
        server.addr()
    );
    server.wait().context("serving")
}

fn options(args: &ServeArgs) -> Result<ServeOptions> {
    if args.bounds.trim() == "fit" {
        bail!("--bounds fit needs a cloud; give x0,y0,z0,x1,y1,z1 or `rlbench`");
    }
    let bounds: SceneBounds =
        crate::view_spec::parse_bounds(&args.bounds, &PointCloud::with_capacity(0))?;
    if !(args.timeout_s.is_finite() && args.timeout_s > 0.0) {
        bail!(
            "--timeout-s must be a positive number of seconds, got {}",
            args.timeout_s
        );
    }
    if !(args.max_body_mb.is_finite() && args.max_body_mb > 0.0) {
        bail!(
            "--max-body-mb must be a positive number, got {}",
            args.max_body_mb
        );
    }
    if args.queue == 0 {
        bail!("--queue must be at least 1");
    }
    let cameras = args.cameras.as_ref().map(|names| {
        names
            .iter()
            .map(|n| n.trim().to_string())
            .filter(|n| !n.is_empty())
            .collect::<Vec<_>>()
    });
    if cameras.as_ref().is_some_and(Vec::is_empty) {
        bail!("--cameras names no camera");
    }
    Ok(ServeOptions {
        bounds,
        cameras,
        queue: args.queue,
        timeout: Duration::from_secs_f64(args.timeout_s),
        max_body_bytes: (args.max_body_mb * (1 << 20) as f64) as usize,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(Parser)]
    struct Cli {
        #[command(flatten)]
        serve: ServeArgs,
    }

    fn parse(args: &[&str]) -> Result<ServeOptions> {
        let cli = Cli::try_parse_from(std::iter::once("serve").chain(args.iter().copied()))?;
        options(&cli.serve)
    }

    #[test]
    fn flags_become_options() {
        let o = parse(&["--run", "r"]).unwrap();
        assert_eq!(o, ServeOptions::default());
        let o = parse(&[
            "--run",
            "r",
            "--bounds",
            "-1,-1,0,1,1,2",
            "--cameras",
            "front,wrist",
            "--queue",
            "2",
            "--timeout-s",
            "0.5",
            "--max-body-mb",
            "1",
        ])
        .unwrap();
        assert_eq!(o.bounds.min(), [-1.0, -1.0, 0.0]);
        assert_eq!(
            o.cameras,
            Some(vec!["front".to_string(), "wrist".to_string()])
        );
        assert_eq!(
            (o.queue, o.timeout, o.max_body_bytes),
            (2, Duration::from_millis(500), 1 << 20)
        );
    }

    #[test]
    fn bad_flags_are_named() {
        for (args, needle) in [
            (vec!["--bounds", "fit"], "--bounds fit"),
            (vec!["--bounds", "1,2,3"], "--bounds"),
            (vec!["--timeout-s", "0"], "--timeout-s"),
            (vec!["--max-body-mb", "-1"], "--max-body-mb"),
            (vec!["--queue", "0"], "--queue"),
        ] {
            let mut all = vec!["--run", "r"];
            all.extend(args);
            let e = parse(&all).unwrap_err();
            assert!(format!("{e:#}").contains(needle), "{e:#}");
        }
    }
}
