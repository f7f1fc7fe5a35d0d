//! A trained run as a policy: each step renders the simulator's cameras, fuses them into the
//! world cloud, and runs [`tvve_run::TrainedRun::act`] with the chosen stage-2 views
//! (learned = MVEP's mean, fixed = stage 1's cube views, random = uniform in MVEP's ranges; the
//! paper's Table 4 ablation). It can keep a few steps' views and heatmaps for the report figure.

use std::time::Instant;

use tvve_geom::{Pose, SceneBounds, SeededRng};
use tvve_model::pipeline::{
    ActTrace, Action, Observation, StepContext, StepObserver, StepOptions, ViewSource,
};
use tvve_run::TrainedRun;
use tvve_sim::Env;

use super::{Policy, PolicyStep, StepLatency};
use crate::EvalError;
use crate::observe::{fuse_cameras, gripper_state};
use crate::spec::EpisodeSpec;

/// Points of the world cloud a trace keeps for its 3D sketch.
const TRACE_POINTS: usize = 6000;

/// What the policy saw at one step, for figures.
#[derive(Debug, Clone)]
pub struct ViewTrace {
    /// Task.
    pub task: String,
    /// Episode index within its repeat.
    pub episode: usize,
    /// Policy step.
    pub step: usize,
    /// Which stage-2 views.
    pub views: String,
    /// A subsample of the world cloud: (xyz metres, rgb in [0, 1]).
    pub cloud: Vec<([f32; 3], [f32; 3])>,
    /// The stage-2 cameras in the world frame.
    pub cameras_world: Vec<Pose>,
    /// The stage-1 point (world).
    pub stage1_point: [f64; 3],
    /// The predicted gripper position (world).
    pub action_position: [f64; 3],
    /// Stage-2 view size (square).
    pub size: usize,
    /// Stage-2 views, RGB u8 HWC.
    pub views_rgb: Vec<Vec<u8>>,
    /// Stage-2 heatmaps (probabilities, row-major).
    pub heatmaps: Vec<Vec<f32>>,
}

impl ViewTrace {
    /// The trace of one step: what `observation` was, what the model did (`action`) and saw
    /// (`trace`).
    pub fn new(
        task: &str,
        episode: usize,
        step: usize,
        views: &str,
        observation: &Observation,
        action: &Action,
        trace: ActTrace,
    ) -> Self {
        let images = &trace.stage2_images;
        let cloud = &observation.cloud;
        let stride = cloud.len().div_ceil(TRACE_POINTS).max(1);
        ViewTrace {
            task: task.into(),
            episode,
            step,
            views: views.into(),
            cloud: (0..cloud.len())
                .step_by(stride)
                .map(|i| (cloud.xyz()[i], cloud.rgb()[i]))
                .collect(),
            cameras_world: action.cameras_world.clone(),
            stage1_point: action.stage1_point,
            action_position: action.position,
            size: images.width(),
            views_rgb: (0..images.views()).map(|v| images.rgb_u8(v)).collect(),
            heatmaps: trace.stage2_heatmaps,
        }
    }
}

/// Which steps to trace.
#[derive(Debug, Clone, Copy, Default)]
struct TracePlan {
    /// Episodes 0..episodes of the first repeat of every task.
    episodes: usize,
    /// Steps 0..steps of each.
    steps: usize,
}

/// A trained run acting with chosen stage-2 views.
pub struct ModelPolicy {
    run: TrainedRun,
    views: ViewSource,
    bounds: SceneBounds,
    plan: TracePlan,
    traces: Vec<ViewTrace>,
    episode: Option<(usize, EpisodeSpec)>,
    observer: Option<Box<dyn StepObserver>>,
    /// Episodes begun so far (the observer's episode number).
    episodes_begun: usize,
}

impl ModelPolicy {
    /// `run` with `views`, cropping to `bounds`.
    pub fn new(run: TrainedRun, views: ViewSource, bounds: SceneBounds) -> Self {
        ModelPolicy {
            run,
            views,
            bounds,
            plan: TracePlan::default(),
            traces: Vec::new(),
            episode: None,
            observer: None,
            episodes_begun: 0,
        }
    }

    /// Hands every step to `observer` (e.g. a Rerun recording); episodes are numbered in the
    /// order they run, over tasks, repeats and view ablations.
    pub fn with_observer(mut self, observer: Box<dyn StepObserver>) -> Self {
        self.observer = Some(observer);
        self
    }

    /// The observer, taken out (to finish it).
    pub fn take_observer(&mut self) -> Option<Box<dyn StepObserver>> {
        self.observer.take()
    }

    /// Keep the views of the first `steps` steps of the first `episodes` episodes per task.
    pub fn with_traces(mut self, episodes: usize, steps: usize) -> Self {
        self.plan = TracePlan { episodes, steps };
        self
    }

    /// The traces kept so far (taken out).
    pub fn take_traces(&mut self) -> Vec<ViewTrace> {
        std::mem::take(&mut self.traces)
    }

    /// The run.
    pub fn run(&self) -> &TrainedRun {
        &self.run
    }

    /// Switches the stage-2 views (the ablations reuse one loaded run).
    pub fn set_views(&mut self, views: ViewSource) {
        self.views = views;
    }

    /// Fails, naming the task, unless the run was trained on every task of `tasks`.
    pub fn check_tasks(&self, tasks: &[String]) -> Result<(), EvalError> {
        for t in tasks {
            self.run.task_index(t)?;
        }
        Ok(())
    }
}

/// The CLI / table name of a view source.
pub fn views_name(views: ViewSource) -> &'static str {
    views.name()
}

/// The view source called `name`.
pub fn parse_views(name: &str) -> Result<ViewSource, EvalError> {
    match name {
        "learned" => Ok(ViewSource::Learned),
        "fixed" => Ok(ViewSource::Fixed),
        "random" => Ok(ViewSource::Random),
        other => Err(EvalError::option(
            "--views",
            format!("`{other}`: expected learned, fixed or random"),
        )),
    }
}

impl Policy for ModelPolicy {
    fn describe(&self) -> String {
        let name = self
            .run
            .dir
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| self.run.dir.display().to_string());
        format!("{name} ({} views)", views_name(self.views))
    }

    fn needs_images(&self) -> bool {
        true
    }

    fn reset(&mut self, _env: &Env, spec: &EpisodeSpec) -> Result<(), EvalError> {
        let task = self.run.task_index(&spec.task)?;
        self.episode = Some((task, spec.clone()));
        self.episodes_begun += 1;
        Ok(())
    }

    fn act(&mut self, env: &mut Env, step: usize) -> Result<Option<PolicyStep>, EvalError> {
        let (task, spec) = self
            .episode
            .clone()
            .ok_or_else(|| EvalError::option("policy", "act before reset"))?;
        // The simulator's camera rendering stands in for real cameras: not policy latency.
        let frame = env.observe()?;
        let start = Instant::now();
        let cloud = fuse_cameras(&frame, &self.bounds)?;
        let point_cloud = start.elapsed().as_secs_f64() * 1e3;
        let observation =
            self.run
                .observation(cloud, gripper_state(&frame), &spec.instruction, task, step);
        let options = StepOptions {
            views: self.views,
            seed: SeededRng::derive_seed(spec.seed, step as u64, 1),
            ..StepOptions::inference(self.bounds)
        };
        let (action, trace) = self
            .run
            .model
            .act_traced(&self.run.config, &observation, &options)
            .map_err(tvve_run::RunError::from)?;
        let t = action.timings;
        let latency = StepLatency {
            point_cloud,
            stage1_render: t.stage1_render,
            mvt1: t.mvt1,
            mvep: t.mvep,
            stage2_render: t.stage2_render,
            mvt2_head: t.mvt2_head,
            total: start.elapsed().as_secs_f64() * 1e3,
        };
        let views = views_name(self.views);
        if let Some(observer) = &mut self.observer {
            let context = StepContext {
                task: &spec.task,
                instruction: &spec.instruction,
                episode: self.episodes_begun - 1,
                step,
                views,
            };
            observer.observe(&context, &observation, &action, &trace)?;
        }
        if spec.repeat == 0 && spec.index < self.plan.episodes && step < self.plan.steps {
            let t = ViewTrace::new(
                &spec.task,
                spec.index,
                step,
                views,
                &observation,
                &action,
                trace,
            );
            self.traces.push(t);
        }
        Ok(Some(PolicyStep {
            action: action.to_vector(),
            latency: Some(latency),
        }))
    }
}
