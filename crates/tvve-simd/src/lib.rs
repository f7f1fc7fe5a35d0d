//! The SIMD level that tvve's hand-vectorised CPU code runs at, chosen once per process: the
//! fused kernels of `tvve-kernels`, farthest point sampling in `tvve-geom` and the renderer in
//! `tvve-render` all ask [`SimdLevel::active`], so one switch moves all of them.
//!
//! The level is the best the CPU has ([`SimdLevel::detected`]) unless the environment variable
//! `TVVE_SIMD` names one (`portable`, `avx2`, `avx512`; `auto` or unset = detected), or a test
//! chose one with [`force_level`] before the first dispatch. Every level gives the same results:
//! Rust never contracts `a * b + c` into an FMA by itself, so wider features only widen the
//! vectors; the switch exists to test and time the narrower paths on hosts that have wider ones.
//!
//! The matrix products are `gemm`'s, which chooses its own kernel at run time (AVX-512 where the
//! CPU has `avx512f`, else AVX2 + FMA) and does not follow this switch.
//!
//! [`simd_dispatched!`] defines a function whose body is compiled once per level and runs the
//! version of the active level. It has no dependencies so that crates without burn (geometry,
//! renderer) can use it.

#![warn(missing_docs)]

use std::fmt;
use std::sync::OnceLock;

/// The environment variable that chooses the level (see the crate comment).
pub const ENV_VAR: &str = "TVVE_SIMD";

/// A SIMD level, ordered from the narrowest: a level implies every level below it, so code for
/// a level runs where `SimdLevel::active() >= level`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum SimdLevel {
    /// Plain Rust, compiled for the target's baseline (SSE2 on x86-64).
    Portable,
    /// x86-64 with AVX2 and FMA (256-bit vectors of eight f32).
    Avx2,
    /// x86-64-v4: AVX-512 F, BW, DQ and VL on top of AVX2 and FMA (512-bit vectors of sixteen
    /// f32, and mask registers for the compares).
    Avx512,
}

impl SimdLevel {
    /// Every level, narrowest first.
    pub const ALL: [SimdLevel; 3] = [SimdLevel::Portable, SimdLevel::Avx2, SimdLevel::Avx512];

    /// The name `TVVE_SIMD` takes for this level.
    pub fn name(self) -> &'static str {
        match self {
            SimdLevel::Portable => "portable",
            SimdLevel::Avx2 => "avx2",
            SimdLevel::Avx512 => "avx512",
        }
    }

    /// The best level this CPU has (detected once; the standard library caches the CPUID).
    pub fn detected() -> SimdLevel {
        #[cfg(target_arch = "x86_64")]
        {
            use std::arch::is_x86_feature_detected as has;
            if has!("avx2") && has!("fma") {
                if has!("avx512f") && has!("avx512bw") && has!("avx512dq") && has!("avx512vl") {
                    return SimdLevel::Avx512;
                }
                return SimdLevel::Avx2;
            }
        }
        SimdLevel::Portable
    }

    /// The levels this CPU can run, narrowest first (what tests run every kernel at).
    pub fn available() -> Vec<SimdLevel> {
        let best = SimdLevel::detected();
        SimdLevel::ALL.into_iter().filter(|&l| l <= best).collect()
    }

    /// The level `TVVE_SIMD` asks for: the detected one if it is unset, empty or `auto`; an
    /// error if it names no level or one this CPU lacks (running a slower or different path
    /// than the one asked for would make a timing or a test claim something false).
    pub fn from_env() -> Result<SimdLevel, SimdLevelError> {
        match std::env::var(ENV_VAR) {
            Err(std::env::VarError::NotPresent) => Ok(SimdLevel::detected()),
            Err(std::env::VarError::NotUnicode(v)) => Err(SimdLevelError::Unknown {
                value: v.to_string_lossy().into_owned(),
            }),
            Ok(v) => SimdLevel::parse(&v),
        }
    }

    /// `value` as `TVVE_SIMD` reads it (see [`SimdLevel::from_env`]).
    pub fn parse(value: &str) -> Result<SimdLevel, SimdLevelError> {
        let wanted = value.trim().to_ascii_lowercase();
        if wanted.is_empty() || wanted == "auto" {
            return Ok(SimdLevel::detected());
        }
        let level = SimdLevel::ALL
            .into_iter()
            .find(|l| l.name() == wanted)
            .ok_or_else(|| SimdLevelError::Unknown {
                value: value.to_owned(),
            })?;
        if level > SimdLevel::detected() {
            return Err(SimdLevelError::Unsupported {
                level,
                detected: SimdLevel::detected(),
            });
        }
        Ok(level)
    }

    /// The level every dispatch of this process runs at, chosen on first use: the one
    /// [`force_level`] set, else [`SimdLevel::from_env`]'s. A `TVVE_SIMD` that names no level,
    /// or one this CPU lacks, is an outside value and never a crash deep inside a kernel: the
    /// level is then the detected one, with a warning on stderr naming the variable and value.
    /// Programs that should refuse it instead check [`SimdLevel::from_env`] first, as the
    /// `tvve` command line does.
    #[inline]
    pub fn active() -> SimdLevel {
        *ACTIVE.get_or_init(|| {
            SimdLevel::from_env().unwrap_or_else(|e| {
                let detected = SimdLevel::detected();
                eprintln!("warning: {e}; running at {detected}");
                detected
            })
        })
    }
}

impl fmt::Display for SimdLevel {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Why a level cannot be used.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum SimdLevelError {
    /// `TVVE_SIMD` holds no level's name.
    Unknown {
        /// The variable's value.
        value: String,
    },
    /// The level asked for needs features this CPU does not have.
    Unsupported {
        /// The level asked for.
        level: SimdLevel,
        /// The best level the CPU has.
        detected: SimdLevel,
    },
    /// [`force_level`] came after the process had chosen another level.
    AlreadyChosen {
        /// The level asked for.
        wanted: SimdLevel,
        /// The level already in use.
        active: SimdLevel,
    },
}

impl fmt::Display for SimdLevelError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let names = SimdLevel::ALL.map(SimdLevel::name).join(", ");
        match self {
            SimdLevelError::Unknown { value } => write!(
                f,
                "{ENV_VAR}={value:?} names no SIMD level (expected auto or one of: {names})"
            ),
            SimdLevelError::Unsupported { level, detected } => write!(
                f,
                "{ENV_VAR}={level} asks for a SIMD level this CPU lacks (it has up to {detected})"
            ),
            SimdLevelError::AlreadyChosen { wanted, active } => write!(
                f,
                "cannot run at SIMD level {wanted}: this process already runs at {active}"
            ),
        }
    }
}

impl std::error::Error for SimdLevelError {}

/// The level of this process, set once (first dispatch or [`force_level`]).
static ACTIVE: OnceLock<SimdLevel> = OnceLock::new();

/// Makes every later dispatch of this process run at `level`, so that a test binary can check
/// the portable path on a host that has a wider one (regardless of `TVVE_SIMD`). Call it before
/// the first dispatch; calling it again with the same level is fine (each test of a binary may
/// call it), another level is an error, and so is a level this CPU lacks.
pub fn force_level(level: SimdLevel) -> Result<(), SimdLevelError> {
    if level > SimdLevel::detected() {
        return Err(SimdLevelError::Unsupported {
            level,
            detected: SimdLevel::detected(),
        });
    }
    let active = *ACTIVE.get_or_init(|| level);
    if active == level {
        Ok(())
    } else {
        Err(SimdLevelError::AlreadyChosen {
            wanted: level,
            active,
        })
    }
}

/// For a test binary that runs at one level: makes this process run at `level` and returns
/// `true`, or, where the CPU lacks `level`, says so on stderr and returns `false` (the test then
/// passes without running). Panics if the process already runs at another level.
pub fn force_level_or_skip(level: SimdLevel) -> bool {
    if level > SimdLevel::detected() {
        eprintln!(
            "skipped: this CPU lacks SIMD level {level} (it has up to {})",
            SimdLevel::detected()
        );
        return false;
    }
    force_level(level).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(SimdLevel::active(), level, "the dispatch level");
    true
}

/// Defines a function whose body is compiled at every [`SimdLevel`] and that runs the version
/// of [`SimdLevel::active`]. Callees of the body must be `#[inline(always)]` to be compiled
/// with the level's features. The second form, `fn name / name_at(..)`, also defines
/// `unsafe fn name_at(level, ..)`, which runs the version of a given level (for tests that
/// compare the levels); the caller must make sure the CPU has that level.
///
/// Results are the same at every level: Rust never contracts `a * b + c` into an FMA by itself,
/// so the features only widen the vectors.
#[macro_export]
macro_rules! simd_dispatched {
    ($(#[$meta:meta])* $vis:vis fn $name:ident($($arg:ident: $ty:ty),* $(,)?) $(-> $ret:ty)? $body:block) => {
        $(#[$meta])*
        $vis fn $name($($arg: $ty),*) $(-> $ret)? {
            $crate::simd_dispatched! {
                fn dispatched / dispatched_at($($arg: $ty),*) $(-> $ret)? $body
            }
            dispatched($($arg),*)
        }
    };
    ($(#[$meta:meta])* $vis:vis fn $name:ident / $at:ident($($arg:ident: $ty:ty),* $(,)?) $(-> $ret:ty)? $body:block) => {
        $(#[$meta])*
        $vis fn $name($($arg: $ty),*) $(-> $ret)? {
            // SAFETY: a level is only ever active where the CPU has its features
            // (`SimdLevel::parse` and `force_level` refuse the others).
            unsafe { $at($crate::SimdLevel::active(), $($arg),*) }
        }

        /// The version of `level`, which the CPU must have.
        #[inline(always)]
        #[allow(clippy::too_many_arguments)] // the level comes on top of the body's arguments
        unsafe fn $at(level: $crate::SimdLevel, $($arg: $ty),*) $(-> $ret)? {
            #[inline(always)]
            fn portable($($arg: $ty),*) $(-> $ret)? $body
            #[cfg(target_arch = "x86_64")]
            #[target_feature(enable = "avx2,fma")]
            fn on_avx2($($arg: $ty),*) $(-> $ret)? {
                portable($($arg),*)
            }
            #[cfg(target_arch = "x86_64")]
            #[target_feature(enable = "avx2,fma,avx512f,avx512bw,avx512dq,avx512vl")]
            fn on_avx512($($arg: $ty),*) $(-> $ret)? {
                portable($($arg),*)
            }
            // SAFETY (both calls): the caller's promise that the CPU has `level`.
            match level {
                #[cfg(target_arch = "x86_64")]
                $crate::SimdLevel::Avx512 => unsafe { on_avx512($($arg),*) },
                #[cfg(target_arch = "x86_64")]
                $crate::SimdLevel::Avx2 => unsafe { on_avx2($($arg),*) },
                _ => portable($($arg),*),
            }
        }
    };
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The names round-trip, `auto` and empty mean the detected level, anything else is an
    /// error that names the variable and the value.
    #[test]
    fn parse_reads_names_auto_and_rejects_others() {
        assert_eq!(SimdLevel::parse("portable"), Ok(SimdLevel::Portable));
        assert_eq!(SimdLevel::parse(" Auto "), Ok(SimdLevel::detected()));
        assert_eq!(SimdLevel::parse(""), Ok(SimdLevel::detected()));
        let e = SimdLevel::parse("avx9").unwrap_err();
        assert_eq!(
            e,
            SimdLevelError::Unknown {
                value: "avx9".into()
            }
        );
        let message = e.to_string();
        assert!(
            message.contains("TVVE_SIMD") && message.contains("avx9"),
            "{message}"
        );
        for level in SimdLevel::available() {
            assert_eq!(SimdLevel::parse(level.name()), Ok(level));
        }
    }

    /// A level above the detected one is refused by the parser and by `force_level`.
    #[test]
    fn levels_the_cpu_lacks_are_refused() {
        for level in SimdLevel::ALL
            .into_iter()
            .filter(|&l| l > SimdLevel::detected())
        {
            let e = SimdLevel::parse(level.name()).unwrap_err();
            assert!(e.to_string().contains("TVVE_SIMD"), "{e}");
            assert!(force_level(level).is_err());
            assert!(!force_level_or_skip(level));
        }
        assert_eq!(SimdLevel::available()[0], SimdLevel::Portable);
        assert_eq!(SimdLevel::available().last(), Some(&SimdLevel::detected()));
    }

    simd_dispatched! {
        /// A dispatched sum, to check that the macro's versions agree.
        fn dispatched_sum / dispatched_sum_at(xs: &[f32]) -> f32 {
            xs.iter().sum()
        }
    }

    /// Forcing the active level again is idempotent, another level is refused, and both
    /// versions of a dispatched function agree.
    #[test]
    fn force_level_is_idempotent_and_exclusive() {
        let level = SimdLevel::active();
        assert_eq!(force_level(level), Ok(()));
        assert!(force_level_or_skip(level));
        if let Some(&other) = SimdLevel::available().iter().find(|&&l| l != level) {
            assert_eq!(
                force_level(other),
                Err(SimdLevelError::AlreadyChosen {
                    wanted: other,
                    active: level
                })
            );
        }
        let xs: Vec<f32> = (0..37).map(|i| i as f32 * 0.37).collect();
        for level in SimdLevel::available() {
            // SAFETY: `available` lists only levels this CPU has.
            let sum = unsafe { dispatched_sum_at(level, &xs) };
            assert_eq!(dispatched_sum(&xs).to_bits(), sum.to_bits(), "{level}");
        }
    }
}
