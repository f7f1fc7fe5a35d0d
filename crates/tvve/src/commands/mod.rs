//! One module per command: its clap arguments beside the function that runs it; the benchmarks
//! together under `bench/`.

pub mod bench;
pub mod data;
pub mod eval;
pub mod eval_merge;
pub mod eval_output;
pub mod plot;
pub mod quickstart;
pub mod render;
pub mod runs;
pub mod serve;
pub mod sim;
pub mod train;
pub mod viz;
