//! `tvve`: the command line over the tvve libraries. Flags and glue only; the work lives in the
//! library crates (`tvve-geom`, `tvve-render`, ...), which never see clap types.

mod cli;
mod commands;
mod compute;
mod memory;
mod png_out;
mod recording;
mod view_spec;

use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    memory::keep_large_buffers();
    let cli = cli::Cli::parse();
    // A bad TVVE_SIMD is refused here, before any kernel runs, rather than warned about there.
    if let Err(e) = tvve_simd::SimdLevel::from_env() {
        eprintln!("tvve: error: {e}");
        return ExitCode::from(2);
    }
    match cli.command.run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(err) => {
            // A closed pipe (`tvve ... | head`) is not a failure.
            if err.chain().any(|e| {
                e.downcast_ref::<std::io::Error>()
                    .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe)
            }) {
                return ExitCode::SUCCESS;
            }
            eprintln!("tvve: error: {err:#}");
            ExitCode::from(2)
        }
    }
}
