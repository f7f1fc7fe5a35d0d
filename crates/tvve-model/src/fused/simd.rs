//! What the fused CPU kernels share: run-time AVX2 dispatch and reductions written with
//! independent accumulators so that they vectorise.

/// Runs `$body` compiled for AVX2 + FMA when the CPU has them, portably otherwise (the same
/// dispatch as `tvve-render`'s; the results of both paths are identical because Rust never
/// contracts `a * b + c` into an FMA by itself).
macro_rules! dispatched {
    ($(#[$meta:meta])* fn $name:ident($($arg:ident: $ty:ty),* $(,)?) $body:block) => {
        $(#[$meta])*
        fn $name($($arg: $ty),*) {
            #[inline(always)]
            fn portable($($arg: $ty),*) $body
            #[cfg(target_arch = "x86_64")]
            #[target_feature(enable = "avx2,fma")]
            fn on_avx2($($arg: $ty),*) {
                portable($($arg),*)
            }
            #[cfg(target_arch = "x86_64")]
            if std::arch::is_x86_feature_detected!("avx2")
                && std::arch::is_x86_feature_detected!("fma")
            {
                // SAFETY: the CPU supports AVX2 and FMA, checked just above.
                return unsafe { on_avx2($($arg),*) };
            }
            portable($($arg),*)
        }
    };
}

/// Lanes of the hand-unrolled reductions (one AVX register of f32).
pub const LANES: usize = 8;

/// `max` over a slice with `LANES` independent accumulators, so that it vectorises.
#[inline(always)]
pub fn max_of(xs: &[f32]) -> f32 {
    let mut acc = [f32::NEG_INFINITY; LANES];
    let chunks = xs.chunks_exact(LANES);
    let tail = chunks.remainder();
    for c in chunks {
        for j in 0..LANES {
            acc[j] = if c[j] > acc[j] { c[j] } else { acc[j] };
        }
    }
    let mut m = tail
        .iter()
        .fold(f32::NEG_INFINITY, |m, &x| if x > m { x } else { m });
    for a in acc {
        m = if a > m { a } else { m };
    }
    m
}

/// `sum` with `LANES` accumulators.
#[inline(always)]
pub fn sum_of(xs: &[f32]) -> f32 {
    let mut acc = [0.0f32; LANES];
    let chunks = xs.chunks_exact(LANES);
    let tail: f32 = chunks.remainder().iter().sum();
    for c in chunks {
        for j in 0..LANES {
            acc[j] += c[j];
        }
    }
    acc.iter().sum::<f32>() + tail
}

pub(crate) use dispatched;
