//! The training pipeline end to end on a folder of synthetic RLBench-format episodes: stages
//! 1 -> 2 -> 3 in one call, each from the previous stage's checkpoint, with held-out
//! validation, plots, and its progress reports in order; and the requests it refuses.

use std::path::{Path, PathBuf};

use burn::tensor::Device;
use tvve_data::synthetic::{pick_and_place, record_episode};
use tvve_data::write_episode;
use tvve_geom::SeededRng;
use tvve_render::scene::{TABLE_TOP_Z, TabletopScene};
use tvve_run::checkpoint;
use tvve_train::pipeline::{
    HeldOut, StagePlan, TrainProgress, TrainRequest, TrainStage, run_training,
};

const TASK: &str = "synthetic_pick";

/// `n` scripted pick-and-place episodes of a box at random places, as `tvve data synth`
/// writes them.
fn synthetic_episodes(root: &Path, n: usize) {
    let mut rng = SeededRng::new(5);
    for i in 0..n {
        let (x, y) = (rng.uniform(0.0, 0.35), rng.uniform(-0.25, 0.0));
        let (px, py) = (rng.uniform(0.0, 0.35), rng.uniform(0.1, 0.3));
        let half = [0.03, 0.03, 0.03];
        let scene = TabletopScene::table_and_box(x, y, half, [0.8, 0.2, 0.2]);
        let script = pick_and_place(x, y, TABLE_TOP_Z + 2.0 * half[2], px, py);
        let record = record_episode(
            &script,
            64,
            |cam| {
                let f = scene.render("synthetic", cam);
                (f.rgb, f.depth)
            },
            vec!["pick up the red box".to_string()],
            0,
        )
        .unwrap();
        let dir = root
            .join(TASK)
            .join("all_variations/episodes")
            .join(format!("episode{i}"));
        write_episode(&dir, &record).unwrap();
    }
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("tvve-pipeline-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn request(data: &Path, out: &Path, stages: Vec<StagePlan>) -> TrainRequest {
    TrainRequest {
        config: "tiny".into(),
        data: data.to_path_buf(),
        out: out.to_path_buf(),
        held_out: HeldOut::Fraction(0.2),
        val_max: 4,
        stages,
        batch: 2,
        lr: None,
        seed: 3,
        augment: true,
        micro_batches: 1,
        resume: false,
        keep_checkpoints: 0,
        device: Device::flex(),
    }
}

fn plan(stage: TrainStage, steps: usize) -> StagePlan {
    StagePlan {
        stage,
        steps,
        checkpoint_every: steps,
        val_every: 1,
    }
}

/// One progress report, reduced to what the test compares.
#[derive(Debug, PartialEq)]
enum Seen {
    Loaded {
        tasks: Vec<String>,
        validation: usize,
    },
    StartingFrom(PathBuf),
    Started(u8, usize),
    Step,
    Round,
    Finished(u8),
}

#[test]
fn three_stages_in_one_call_each_from_the_last_checkpoint() {
    let dir = scratch("stages");
    let (data, run) = (dir.join("data"), dir.join("run"));
    synthetic_episodes(&data, 5);
    let stages = vec![
        plan(TrainStage::FixedViews, 2),
        plan(TrainStage::ViewPolicy, 1),
        plan(TrainStage::FineTune, 2),
    ];
    let mut seen = Vec::new();
    let mut plots = 0;
    let outcome = run_training(&request(&data, &run, stages), &mut |p| match p {
        TrainProgress::Loading { .. } => {}
        TrainProgress::Loaded {
            tasks, validation, ..
        } => seen.push(Seen::Loaded {
            tasks: tasks.to_vec(),
            validation,
        }),
        TrainProgress::StartingFrom { checkpoint } => {
            seen.push(Seen::StartingFrom(checkpoint.to_path_buf()))
        }
        TrainProgress::StageStarted { stage, steps, .. } => {
            seen.push(Seen::Started(stage.number(), steps))
        }
        TrainProgress::Step(_) => seen.push(Seen::Step),
        TrainProgress::Round(_) => seen.push(Seen::Round),
        TrainProgress::StageFinished { stage, .. } => seen.push(Seen::Finished(stage.number())),
        TrainProgress::Plotted { .. } => plots += 1,
    })
    .unwrap();

    // One of the five episodes is held out; its keyframes are the validation samples.
    let Seen::Loaded { tasks, validation } = &seen[0] else {
        panic!("{seen:?}")
    };
    assert_eq!(tasks, &[TASK.to_string()]);
    assert!(*validation >= 1, "{seen:?}");
    let stage1 = checkpoint::step_dir(&run, 1, 2);
    let stage2 = checkpoint::step_dir(&run, 2, 1);
    let stage3 = checkpoint::step_dir(&run, 3, 2);
    assert_eq!(
        seen[1..],
        [
            Seen::Started(1, 2),
            Seen::Step,
            Seen::Step,
            Seen::Finished(1),
            Seen::StartingFrom(stage1.clone()),
            Seen::Started(2, 1),
            Seen::Round,
            Seen::Finished(2),
            Seen::StartingFrom(stage2.clone()),
            Seen::Started(3, 2),
            Seen::Step,
            Seen::Step,
            Seen::Finished(3),
        ]
    );
    assert_eq!(
        outcome.checkpoints,
        [
            (TrainStage::FixedViews, stage1),
            (TrainStage::ViewPolicy, stage2),
            (TrainStage::FineTune, stage3.clone()),
        ]
    );
    assert_eq!(checkpoint::latest(&run).unwrap(), Some(stage3));
    // Validated stages keep a best checkpoint; the run folder loads as a policy.
    assert!(outcome.best.is_some(), "{outcome:?}");
    let loaded = tvve_run::TrainedRun::load(&run, &Device::flex()).unwrap();
    assert_eq!(loaded.tasks, [TASK]);
    let metrics = std::fs::read_to_string(run.join("metrics.jsonl")).unwrap();
    assert!(metrics.contains("\"kind\":\"validation\""));
    assert!(
        outcome.plots.contains(&run.join("losses.svg")),
        "{outcome:?}"
    );
    // Each stage draws at least its own loss or reward plot.
    assert!(plots >= 3, "{plots}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn refuses_no_stage_and_a_resumed_stage_2() {
    let dir = scratch("refuse");
    let e = run_training(&request(&dir, &dir, Vec::new()), &mut |_| {}).unwrap_err();
    assert!(e.to_string().contains("no stage"), "{e}");
    let data = dir.join("data");
    synthetic_episodes(&data, 1);
    let mut r = request(
        &data,
        &dir.join("run"),
        vec![plan(TrainStage::ViewPolicy, 1)],
    );
    r.resume = true;
    let e = run_training(&r, &mut |_| {}).unwrap_err();
    assert!(e.to_string().contains("cannot --resume"), "{e}");
    // Stage 2 without a stage-1 checkpoint says what it needs.
    r.resume = false;
    let e = run_training(&r, &mut |_| {}).unwrap_err();
    assert!(e.to_string().contains("stage 2 needs a checkpoint"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Stages 1 -> 2 -> 3 called one by one, as a caller of the stage functions writes them: a
/// model seeded afresh per stage, stages 2 and 3 loading the latest checkpoint.
fn stages_by_hand(data_dir: &Path, run: &Path) -> Vec<f32> {
    use std::sync::Arc;
    use tvve_model::ModelConfig;
    use tvve_model::pipeline::Tvve;
    use tvve_train::dataset::Dataset;
    use tvve_train::ppo::{PpoOptions, train_ppo};
    use tvve_train::train::{TrainOptions, Validation, train_supervised};
    use tvve_train::validation::subset;

    let config = ModelConfig::tiny();
    let (data, val) = Dataset::load_split(data_dir, 0.2).unwrap();
    tvve_run::folder::write_run_files(run, &config, &data.vocabulary, &data.tasks).unwrap();
    let fresh = || {
        let device = Device::flex().autodiff();
        device.seed(3);
        Tvve::new(&config, data.vocabulary.len(), &device)
    };
    let latest = |model: Tvve| {
        let dir = checkpoint::latest(run).unwrap().unwrap();
        checkpoint::load_weights(model, &dir).unwrap()
    };
    let supervised = |options: TrainOptions, model: Tvve| {
        let options = TrainOptions {
            seed: 3,
            checkpoint_every: 2,
            micro_batches: 1,
            validation: Some(Validation {
                samples: Arc::new(subset(&val, 4)),
                every: 1,
            }),
            ..options
        };
        train_supervised(run, &config, &data, model, &options, false, |_| {}).unwrap();
    };
    supervised(TrainOptions::stage1(2, 2), fresh());
    let ppo = PpoOptions {
        seed: 3,
        checkpoint_every: 1,
        ..PpoOptions::official(1, 2)
    };
    train_ppo(run, &config, &data, latest(fresh()), &ppo, |_| {}).unwrap();
    supervised(TrainOptions::stage3(2, 2), latest(fresh()));
    let dir = checkpoint::latest(run).unwrap().unwrap();
    checkpoint::parameter_values(&checkpoint::load_weights(fresh(), &dir).unwrap())
}

#[test]
fn the_pipeline_trains_exactly_as_the_stages_called_one_by_one() {
    let dir = scratch("exact");
    let data = dir.join("data");
    synthetic_episodes(&data, 5);
    let stages = vec![
        plan(TrainStage::FixedViews, 2),
        plan(TrainStage::ViewPolicy, 1),
        plan(TrainStage::FineTune, 2),
    ];
    let run = dir.join("pipeline");
    let mut request = request(&data, &run, stages);
    request.stages[1].checkpoint_every = 1;
    run_training(&request, &mut |_| {}).unwrap();
    let latest = checkpoint::latest(&run).unwrap().unwrap();
    let device = Device::flex();
    let (config, vocabulary, _) = tvve_run::folder::read_run_files(&run).unwrap();
    let model = tvve_model::pipeline::Tvve::new(&config, vocabulary.len(), &device);
    let pipeline = checkpoint::parameter_values(&checkpoint::load_weights(model, &latest).unwrap());
    let by_hand = stages_by_hand(&data, &dir.join("by-hand"));
    assert_eq!(pipeline.len(), by_hand.len());
    assert!(
        pipeline == by_hand,
        "the pipeline's weights differ from the stages' own"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
