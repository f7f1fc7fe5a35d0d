//! `tvve data inspect DIR`: every episode opened and checked, a summary per task, problems per
//! episode; keeps going and exits non-zero at the end if anything was wrong.

use std::collections::{BTreeMap, BTreeSet};

use anyhow::{Result, bail};
use serde_json::json;
use tvve_data::{DataError, Episode, discover_episodes, episode_keyframes};

use crate::cli::DataInspectArgs;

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
    for r in &refs {
        let checked = Episode::open(&r.dir)
            .and_then(|ep| check_images(&ep, args.deep).map(|size| (ep, size)));
        match checked {
            Ok((ep, size)) => {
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
    let report = json!({"tasks": summary, "cameras": cameras, "image_size": image_size, "problems": problems});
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
        for p in &problems {
            eprintln!(
                "problem: {}: {}",
                p["episode"].as_str().unwrap_or(""),
                p["problem"].as_str().unwrap_or("")
            );
        }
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

/// Decodes the first and last frame (or every frame) of every camera; all images must share
/// one size, returned as (height, width).
fn check_images(ep: &Episode, deep: bool) -> Result<Option<(usize, usize)>, DataError> {
    let n = ep.frames();
    let frames: Vec<usize> = if deep {
        (0..n).collect()
    } else {
        vec![0, n - 1]
    };
    let mut size = None;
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
        }
    }
    Ok(size.map(|(w, h)| (h, w)))
}
