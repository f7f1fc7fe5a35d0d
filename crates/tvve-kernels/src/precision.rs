//! The precision of the linear layers' forward on the CPU: f32 (the default, and always in
//! training) or bf16 ([`super::linear_bf16`]) for closed-loop evaluation and serving, chosen
//! once per process by the command that runs inference (`tvve eval --precision bf16`).

use std::fmt;
use std::sync::atomic::{AtomicU8, Ordering};

/// How the linear layers' forward multiplies.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum InferencePrecision {
    /// f32 operands and sums (the reference; training's only precision).
    #[default]
    F32,
    /// bf16 operands, f32 sums (AVX-512 BF16 only), for inference alone.
    Bf16,
}

impl InferencePrecision {
    /// The name the command line uses (`f32`, `bf16`).
    pub fn name(self) -> &'static str {
        match self {
            InferencePrecision::F32 => "f32",
            InferencePrecision::Bf16 => "bf16",
        }
    }

    /// The precision a command line names; an error naming the value otherwise.
    pub fn parse(value: &str) -> Result<Self, PrecisionError> {
        match value.trim().to_ascii_lowercase().as_str() {
            "f32" | "fp32" => Ok(InferencePrecision::F32),
            "bf16" => Ok(InferencePrecision::Bf16),
            _ => Err(PrecisionError::Unknown(value.to_owned())),
        }
    }

    /// The precision in use (f32 unless [`set_inference_precision`] chose another).
    pub fn active() -> Self {
        match ACTIVE.load(Ordering::Relaxed) {
            1 => InferencePrecision::Bf16,
            _ => InferencePrecision::F32,
        }
    }
}

impl fmt::Display for InferencePrecision {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Why a precision cannot be used.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum PrecisionError {
    /// The value names no precision.
    Unknown(String),
    /// bf16 needs AVX-512 BF16, which this CPU lacks.
    Unsupported,
}

impl fmt::Display for PrecisionError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PrecisionError::Unknown(v) => {
                write!(f, "precision {v:?} is not one of f32, bf16")
            }
            PrecisionError::Unsupported => f.write_str(
                "precision bf16 needs a CPU with AVX-512 BF16 (avx512bf16), which this one lacks",
            ),
        }
    }
}

impl std::error::Error for PrecisionError {}

/// 0 = f32, 1 = bf16.
static ACTIVE: AtomicU8 = AtomicU8::new(0);

/// Makes every later linear-layer forward of this process run at `precision` on the CPU
/// backend. For inference only: a training step under it would take bf16 forwards with f32
/// gradients, so no training command calls it.
pub fn set_inference_precision(precision: InferencePrecision) -> Result<(), PrecisionError> {
    if precision == InferencePrecision::Bf16 && !super::linear_bf16::supported() {
        return Err(PrecisionError::Unsupported);
    }
    let code = match precision {
        InferencePrecision::F32 => 0,
        InferencePrecision::Bf16 => 1,
    };
    ACTIVE.store(code, Ordering::Relaxed);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_bad_values_are_named() {
        for p in [InferencePrecision::F32, InferencePrecision::Bf16] {
            assert_eq!(InferencePrecision::parse(p.name()), Ok(p));
        }
        let e = InferencePrecision::parse("int3").unwrap_err();
        assert!(e.to_string().contains("int3"), "{e}");
        assert_eq!(InferencePrecision::active(), InferencePrecision::F32);
    }
}
