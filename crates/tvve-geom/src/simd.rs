//! Run-time AVX2 dispatch for the auto-vectorised CPU kernels of the workspace (the fused
//! softmax, layer norm and GELU of `tvve-model`): one portable binary that uses the wide vector
//! unit where the CPU has it. (Farthest point sampling, whose arg-max loop the compiler does not
//! vectorise, uses AVX2 intrinsics directly.)

/// Defines `fn $name`, which runs `$body` compiled for AVX2 + FMA when the CPU has them and
/// portably otherwise. Callees of `$body` must be `#[inline(always)]` to inherit the target
/// features. Both paths give identical results: Rust never contracts `a * b + c` into an FMA by
/// itself, so the features only widen the vectors.
#[macro_export]
macro_rules! avx2_fma_dispatched {
    ($(#[$meta:meta])* $vis:vis fn $name:ident($($arg:ident: $ty:ty),* $(,)?) $(-> $ret:ty)? $body:block) => {
        $(#[$meta])*
        $vis fn $name($($arg: $ty),*) $(-> $ret)? {
            #[inline(always)]
            fn portable($($arg: $ty),*) $(-> $ret)? $body
            #[cfg(target_arch = "x86_64")]
            #[target_feature(enable = "avx2,fma")]
            fn on_avx2($($arg: $ty),*) $(-> $ret)? {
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
