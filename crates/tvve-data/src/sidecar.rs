//! The optional sidecar files of an episode, read tolerantly: `variation_descriptions.pkl` (in
//! the episode folder, PerAct's layout, or in the variation folder two levels up, stock RLBench)
//! and `variation_number.pkl`. Whatever is wrong with them becomes a [`ReadWarning`], never an
//! error: a missing or unusable descriptions file falls back to [`INSTRUCTION_FALLBACK_RULE`].
//!
//! Seen in the wild: RLBench's own test assets hold a pickled `Observation` in
//! `variation_descriptions.pkl`, which used to make every command refuse the episode.

use std::path::{Path, PathBuf};

use crate::pickle::Value;
use crate::pickle_file::read_pickle_file;
use crate::warning::{INSTRUCTION_FALLBACK_RULE, ReadWarning, WarningKind, fallback_instruction};

/// What the descriptions of an episode came to.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Descriptions {
    /// The instructions (the fallback one when none was usable).
    pub texts: Vec<String>,
    /// True when `texts` is the fallback.
    pub fallback: bool,
}

/// How a pickled value reads in a warning: `a pickled rlbench.backend.observation.Observation`,
/// `an int`, `a list`.
pub(crate) fn describe(v: &Value) -> String {
    match v {
        Value::Object { module, name, .. } => format!("a pickled {module}.{name}"),
        Value::Global { module, name } => format!("a reference to {module}.{name}"),
        Value::Int(_) | Value::Array(_) => format!("an {}", v.type_name()),
        Value::None => "None".to_string(),
        other => format!("a {}", other.type_name()),
    }
}

/// The episode's descriptions, with warnings for anything unusable; `task` feeds the fallback.
pub(crate) fn read_descriptions(
    dir: &Path,
    task: &str,
    warnings: &mut Vec<ReadWarning>,
) -> Descriptions {
    let here = dir.join("variation_descriptions.pkl");
    let candidates = [here.clone(), dir.join("../../variation_descriptions.pkl")];
    let fallback = |found: String, path: PathBuf, warnings: &mut Vec<ReadWarning>| {
        let text = fallback_instruction(task);
        warnings.push(ReadWarning::new(
            WarningKind::Descriptions,
            path,
            found,
            format!("using the instruction \"{text}\" ({INSTRUCTION_FALLBACK_RULE})"),
        ));
        Descriptions {
            texts: vec![text],
            fallback: true,
        }
    };
    let Some(path) = candidates.into_iter().find(|p| p.is_file()) else {
        return fallback(
            "missing (neither in the episode folder nor in its variation folder)".into(),
            here,
            warnings,
        );
    };
    let value = match read_pickle_file(&path) {
        Ok(v) => v,
        Err(e) => {
            let found = match e {
                crate::DataError::Pickle { source, .. } => format!("does not decode ({source})"),
                other => format!("cannot be read ({other})"),
            };
            return fallback(found, path, warnings);
        }
    };
    let items = match &value {
        Value::List(items) | Value::Tuple(items) => items,
        Value::Str(s) if !s.trim().is_empty() => {
            warnings.push(ReadWarning::new(
                WarningKind::Descriptions,
                &path,
                "holds a str, not a list of str",
                "using it as the one instruction",
            ));
            return Descriptions {
                texts: vec![s.clone()],
                fallback: false,
            };
        }
        other => {
            return fallback(
                format!("holds {}, not a list of str", describe(other)),
                path,
                warnings,
            );
        }
    };
    let texts: Vec<String> = items
        .iter()
        .filter_map(Value::as_str)
        .filter(|s| !s.trim().is_empty())
        .map(str::to_string)
        .collect();
    if texts.is_empty() {
        let found = if items.is_empty() {
            "holds an empty list".to_string()
        } else {
            format!(
                "holds a list of {} item(s) without a non-empty str (first: {})",
                items.len(),
                describe(&items[0])
            )
        };
        return fallback(found, path, warnings);
    }
    let first_bad = items
        .iter()
        .enumerate()
        .find(|(_, v)| v.as_str().is_none_or(|s| s.trim().is_empty()));
    if let Some((i, bad)) = first_bad {
        warnings.push(ReadWarning::new(
            WarningKind::Descriptions,
            &path,
            format!(
                "{} of its {} items are not non-empty str (item {i} is {})",
                items.len() - texts.len(),
                items.len(),
                describe(bad)
            ),
            format!("using the other {}", texts.len()),
        ));
    }
    Descriptions {
        texts,
        fallback: false,
    }
}

/// The variation: `variation_number.pkl`, else the Demo's `variation_number`, else the
/// `variationV` folder's. A file that is unusable or disagrees with the folder is a warning.
pub(crate) fn read_variation(
    dir: &Path,
    from_demo: Option<i64>,
    from_folder: Option<usize>,
    warnings: &mut Vec<ReadWarning>,
) -> Option<i64> {
    let path = dir.join("variation_number.pkl");
    let others = from_demo.or(from_folder.and_then(|v| i64::try_from(v).ok()));
    let using = || match others {
        Some(v) => format!("using variation {v} from the demo or the variation folder"),
        None => "the variation is unknown".to_string(),
    };
    if !path.is_file() {
        return others;
    }
    let found = match read_pickle_file(&path) {
        Ok(v) => match v.as_i64() {
            Some(n) => {
                if let Some(f) = from_folder.filter(|&f| i64::try_from(f) != Ok(n)) {
                    warnings.push(ReadWarning::new(
                        WarningKind::VariationNumber,
                        &path,
                        format!("holds {n}, but the folder is variation{f}"),
                        format!("using {n}"),
                    ));
                }
                return Some(n);
            }
            None => format!("holds {}, not an int", describe(&v)),
        },
        Err(crate::DataError::Pickle { source, .. }) => format!("does not decode ({source})"),
        Err(other) => format!("cannot be read ({other})"),
    };
    warnings.push(ReadWarning::new(
        WarningKind::VariationNumber,
        &path,
        found,
        using(),
    ));
    others
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pickle::write_pickle;

    fn dir_with(name: &str, files: &[(&str, Vec<u8>)]) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("tvve-sidecar-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        for (f, bytes) in files {
            std::fs::write(dir.join(f), bytes).unwrap();
        }
        dir
    }

    fn descriptions(name: &str, value: Option<Vec<u8>>) -> (Descriptions, Vec<ReadWarning>) {
        let files: Vec<(&str, Vec<u8>)> = value
            .into_iter()
            .map(|b| ("variation_descriptions.pkl", b))
            .collect();
        let dir = dir_with(name, &files);
        let mut w = Vec::new();
        let d = read_descriptions(&dir, "reach_target", &mut w);
        std::fs::remove_dir_all(&dir).unwrap();
        (d, w)
    }

    #[test]
    fn descriptions_fall_back_to_the_task_name() {
        let strs = |v: &[&str]| Value::List(v.iter().map(|s| Value::Str(s.to_string())).collect());
        let (d, w) = descriptions("ok", Some(write_pickle(&strs(&["reach the red target"]))));
        assert_eq!(
            (d.texts, d.fallback, w.len()),
            (vec!["reach the red target".to_string()], false, 0)
        );

        let obs = Value::object("rlbench.backend.observation", "Observation", vec![]);
        let (d, w) = descriptions("object", Some(write_pickle(&obs)));
        assert_eq!(
            (d.texts, d.fallback),
            (vec!["reach target".to_string()], true)
        );
        assert_eq!(w.len(), 1);
        let msg = w[0].to_string();
        assert!(
            msg.contains("variation_descriptions.pkl: holds a pickled rlbench.backend.observation.Observation, not a list of str; using the instruction \"reach target\""),
            "{msg}"
        );

        let (d, w) = descriptions("missing", None);
        assert!(d.fallback && w[0].found.starts_with("missing"), "{w:?}");
        let (d, w) = descriptions("garbage", Some(b"\x80\x03\xff".to_vec()));
        assert!(
            d.fallback && w[0].found.contains("does not decode"),
            "{w:?}"
        );
        let (d, w) = descriptions("empty", Some(write_pickle(&strs(&[]))));
        assert!(d.fallback && w[0].found.contains("empty list"), "{w:?}");
        let mixed = Value::List(vec![Value::Int(3), Value::Str("go".into())]);
        let (d, w) = descriptions("mixed", Some(write_pickle(&mixed)));
        assert_eq!((d.texts, d.fallback), (vec!["go".to_string()], false));
        assert!(w[0].found.contains("item 0 is an int"), "{w:?}");
        let (d, w) = descriptions("bare", Some(write_pickle(&Value::Str("go".into()))));
        assert_eq!((d.texts, w.len()), (vec!["go".to_string()], 1));
    }

    #[test]
    fn variation_number_sources() {
        let mut w = Vec::new();
        let dir = dir_with("var-missing", &[]);
        assert_eq!(read_variation(&dir, None, Some(2), &mut w), Some(2));
        assert_eq!(read_variation(&dir, Some(5), Some(2), &mut w), Some(5));
        assert!(w.is_empty());
        let dir2 = dir_with(
            "var-bad",
            &[(
                "variation_number.pkl",
                write_pickle(&Value::Str("x".into())),
            )],
        );
        assert_eq!(read_variation(&dir2, None, Some(1), &mut w), Some(1));
        assert!(
            w[0].to_string()
                .contains("holds a str, not an int; using variation 1"),
            "{w:?}"
        );
        let dir3 = dir_with(
            "var-differs",
            &[("variation_number.pkl", write_pickle(&Value::Int(4)))],
        );
        assert_eq!(read_variation(&dir3, None, Some(1), &mut w), Some(4));
        assert!(
            w[1].found.contains("holds 4, but the folder is variation1"),
            "{w:?}"
        );
        for d in [dir, dir2, dir3] {
            std::fs::remove_dir_all(d).unwrap();
        }
    }
}
