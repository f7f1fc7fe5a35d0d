//! The clap definitions: only what the user typed. `commands` turns it into library calls.

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand, ValueEnum};

/// TVVE (Task-aware Virtual View Exploration) for robot manipulation, on a CPU.
#[derive(Debug, Parser)]
#[command(name = "tvve", version, about, long_about = None)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Render a point cloud into virtual views: one RGB and one depth PNG per view.
    ///
    /// The cloud (world frame, metres) is cropped to the scene bounds and normalised into the
    /// unit cube (centre of the bounds, 2 / largest side), then rendered like the policy's input.
    Render(RenderArgs),
    /// Benchmarks against the named peers, measured in the same run.
    #[command(subcommand)]
    Bench(BenchCommand),
    /// RLBench-format demonstrations: inspect, keyframes, point clouds, sample caches.
    #[command(subcommand)]
    Data(DataCommand),
    /// The built-in RLBench-like simulator: tasks, demo generation, camera snapshots.
    #[command(subcommand)]
    Sim(SimCommand),
    /// Train TVVE on RLBench-format demos: stage 1 (fixed views), stage 2 (PPO on MVEP in the
    /// pseudo-environment) or stage 3 (fine-tune with MVEP's views, MVEP frozen). RUN receives config.toml, vocabulary.json, checkpoints and
    /// metrics.jsonl; `--resume` continues from RUN's latest checkpoint exactly.
    Train(TrainArgs),
    /// Draw a run's SVG plots from its metrics.jsonl: losses.svg, rewards.svg (stage 2),
    /// validation.svg and routing.svg (task x expert usage). `tvve train` draws them at the end
    /// too.
    Plot(PlotArgs),
    /// Closed-loop evaluation in the built-in simulator: success per task over repeated runs
    /// (mean ± std), the view ablation (--views learned,fixed,random), robustness suites
    /// (--suite og), several runs ranked (--compare), --json and a Markdown --report (SVG
    /// charts, PNG views).
    Eval(crate::commands::eval::EvalArgs),
    /// End to end on the built-in simulator, CPU only: demos for three tasks, training stages
    /// 1 -> 2 -> 3 of the `quick` config with held-out validation, evaluation of learned vs
    /// fixed views, the report and the validation errors (about 14 minutes on 2 cores).
    Quickstart(crate::commands::quickstart::QuickstartArgs),
    /// PNGs of what a run looks at for one recorded frame: fixed and learned stage-2 views with
    /// heatmaps, and a 3D sketch of the virtual cameras; prints the actions as JSON.
    Viz(crate::commands::viz::VizArgs),
    /// The policy server for a real robot: POST /act (RGB-D cameras, calibration, gripper,
    /// instruction; JSON or the binary TVV1 frame) answers the next keyframe action; GET /info,
    /// GET /healthz. One model step at a time behind a bounded queue.
    Serve(crate::commands::serve::ServeArgs),
}

#[derive(Debug, Args)]
pub struct PlotArgs {
    /// The run folder (holds metrics.jsonl).
    pub run: std::path::PathBuf,
}

/// `--micro-batches` of the commands that train.
#[derive(Debug, Clone, Copy, Args)]
pub struct MicroBatchesArg {
    /// Split each batch into this many parts, run forward and backward on separate replicas
    /// of the model (concurrently, one per core) and average their gradients, as
    /// data-parallel training does over devices. TaskMoE's balance terms and capacities are
    /// then per part. 1 runs each batch as one graph. The results depend on this number,
    /// never on the thread count.
    #[arg(
        long,
        default_value_t = 2,
        value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..)
    )]
    pub micro_batches: usize,
}

#[derive(Debug, Clone, Args)]
pub struct TrainArgs {
    /// `quick` (64² views, the quickstart's), `small` (112²), `paper` (224²), `tiny` (32², for
    /// smoke runs) or a TOML file (copy crates/tvve-model/configs/*.toml).
    #[arg(long, default_value = "small")]
    pub config: String,
    /// Dataset folder (either RLBench layout, e.g. from `tvve sim gen`).
    #[arg(long)]
    pub data: std::path::PathBuf,
    /// Run folder.
    #[arg(long)]
    pub out: std::path::PathBuf,
    /// Stage: 1 (fixed views), 2 (PPO on MVEP from the run's latest checkpoint), 3 (fine-tune
    /// with MVEP's views, MVEP frozen, from the run's latest checkpoint), or `all` (1, 2, 3 in
    /// turn, each for --steps steps; stage 2 counts rounds).
    #[arg(long, default_value = "1")]
    pub stage: String,
    /// Steps of the stage (stage 2: collection rounds).
    #[arg(long, default_value_t = 1000)]
    pub steps: usize,
    /// Samples per step. At a fixed wall time batch 4 beat batch 16 in the sweep (more steps
    /// for the same samples; docs/learning.md).
    #[arg(long, default_value_t = 4)]
    pub batch: usize,
    /// Peak learning rate per optimizer step (LAMB), the same whatever --batch: it is not
    /// multiplied by the batch size. Warm-up over the first tenth of the steps (at most 2000),
    /// then cosine to a hundredth. Default: 2.4e-3 for stages 1 and 3 (RVT-2's 1.25e-5 per
    /// sample x its batch 192), 1.6e-3 (constant) for stage 2's PPO. docs/learning.md
    /// has the sweep behind these.
    #[arg(long)]
    pub lr: Option<f64>,
    /// Seed of every random choice.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Checkpoint every N steps (and at the end).
    #[arg(long, default_value_t = 200)]
    pub checkpoint_every: usize,
    /// Turn off SE(3) and rgb augmentation.
    #[arg(long)]
    pub no_augment: bool,
    /// Held-out validation episodes (a dataset folder made from other seeds, e.g. `tvve sim
    /// gen --seed 100000`). Without it, --val-fraction of each task's episodes are held out.
    #[arg(long)]
    pub val: Option<std::path::PathBuf>,
    /// Share of each task's episodes held out for validation when --val is not given (the last
    /// ones in folder order; at least one of a task with 5 or more). 0 turns validation off.
    #[arg(long, default_value_t = 0.1)]
    pub val_fraction: f64,
    /// Validate every N steps (and at the end); 0 picks a tenth of the run. The best
    /// checkpoint by validation is kept as RUN/checkpoints/best (`tvve eval --checkpoint best`).
    #[arg(long, default_value_t = 0)]
    pub val_every: usize,
    /// At most this many validation samples (spread evenly over the held-out ones); each costs
    /// one inference step per validation.
    #[arg(long, default_value_t = 48)]
    pub val_max: usize,
    #[command(flatten)]
    pub micro: MicroBatchesArg,
    /// Continue from RUN's latest checkpoint.
    #[arg(long)]
    pub resume: bool,
    #[command(flatten)]
    pub device: crate::compute::DeviceArg,
}

#[derive(Debug, Subcommand)]
pub enum SimCommand {
    /// List the tasks with their variations and an example instruction.
    Tasks(SimTasksArgs),
    /// Generate expert demonstrations in RLBench's format (PerAct layout:
    /// OUT/TASK/all_variations/episodes/episodeN). Failed expert runs are skipped and retried
    /// with the next seed, as RLBench's generator does.
    Gen(SimGenArgs),
    /// Write the five camera images (RGB, depth, mask) of a task's initial scene.
    Show(SimShowArgs),
}

#[derive(Debug, Args)]
pub struct SimTasksArgs {
    /// Print one JSON document on stdout.
    #[arg(long)]
    pub json: bool,
}

#[derive(Debug, Args)]
pub struct SimGenArgs {
    /// Task name (see `tvve sim tasks`), comma-separated names, or a suite: `paper18` (the
    /// paper's 18 RLBench tasks) or `all`.
    #[arg(long)]
    pub task: String,
    /// Number of episodes (per task).
    #[arg(long)]
    pub episodes: usize,
    /// Output dataset root.
    #[arg(long)]
    pub out: PathBuf,
    /// First seed; episode i uses the i-th successful seed from here.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Variation (default: cycle through all).
    #[arg(long)]
    pub variation: Option<usize>,
    /// Camera image size.
    #[arg(long, default_value_t = 128)]
    pub size: usize,
    /// Colosseum-style perturbations, comma-separated: light_color, table_color, table_texture,
    /// background_texture, distractor, camera_pose (or `all`). Each is drawn from the seed.
    #[arg(long, value_delimiter = ',')]
    pub perturb: Vec<String>,
}

#[derive(Debug, Args)]
pub struct SimShowArgs {
    /// Task name.
    #[arg(long)]
    pub task: String,
    /// Seed.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Variation.
    #[arg(long, default_value_t = 0)]
    pub variation: usize,
    /// Camera image size.
    #[arg(long, default_value_t = 128)]
    pub size: usize,
    /// Colosseum-style perturbations, comma-separated: light_color, table_color, table_texture,
    /// background_texture, distractor, camera_pose (or `all`). Each is drawn from the seed.
    #[arg(long, value_delimiter = ',')]
    pub perturb: Vec<String>,
    /// Output folder.
    #[arg(long)]
    pub out: PathBuf,
}

#[derive(Debug, Subcommand)]
pub enum DataCommand {
    /// Check a dataset (either RLBench layout) and summarise it per task. Problems are reported
    /// per episode; the exit status is non-zero if there were any.
    Inspect(DataInspectArgs),
    /// The keyframes of one episode (PerAct's keypoint_discovery).
    Keyframes(DataKeyframesArgs),
    /// Write one frame's fused world point cloud as a PLY file.
    Pointcloud(DataPointcloudArgs),
    /// Decode every episode into training samples once and write a memory-mapped sample cache
    /// per task; prints the PNG-decode and cache-load times.
    Cache(DataCacheArgs),
    /// Write synthetic RLBench-format episodes (a scripted pick-and-place of a box on a table,
    /// seen by RLBench's four static cameras), for trying the other data commands.
    Synth(DataSynthArgs),
}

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

#[derive(Debug, Args)]
pub struct DataKeyframesArgs {
    /// The episode folder (holding low_dim_obs.pkl).
    pub episode: PathBuf,
    /// Print one JSON document on stdout.
    #[arg(long)]
    pub json: bool,
}

#[derive(Debug, Args)]
pub struct DataPointcloudArgs {
    /// The episode folder.
    pub episode: PathBuf,
    /// Frame index.
    #[arg(long)]
    pub frame: usize,
    /// Output PLY (binary little-endian).
    #[arg(long)]
    pub out: PathBuf,
    /// Cameras to fuse, comma-separated (default: all in the episode).
    #[arg(long, value_delimiter = ',')]
    pub cameras: Vec<String>,
    /// Crop to bounds: `none`, `rlbench`, `fit` or `x0,y0,z0,x1,y1,z1`.
    #[arg(long, default_value = "none", allow_hyphen_values = true)]
    pub bounds: String,
}

#[derive(Debug, Args)]
pub struct DataCacheArgs {
    /// Dataset root.
    pub dir: PathBuf,
    /// Output cache file (one task: the dataset's only one, or `--task`).
    #[arg(long, conflicts_with = "out_dir", required_unless_present = "out_dir")]
    pub out: Option<PathBuf>,
    /// Write one `<task>.tvvecache` per task into this folder instead.
    #[arg(long)]
    pub out_dir: Option<PathBuf>,
    /// Only this task.
    #[arg(long)]
    pub task: Option<String>,
    /// Which frame's ignore_collisions labels the action into a keyframe.
    #[arg(long, value_enum, default_value_t = CollisionFrameArg::BeforeKeyframe)]
    pub collision_frame: CollisionFrameArg,
    /// Print one JSON document on stdout.
    #[arg(long)]
    pub json: bool,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum CollisionFrameArg {
    /// The frame before the keyframe: the flag of the motion into it (PerAct; RVT issue 91).
    BeforeKeyframe,
    /// The keyframe itself (ARP).
    AtKeyframe,
    /// The observation frame.
    AtObservation,
}

#[derive(Debug, Args)]
pub struct DataSynthArgs {
    /// Output dataset root (PerAct layout: ROOT/synthetic_pick/all_variations/episodes/episodeN).
    #[arg(long)]
    pub out: PathBuf,
    /// Number of episodes.
    #[arg(long, default_value_t = 2)]
    pub episodes: usize,
    /// Seed of box positions and colours.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Camera image size in pixels (RLBench: 128).
    #[arg(long, default_value_t = 128)]
    pub size: usize,
}

#[derive(Debug, Args)]
pub struct RenderArgs {
    /// An RLBench-format episode folder: renders the fused cloud of `--frame` from all its
    /// cameras.
    #[arg(conflicts_with_all = ["ply", "demo"], required_unless_present_any = ["ply", "demo"], requires = "frame")]
    pub episode: Option<PathBuf>,
    /// Frame of the episode.
    #[arg(long)]
    pub frame: Option<usize>,
    /// PLY file to render (ascii or binary little-endian; x y z, optional red green blue).
    #[arg(long, conflicts_with = "demo")]
    pub ply: Option<PathBuf>,
    /// Render the built-in procedural tabletop (seen by 4 RLBench-like RGB-D cameras) instead of
    /// a PLY file; also writes it as `scene.ply` into the output folder.
    #[arg(long)]
    pub demo: bool,
    /// Seed of the demo scene.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Views: `cube` (RVT-2's top, front, right) or `lookat:THETA,PHI,R,THETA_UP,PHI_UP[;...]`
    /// with angles in degrees (the paper's look-at parameters; the camera looks at the cube
    /// centre from distance R in cube units, e.g. `lookat:60,30,1.2,0,0`).
    #[arg(long, default_value = "cube")]
    pub views: String,
    /// Projection of look-at views: orthographic (2x2 window, as the official code) or
    /// perspective (vertical field of view `--fov`).
    #[arg(long, value_enum, default_value_t = ProjectionArg::Orthographic)]
    pub projection: ProjectionArg,
    /// Vertical field of view in degrees for `--projection perspective`.
    #[arg(long, default_value_t = 60.0)]
    pub fov: f64,
    /// Image size in pixels (square).
    #[arg(long, default_value_t = 224)]
    pub size: usize,
    /// Scene bounds: `rlbench` ([-0.3,-0.5,0.6,0.7,0.5,1.6]), `fit` (the cloud's bounding box),
    /// or `x0,y0,z0,x1,y1,z1` in metres.
    #[arg(long, default_value = "rlbench", allow_hyphen_values = true)]
    pub bounds: String,
    /// Splat radius in pixels (default: RVT-2's 0.012 cube units at this size; 1.344 px at 224).
    #[arg(long)]
    pub splat_radius: Option<f32>,
    /// Output folder (created if missing).
    #[arg(long)]
    pub out: PathBuf,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ProjectionArg {
    Orthographic,
    Perspective,
}

#[derive(Debug, Subcommand)]
pub enum BenchCommand {
    /// Render 3 cube views of 224^2 from a 65k-point cloud (4 cameras x 128^2): median time on
    /// one core, against a vectorised NumPy z-buffer of the same job run in the same invocation.
    Render(BenchRenderArgs),
    /// Simulator speed: control steps per second with the five cameras rendered, render time
    /// per step, and the time to generate and write one demo.
    Sim(BenchSimArgs),
    /// One full TVVE inference step (renders, both MVTs, MVEP, head) for the `small` and
    /// `paper` presets: median latency, per-stage breakdown, parameters, estimated MACs.
    Model(BenchModelArgs),
    /// Stage-1 training throughput (forward + backward + LAMB step) in samples per second.
    Train(BenchTrainArgs),
}

#[derive(Debug, Args)]
pub struct BenchTrainArgs {
    /// Print one JSON document on stdout.
    #[arg(long)]
    pub json: bool,
    /// Preset or TOML file.
    #[arg(long, default_value = "small")]
    pub config: String,
    /// Steps (the first is a warm-up, not timed).
    #[arg(long, default_value_t = 6)]
    pub steps: usize,
    /// Samples per step.
    #[arg(long, default_value_t = 8)]
    pub batch: usize,
    /// Also report where a step's time goes (data, forward with rendering, backward,
    /// optimiser), the analytic FLOPs, and a GEMM peak measured in the same run.
    #[arg(long)]
    pub profile: bool,
    #[command(flatten)]
    pub micro: MicroBatchesArg,
    #[command(flatten)]
    pub device: crate::compute::DeviceArg,
}

#[derive(Debug, Args)]
pub struct BenchModelArgs {
    /// Print one JSON document on stdout.
    #[arg(long)]
    pub json: bool,
    /// Timed steps per preset (`paper` runs at most 3).
    #[arg(long, default_value_t = 10)]
    pub repeats: usize,
    /// Comma-separated presets or TOML files.
    #[arg(long, default_value = "small,paper")]
    pub configs: String,
    #[command(flatten)]
    pub device: crate::compute::DeviceArg,
}

#[derive(Debug, Args)]
pub struct BenchSimArgs {
    /// Print one JSON document on stdout.
    #[arg(long)]
    pub json: bool,
    /// Task to play, comma-separated tasks, or a suite (`paper18`, `all`): each is timed and the
    /// slowest reported (its fields at the top level of `--json`, every task under `tasks`).
    #[arg(long, default_value = "pick_and_lift")]
    pub task: String,
    /// Episodes to time.
    #[arg(long, default_value_t = 3)]
    pub episodes: usize,
}

#[derive(Debug, Args)]
pub struct BenchRenderArgs {
    /// Print one JSON document on stdout (human output goes to stderr).
    #[arg(long)]
    pub json: bool,
    /// Timed repetitions per measurement.
    #[arg(long, default_value_t = 50)]
    pub repeats: usize,
    /// View size in pixels.
    #[arg(long, default_value_t = 224)]
    pub size: usize,
    /// Python interpreter for the NumPy peer.
    #[arg(long, default_value = "python3")]
    pub python: String,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_render_and_bench() {
        let cli = Cli::try_parse_from([
            "tvve",
            "render",
            "--demo",
            "--out",
            "x",
            "--views",
            "lookat:1,2,3,4,5",
        ])
        .unwrap();
        let Command::Render(r) = cli.command else {
            panic!()
        };
        assert!(r.demo && r.ply.is_none());
        assert_eq!(r.size, 224);
        assert!(
            Cli::try_parse_from(["tvve", "render", "--out", "x"]).is_err(),
            "needs --ply or --demo"
        );
        let cli = Cli::try_parse_from(["tvve", "bench", "render", "--json"]).unwrap();
        let Command::Bench(BenchCommand::Render(b)) = cli.command else {
            panic!()
        };
        assert!(b.json);
    }
}
