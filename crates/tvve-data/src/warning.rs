//! Warnings from reading an episode: an optional file or folder that is missing or malformed
//! (descriptions, variation number, a camera or mask folder) is reported here, naming the file,
//! what it holds and what the reader did instead, and the rest of the episode is read. Only what
//! a command truly needs (`low_dim_obs.pkl`, the images of a camera it uses) is a [`DataError`].
//!
//! [`DataError`]: crate::DataError

use std::fmt;
use std::path::PathBuf;

/// The one rule used when an episode has no usable instruction: the instruction is the task
/// folder's name with underscores as spaces (`reach_target` -> `reach target`).
pub const INSTRUCTION_FALLBACK_RULE: &str =
    "the instruction is the task folder's name with underscores as spaces";

/// The instruction [`INSTRUCTION_FALLBACK_RULE`] gives for `task`.
pub fn fallback_instruction(task: &str) -> String {
    task.replace('_', " ")
}

/// Which optional part of an episode a [`ReadWarning`] is about.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[non_exhaustive]
pub enum WarningKind {
    /// `variation_descriptions.pkl` is missing, does not decode, or is not a list of str.
    Descriptions,
    /// `variation_number.pkl` does not decode, is not an int, or disagrees with the folder.
    VariationNumber,
    /// A camera whose rgb or depth folder (or calibration) is missing; it is not used.
    Camera,
    /// A mask folder that misses frames, or a mask image that does not decode.
    Mask,
    /// An image folder of a camera RLBench does not have; it is ignored.
    UnknownFolder,
}

impl WarningKind {
    /// A short lowercase name (`descriptions`, `variation_number`, `camera`, `mask`,
    /// `unknown_folder`), as `tvve data inspect --json` prints it.
    pub fn name(self) -> &'static str {
        match self {
            WarningKind::Descriptions => "descriptions",
            WarningKind::VariationNumber => "variation_number",
            WarningKind::Camera => "camera",
            WarningKind::Mask => "mask",
            WarningKind::UnknownFolder => "unknown_folder",
        }
    }
}

/// Something optional that was missing or malformed, and what was done instead.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ReadWarning {
    /// What the warning is about.
    pub kind: WarningKind,
    /// The file or folder.
    pub path: PathBuf,
    /// What was found, e.g. `holds a pickled rlbench.backend.observation.Observation, not a
    /// list of str`.
    pub found: String,
    /// What the reader did instead, e.g. `using the instruction "reach target" (...)`.
    pub action: String,
}

impl ReadWarning {
    /// A warning about `path` of `kind`: what was `found` and the `action` taken instead.
    pub fn new(
        kind: WarningKind,
        path: impl Into<PathBuf>,
        found: impl Into<String>,
        action: impl Into<String>,
    ) -> ReadWarning {
        ReadWarning {
            kind,
            path: path.into(),
            found: found.into(),
            action: action.into(),
        }
    }
}

impl fmt::Display for ReadWarning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{}: {}; {}",
            self.path.display(),
            self.found,
            self.action
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fallback_and_display() {
        assert_eq!(fallback_instruction("reach_target"), "reach target");
        let w = ReadWarning::new(
            WarningKind::Descriptions,
            "v/variation_descriptions.pkl",
            "holds an int, not a list of str",
            "using the instruction \"x\"",
        );
        assert_eq!(
            w.to_string(),
            "v/variation_descriptions.pkl: holds an int, not a list of str; using the instruction \"x\""
        );
        assert_eq!(w.kind.name(), "descriptions");
    }
}
