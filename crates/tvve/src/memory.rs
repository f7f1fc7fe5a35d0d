//! How the process's allocator treats large buffers. A training step allocates and frees
//! tensors of tens of megabytes (the attention scores of one `small` layer at batch 8 are ~47
//! MB); glibc serves every allocation above its mmap threshold (at most 32 MiB) with a fresh
//! `mmap`, so each step page-faults and zeroes those buffers again: 13-20 % of a training
//! step's CPU time in `perf` (benches/profile/train_ops.sh). Keeping them in the heap instead
//! lets the next step reuse them. The resident size stays at the peak of a step rather than
//! falling between steps, which is what a training or serving process wants anyway.

/// glibc's `mallopt` parameters (malloc.h).
#[cfg(all(target_os = "linux", target_env = "gnu"))]
mod glibc {
    pub const M_TRIM_THRESHOLD: i32 = -1;
    pub const M_MMAP_MAX: i32 = -4;
    unsafe extern "C" {
        pub fn mallopt(param: i32, value: i32) -> i32;
    }
}

/// Serves large allocations from the heap and keeps freed memory for reuse, unless
/// `TVVE_MALLOC=system` asks for the allocator's defaults. Call first thing in `main`, before
/// other threads exist. Returns whether the settings were applied (only on glibc).
pub fn keep_large_buffers() -> bool {
    if std::env::var("TVVE_MALLOC").is_ok_and(|v| v == "system") {
        return false;
    }
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    {
        // SAFETY: mallopt only changes allocator parameters; it is called before any thread
        // other than the main one exists.
        unsafe {
            glibc::mallopt(glibc::M_MMAP_MAX, 0) == 1
                && glibc::mallopt(glibc::M_TRIM_THRESHOLD, i32::MAX) == 1
        }
    }
    #[cfg(not(all(target_os = "linux", target_env = "gnu")))]
    {
        false
    }
}
