//! The one error type of the pickle module: what went wrong, and where in the input.

use std::fmt;

/// What kind of problem a [`PickleError`] reports.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum PickleErrorKind {
    /// The input ended in the middle of an opcode or before `STOP`.
    Truncated,
    /// A byte that is not a pickle opcode (or one this reader does not implement).
    UnknownOpcode,
    /// An opcode needed more stack items (or a `MARK`) than there were.
    StackUnderflow,
    /// `BINGET`/`LONG_BINGET` of a memo slot that was never written.
    MemoMiss,
    /// Valid pickle, but a feature this reader rejects (object arrays, persistent ids,
    /// out-of-band buffers, float16, protocol > 5, huge integers...).
    Unsupported,
    /// An opcode's operands have the wrong types or values.
    Invalid,
    /// The value nests deeper than the reader allows (or refers to itself).
    TooDeep,
    /// The decoded value would be far larger than the input (shared references expanded).
    TooLarge,
    /// An array's shape, item size and byte length do not agree.
    SizeMismatch,
}

impl PickleErrorKind {
    fn describe(self) -> &'static str {
        match self {
            Self::Truncated => "truncated input",
            Self::UnknownOpcode => "unknown opcode",
            Self::StackUnderflow => "stack underflow",
            Self::MemoMiss => "memo miss",
            Self::Unsupported => "unsupported",
            Self::Invalid => "invalid operands",
            Self::TooDeep => "nesting too deep",
            Self::TooLarge => "value too large",
            Self::SizeMismatch => "size mismatch",
        }
    }
}

/// An error reading a pickle or building an [`NdArray`](super::NdArray).
///
/// Reader errors carry the byte offset of the opcode being executed and the opcode itself;
/// errors from building arrays in memory carry neither.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub struct PickleError {
    /// What kind of problem this is.
    pub kind: PickleErrorKind,
    /// Byte offset (from the start of the input) of the opcode that failed.
    pub offset: Option<usize>,
    /// The opcode that failed, when there was one.
    pub opcode: Option<u8>,
    /// Human-readable details.
    pub detail: String,
}

impl PickleError {
    /// An error with no position (e.g. from [`NdArray`](super::NdArray) constructors).
    pub fn new(kind: PickleErrorKind, detail: impl Into<String>) -> Self {
        Self {
            kind,
            offset: None,
            opcode: None,
            detail: detail.into(),
        }
    }

    /// The same error, located at `offset` while executing `opcode`.
    pub(crate) fn at(mut self, offset: usize, opcode: Option<u8>) -> Self {
        self.offset = Some(offset);
        self.opcode = opcode;
        self
    }
}

impl fmt::Display for PickleError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "pickle: {}", self.kind.describe())?;
        if let Some(offset) = self.offset {
            write!(f, " at byte {offset}")?;
        }
        if let Some(op) = self.opcode {
            if op.is_ascii_graphic() {
                write!(f, " (opcode 0x{op:02x} '{}')", op as char)?;
            } else {
                write!(f, " (opcode 0x{op:02x})")?;
            }
        }
        if !self.detail.is_empty() {
            write!(f, ": {}", self.detail)?;
        }
        Ok(())
    }
}
