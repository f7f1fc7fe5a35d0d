//! Finding episodes on disk, in both layouts RLBench data comes in:
//! stock RLBench `TASK/variationV/episodes/episodeN/` (descriptions per variation) and PerAct's
//! `[SPLIT/]TASK/all_variations/episodes/episodeN/` (descriptions and variation number per
//! episode). The root may be any folder above those, or an episode folder itself.

use std::path::{Path, PathBuf};

use crate::DataError;

/// Where one episode lives and what its folders say about it.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord)]
pub struct EpisodeRef {
    /// Task name (the folder above `variationV` / `all_variations`).
    pub task: String,
    /// The variation from a `variationV` folder; `None` under `all_variations` (read it from the
    /// episode's `variation_number.pkl`).
    pub variation: Option<usize>,
    /// N of `episodeN`.
    pub index: usize,
    /// The episode folder.
    pub dir: PathBuf,
}

/// How deep below the root `episodes` folders are searched for (SPLIT/TASK/VAR/episodes is 4).
const MAX_DEPTH: usize = 6;

/// All episodes below `root`, sorted by task, variation and index.
pub fn discover_episodes(root: &Path) -> Result<Vec<EpisodeRef>, DataError> {
    if !root.is_dir() {
        return Err(DataError::Layout {
            path: root.to_path_buf(),
            problem: "not a folder".into(),
        });
    }
    let mut found = Vec::new();
    if root.join("low_dim_obs.pkl").is_file() {
        found.push(episode_ref(root)?);
        return Ok(found);
    }
    walk(root, 0, &mut found)?;
    found.sort();
    Ok(found)
}

fn walk(dir: &Path, depth: usize, found: &mut Vec<EpisodeRef>) -> Result<(), DataError> {
    if depth > MAX_DEPTH {
        return Ok(());
    }
    for entry in sorted_subdirs(dir)? {
        let name = file_name(&entry);
        if name == "episodes" {
            for ep in sorted_subdirs(&entry)? {
                if number_after(&file_name(&ep), "episode").is_some() {
                    found.push(episode_ref(&ep)?);
                }
            }
        } else if !name.ends_with("_rgb") && !name.ends_with("_depth") && !name.ends_with("_mask") {
            walk(&entry, depth + 1, found)?;
        }
    }
    Ok(())
}

/// The task, variation and index of an episode folder, from its ancestors' names.
pub fn episode_ref(dir: &Path) -> Result<EpisodeRef, DataError> {
    let index = number_after(&file_name(dir), "episode").unwrap_or(0);
    let variation_dir = dir.parent().and_then(Path::parent);
    let variation = variation_dir.and_then(|v| number_after(&file_name(v), "variation"));
    let task = variation_dir
        .and_then(Path::parent)
        .map(file_name)
        .filter(|t| !t.is_empty())
        .unwrap_or_else(|| "unknown_task".to_string());
    Ok(EpisodeRef {
        task,
        variation,
        index,
        dir: dir.to_path_buf(),
    })
}

fn sorted_subdirs(dir: &Path) -> Result<Vec<PathBuf>, DataError> {
    let mut out = Vec::new();
    for entry in std::fs::read_dir(dir).map_err(DataError::io(dir))? {
        let path = entry.map_err(DataError::io(dir))?.path();
        if path.is_dir() {
            out.push(path);
        }
    }
    out.sort_by_key(|p| (number_in(&file_name(p)), file_name(p)));
    Ok(out)
}

fn file_name(p: &Path) -> String {
    p.file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default()
}

/// `N` of `{prefix}N`.
pub(crate) fn number_after(name: &str, prefix: &str) -> Option<usize> {
    name.strip_prefix(prefix).and_then(|n| n.parse().ok())
}

/// Trailing number of a name, for numeric sorting (`episode10` after `episode9`).
fn number_in(name: &str) -> usize {
    let digits: String = name
        .chars()
        .rev()
        .take_while(char::is_ascii_digit)
        .collect();
    digits
        .chars()
        .rev()
        .collect::<String>()
        .parse()
        .unwrap_or(0)
}

/// The files `N.png` of an image folder, as sorted frame numbers.
pub(crate) fn frame_numbers(dir: &Path) -> Result<Vec<usize>, DataError> {
    let mut frames = Vec::new();
    for entry in std::fs::read_dir(dir).map_err(DataError::io(dir))? {
        let name = entry.map_err(DataError::io(dir))?.file_name();
        if let Some(n) = name
            .to_string_lossy()
            .strip_suffix(".png")
            .and_then(|n| n.parse().ok())
        {
            frames.push(n);
        }
    }
    frames.sort_unstable();
    Ok(frames)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_both_layouts_sorted_numerically() {
        let root = std::env::temp_dir().join(format!("tvve-layout-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&root);
        for rel in [
            "stock/reach_target/variation1/episodes/episode0",
            "stock/reach_target/variation0/episodes/episode10",
            "stock/reach_target/variation0/episodes/episode9",
            "peract/train/close_jar/all_variations/episodes/episode2",
            "peract/train/close_jar/all_variations/episodes/episode0/front_rgb",
        ] {
            std::fs::create_dir_all(root.join(rel)).unwrap();
        }
        let stock = discover_episodes(&root.join("stock")).unwrap();
        let got: Vec<_> = stock
            .iter()
            .map(|e| (e.task.as_str(), e.variation, e.index))
            .collect();
        assert_eq!(
            got,
            vec![
                ("reach_target", Some(0), 9),
                ("reach_target", Some(0), 10),
                ("reach_target", Some(1), 0)
            ]
        );
        let peract = discover_episodes(&root.join("peract")).unwrap();
        let got: Vec<_> = peract
            .iter()
            .map(|e| (e.task.as_str(), e.variation, e.index))
            .collect();
        assert_eq!(got, vec![("close_jar", None, 0), ("close_jar", None, 2)]);
        assert!(discover_episodes(&root.join("missing")).is_err());
        std::fs::remove_dir_all(&root).unwrap();
    }
}
