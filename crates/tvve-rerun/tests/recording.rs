//! A recording of two real inference steps (an untrained `small` model on the renderer's
//! procedural tabletop), read back with the SDK's own decoder: every entity the viewer needs is
//! in the file, on the three timelines, once per step.

use std::collections::{BTreeMap, BTreeSet};

use burn::tensor::Device;
use re_chunk::Chunk;
use re_log_encoding::rrd::DecoderApp;
use tvve_geom::SceneBounds;
use tvve_model::ModelConfig;
use tvve_model::pipeline::{
    Language, Observation, StepContext, StepObserver, StepOptions, Tvve, ViewSource,
};
use tvve_model::text::Vocabulary;
use tvve_rerun::RerunRecording;

const INSTRUCTION: &str = "pick up the red block";

fn observation(config: &ModelConfig, vocabulary: &Vocabulary, seed: u64) -> Observation {
    let e = vocabulary.encode(INSTRUCTION, config.text.max_tokens);
    Observation {
        cloud: tvve_render::scene::tabletop_cloud(seed, 64).unwrap(),
        proprio: vec![1.0, 0.04, 0.04],
        language: Language::Tokens {
            ids: e.ids,
            pad: e.pad,
        },
        task: 0,
    }
}

/// Entity path -> (rows, timelines) over every chunk of the file.
fn read_back(path: &std::path::Path) -> BTreeMap<String, (usize, BTreeSet<String>)> {
    let file = std::io::BufReader::new(std::fs::File::open(path).unwrap());
    let mut entities: BTreeMap<String, (usize, BTreeSet<String>)> = BTreeMap::new();
    for msg in DecoderApp::decode_eager(file).unwrap() {
        if let rerun::log::LogMsg::ArrowMsg(_, arrow) = msg.unwrap() {
            let chunk = Chunk::from_arrow_msg(&arrow).unwrap();
            let entry = entities.entry(chunk.entity_path().to_string()).or_default();
            entry.0 += chunk.num_rows();
            entry
                .1
                .extend(chunk.timelines().keys().map(|t| t.to_string()));
        }
    }
    entities
}

#[test]
fn two_steps_are_recorded_and_read_back() {
    let config = ModelConfig::small();
    let vocabulary = Vocabulary::from_instructions([INSTRUCTION]);
    let model = Tvve::new(&config, vocabulary.len(), &Device::flex());
    let dir = std::env::temp_dir().join(format!("tvve-rerun-test-{}", std::process::id()));
    let path = dir.join("steps.rrd");
    let mut recording = RerunRecording::create(&path, "tvve_test")
        .unwrap()
        .with_point_budget(500);
    for (step, views) in [ViewSource::Fixed, ViewSource::Learned]
        .into_iter()
        .enumerate()
    {
        let obs = observation(&config, &vocabulary, 7 + step as u64);
        let options = StepOptions {
            views,
            ..StepOptions::inference(SceneBounds::RLBENCH)
        };
        let (action, trace) = model.act_traced(&config, &obs, &options).unwrap();
        let context = StepContext {
            task: "pick_and_lift",
            instruction: INSTRUCTION,
            episode: 3,
            step,
            views: views.name(),
        };
        recording.observe(&context, &obs, &action, &trace).unwrap();
    }
    recording.finish().unwrap();
    assert_eq!(recording.steps(), 2);
    drop(recording);

    let entities = read_back(&path);
    let names: BTreeSet<&str> = entities.keys().map(String::as_str).collect();
    let mut expected = vec![
        "/world/cloud".to_string(),
        "/world/stage1_point".into(),
        "/world/action".into(),
        "/world/action/point".into(),
        "/step".into(),
        "/timings/mvt1_ms".into(),
    ];
    for stage in ["stage1", "stage2"] {
        for k in 0..3 {
            for leaf in ["", "/rgb", "/heatmap"] {
                expected.push(format!("/world/{stage}/view_{k}{leaf}"));
            }
        }
    }
    for e in &expected {
        assert!(
            names.contains(e.as_str()),
            "{e} missing; the file has {names:?}"
        );
    }
    let timelines: BTreeSet<String> = ["step", "episode", "episode_step"].map(String::from).into();
    for entity in ["/world/cloud", "/world/stage2/view_0/rgb", "/step"] {
        let (rows, lines) = &entities[entity];
        assert_eq!(*rows, 2, "{entity}: one row per step");
        // The SDK adds its own wall-clock `log_time`.
        assert!(lines.is_superset(&timelines), "{entity}: {lines:?}");
    }
    let size = std::fs::metadata(&path).unwrap().len();
    assert!(size > 10_000, "{size} bytes");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn an_unwritable_path_is_an_error_naming_it() {
    let file = std::env::temp_dir().join(format!("tvve-rerun-blocker-{}", std::process::id()));
    std::fs::write(&file, b"not a folder").unwrap();
    let err = RerunRecording::create(&file.join("steps.rrd"), "tvve_test")
        .err()
        .expect("a file where the folder should be");
    assert!(err.to_string().contains("tvve-rerun-blocker"), "{err}");
    std::fs::remove_file(&file).unwrap();
}
