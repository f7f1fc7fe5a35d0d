//! Where a model step runs: on a thread of rayon's pool, so that the kernels' parallel loops
//! start from inside the pool. Called from outside it (the program's main thread), every
//! `par_iter` and threaded `gemm` of a step is injected into the pool's queue and the caller
//! sleeps until a worker has run it, which costs a wake-up on each side per kernel; a step
//! runs thousands of kernels. From a worker, the caller takes its share of the loop itself
//! and the other threads steal the rest. `tvve bench model --configs small`, three interleaved
//! pairs: min 43.0-45.0 -> 39.7-40.9 ms; `tvve bench train` did not change beyond its noise.

/// Runs `f` on a thread of rayon's current pool (in place when already on one) and returns its
/// result.
pub fn on_compute_pool<R: Send>(f: impl FnOnce() -> R + Send) -> R {
    rayon::scope(|_| f())
}
