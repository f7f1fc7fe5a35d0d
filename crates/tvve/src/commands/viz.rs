//! `tvve viz`: what a trained run looks at for one recorded frame — the fixed and the learned
//! stage-2 views with their heatmaps, and a 3D sketch of the virtual camera positions — as PNGs.

use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use burn::tensor::Device;
use clap::Args;
use serde_json::json;
use tvve_data::Episode;
use tvve_eval::ViewTrace;
use tvve_eval::policy::model::{parse_views, views_name};
use tvve_eval::report::views::{row_caption, views_figure};
use tvve_geom::SceneBounds;
use tvve_model::pipeline::{StepContext, StepOptions};
use tvve_run::{GripperState, TrainedRun};

#[derive(Debug, Clone, Args)]
pub struct VizArgs {
    /// Episode folder (RLBench layout, e.g. written by `tvve sim gen`).
    pub episode: PathBuf,
    /// Frame index.
    #[arg(long, default_value_t = 0)]
    pub frame: usize,
    /// Run folder written by `tvve train`.
    #[arg(long)]
    pub run: PathBuf,
    /// Output folder for the PNGs.
    #[arg(long)]
    pub out: PathBuf,
    /// Task (default: the first of the run's tasks named in the episode's path).
    #[arg(long)]
    pub task: Option<String>,
    /// Instruction (default: the episode's first description).
    #[arg(long)]
    pub instruction: Option<String>,
    /// View sources drawn, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "fixed,learned")]
    pub views: Vec<String>,
    /// Record the frame (one step per view source) to a Rerun file: the fused cloud, both stages' camera frusta with
    /// their views and heatmaps, and the action, on `step` / `episode` timelines (needs a build
    /// with `--features rerun`; open it with `rerun FILE.rrd`).
    #[arg(long, value_name = "FILE.rrd")]
    pub rerun: Option<PathBuf>,
}

pub fn run(args: &VizArgs) -> Result<()> {
    let run = TrainedRun::load(&args.run, &Device::flex())?;
    let episode = Episode::open(&args.episode)?;
    let n = episode.demo.observations.len();
    if args.frame >= n {
        bail!(
            "--frame {}: {} has frames 0..{n}",
            args.frame,
            args.episode.display()
        );
    }
    let task = match &args.task {
        Some(t) => t.clone(),
        None => task_from_path(&args.episode, &run.tasks).with_context(|| {
            format!(
                "no task of the run ({}) in the path {}; pass --task",
                run.tasks.join(", "),
                args.episode.display()
            )
        })?,
    };
    let task_index = run.task_index(&task)?;
    let instruction = match (&args.instruction, episode.descriptions.first()) {
        (Some(i), _) => i.clone(),
        (None, Some(d)) => d.clone(),
        (None, None) => bail!(
            "{} has no descriptions; pass --instruction",
            args.episode.display()
        ),
    };
    let mut cloud = episode.point_cloud(args.frame, &[])?;
    let bounds = SceneBounds::RLBENCH;
    cloud.crop(&bounds).with_context(|| {
        format!(
            "{} frame {}: no point inside RLBench's scene bounds",
            args.episode.display(),
            args.frame
        )
    })?;
    let o = &episode.demo.observations[args.frame];
    let gripper = GripperState {
        open: o.gripper_open > 0.5,
        fingers: o.gripper_joint_positions.unwrap_or([0.0; 2]),
    };
    // The policy step of this frame: how many keyframes come before it.
    let step = tvve_data::episode_keyframes(&episode)
        .iter()
        .filter(|&&k| k < args.frame)
        .count();
    let observation = run.observation(cloud, gripper, &instruction, task_index, step);
    let mut observer = match &args.rerun {
        Some(path) => Some(crate::recording::rerun_observer(path, "tvve viz")?),
        None => None,
    };
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    let mut actions = Vec::new();
    for name in &args.views {
        let views = parse_views(name)?;
        let options = StepOptions {
            views,
            ..StepOptions::inference(bounds)
        };
        let (action, trace) = run
            .model
            .act_traced(&run.config, &observation, &options)
            .map_err(tvve_run::RunError::from)?;
        let label = views_name(views);
        if let Some(observer) = &mut observer {
            let context = StepContext {
                task: &task,
                instruction: &instruction,
                episode: 0,
                step,
                views: label,
            };
            observer.observe(&context, &observation, &action, &trace)?;
        }
        let t = ViewTrace::new(&task, 0, args.frame, label, &observation, &action, trace);
        let path = args.out.join(format!("{label}_views.png"));
        views_figure(std::slice::from_ref(&t)).save(&path)?;
        eprintln!("{label}: {} ({})", path.display(), row_caption(&t));
        actions.push(json!({
            "views": label,
            "action": action.to_vector(),
            "cameras_world": action.cameras_world.iter().map(|p| {
                json!({"position": [p.translation.x, p.translation.y, p.translation.z], "rotation_xyzw": p.rotation.to_xyzw()})
            }).collect::<Vec<_>>(),
        }));
    }
    if let Some(mut observer) = observer {
        observer.finish()?;
    }
    println!(
        "{}",
        serde_json::to_string_pretty(
            &json!({"task": task, "instruction": instruction, "frame": args.frame, "actions": actions})
        )?
    );
    Ok(())
}

/// The first path component (from the episode up) that names one of `tasks`.
fn task_from_path(path: &std::path::Path, tasks: &[String]) -> Option<String> {
    path.ancestors()
        .filter_map(|a| a.file_name())
        .map(|n| n.to_string_lossy().into_owned())
        .find(|n| tasks.contains(n))
}
