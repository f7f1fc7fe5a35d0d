//! `tvve data inspect DIR`: every episode opened and checked, a summary per task, problems per
//! episode; keeps going and exits non-zero at the end if anything was wrong.
//!
//! Warnings are kept apart from problems: an optional file that is missing or malformed
//! (descriptions, variation number, a camera or mask folder, a mask image) is a warning naming
//! the file and what was done instead, and does not fail the command; a problem (an episode that
//! cannot be read, an rgb/depth image that does not decode) does. `--json` prints them as the
//! separate fields `warnings` and `problems`.

use std::collections::{BTreeMap, BTreeSet};
use std::path::PathBuf;

use anyhow::{Result, bail};
use clap::Args;
use serde_json::json;
use tvve_data::{
    DataError, Episode, ReadWarning, WarningKind, discover_episodes, episode_keyframes,
};

#[derive(Debug, Args)]
pub struct DataInspectArgs {
    /// Dataset root (any folder above the episodes, or an episode folder).
    pub dir: PathBuf,
    /// Print one JSON document on stdout.
    #[arg(long)]
    pub json: bool,
    /// Decode every image (default: the first and last frame of every camera).
    #[arg(long)]
    pub deep: bool,
}

#[derive(Default)]
struct TaskSummary {
    episodes: usize,
    frames: usize,
    keyframes: usize,
    variations: BTreeSet<i64>,
}

pub fn inspect(args: &DataInspectArgs) -> Result<()> {
    let refs = discover_episodes(&args.dir)?;
    let mut tasks: BTreeMap<String, TaskSummary> = BTreeMap::new();
    let mut cameras: BTreeSet<String> = BTreeSet::new();
    let mut sizes: BTreeSet<(usize, usize)> = BTreeSet::new();
    let mut problems = Vec::new();
    let mut warnings = Vec::new();
    for r in &refs {
        let checked = Episode::open(&r.dir)
            .and_then(|ep| check_images(&ep, args.deep).map(|size| (ep, size)));
        match checked {
            Ok((ep, (size, mask_warnings))) => {
                let episode = r.dir.display().to_string();
                for w in ep.warnings.iter().chain(&mask_warnings) {
                    warnings.push(json!({
                        "episode": episode,
                        "file": w.path.display().to_string(),
                        "kind": w.kind.name(),
                        "warning": w.to_string(),
                    }));
                }
                let t = tasks.entry(r.task.clone()).or_default();
                t.episodes += 1;
                t.frames += ep.frames();
                t.keyframes += episode_keyframes(&ep).len();
                if let Some(v) = ep.variation.or(r.variation.map(|v| v as i64)) {
                    t.variations.insert(v);
                }
                cameras.extend(ep.cameras.iter().cloned());
                sizes.extend(size);
            }
            Err(err) => problems
                .push(json!({"episode": r.dir.display().to_string(), "problem": err.to_string()})),
        }
    }
    if refs.is_empty() {
        problems.push(json!({"episode": args.dir.display().to_string(), "problem": "no episodes found (expected TASK/variationV/episodes/episodeN or TASK/all_variations/episodes/episodeN)"}));
    }
    if sizes.len() > 1 {
        problems.push(json!({"episode": args.dir.display().to_string(), "problem": format!("episodes have different image sizes: {sizes:?}")}));
    }
    let image_size = sizes
        .iter()
        .next()
        .map(|&(h, w)| json!([h, w]))
        .unwrap_or(json!(null));
    let summary: serde_json::Map<String, serde_json::Value> = tasks
        .iter()
        .map(|(name, t)| {
            let mean = if t.episodes > 0 { t.keyframes as f64 / t.episodes as f64 } else { 0.0 };
            (name.clone(), json!({"episodes": t.episodes, "frames": t.frames, "keyframes_mean": mean, "variations": t.variations.len()}))
        })
        .collect();
    let report = json!({"tasks": summary, "cameras": cameras, "image_size": image_size, "warnings": warnings, "problems": problems});
    if args.json {
        println!("{report}");
    } else {
        for (name, t) in &tasks {
            eprintln!(
                "{name}: {} episodes, {} frames, {} variations, {:.1} keyframes per episode",
                t.episodes,
                t.frames,
                t.variations.len(),
                t.keyframes as f64 / t.episodes.max(1) as f64
            );
        }
        eprintln!(
            "cameras: {}; image size: {image_size}",
            cameras.iter().cloned().collect::<Vec<_>>().join(", ")
        );
        for w in &warnings {
            eprintln!("warning: {}", w["warning"].as_str().unwrap_or(""));
        }
        for p in &problems {
            eprintln!(
                "problem: {}: {}",
                p["episode"].as_str().unwrap_or(""),
                p["problem"].as_str().unwrap_or("")
            );
        }
    }
    let clean = warnings.is_empty() && problems.is_empty();
    if !args.json && !clean {
        eprintln!(
            "{} warning(s) (optional data, read around), {} problem(s)",
            warnings.len(),
            problems.len()
        );
    }
    if !problems.is_empty() {
        bail!(
            "{} problem(s) found in {}",
            problems.len(),
            args.dir.display()
        );
    }
    Ok(())
}

/// What [`check_images`] found: the image size as (height, width), if any camera, and warnings
/// for masks that do not decode.
type Checked = (Option<(usize, usize)>, Vec<ReadWarning>);

/// Decodes the first and last frame (or every frame) of every camera; all images must share
/// one size. Masks are optional: one that does not decode (or has another size) is a warning,
/// returned beside the size.
fn check_images(ep: &Episode, deep: bool) -> Result<Checked, DataError> {
    let n = ep.frames();
    let frames: Vec<usize> = if deep {
        (0..n).collect()
    } else {
        vec![0, n - 1]
    };
    let mut size = None;
    let mut mask_warnings = Vec::new();
    for cam in &ep.cameras {
        for &t in &frames {
            let rgb = ep.rgb(cam, t)?;
            let (w, h, _) = ep.depth(cam, t)?;
            for (kind, (gw, gh)) in [
                (tvve_data::ImageKind::Rgb, (rgb.width, rgb.height)),
                (tvve_data::ImageKind::Depth, (w, h)),
            ] {
                let (ew, eh) = *size.get_or_insert((gw, gh));
                if (gw, gh) != (ew, eh) {
                    return Err(DataError::ImageSize {
                        path: ep.image_path(cam, kind, t),
                        width: ew,
                        height: eh,
                        got_width: gw,
                        got_height: gh,
                    });
                }
            }
            if ep.mask_cameras.contains(cam) {
                let found = match ep.mask(cam, t) {
                    Ok((w, h, _)) if (w, h) == (rgb.width, rgb.height) => None,
                    Ok((w, h, _)) => Some(format!(
                        "mask is {w}x{h}, the rgb image {}x{}",
                        rgb.width, rgb.height
                    )),
                    Err(e) => Some(format!("does not decode ({e})")),
                };
                if let Some(found) = found {
                    mask_warnings.push(ReadWarning::new(
                        WarningKind::Mask,
                        ep.image_path(cam, tvve_data::ImageKind::Mask, t),
                        found,
                        format!("masks of camera {cam} are not usable"),
                    ));
                }
            }
        }
    }
    Ok((size.map(|(w, h)| (h, w)), mask_warnings))
}
