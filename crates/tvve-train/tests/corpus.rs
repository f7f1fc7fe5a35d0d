//! The committed corpus of hand-made bad run-folder files (`tests/corpus/`,
//! written by `tests/corpus/make_corpus.py`): weights (`model.burnpack`), `state.json`, the
//! `latest` pointer, `config.toml`, `vocabulary.json` and `tasks.json`. Each replaces its file
//! in a fresh run folder of an untrained tiny model, and loading must fail with a
//! [`TrainError`] naming that folder and containing the expected substring
//! (`tests/corpus/expected.tsv`: file, the file it replaces, expected substring).

use std::path::{Path, PathBuf};

use burn::tensor::Device;
use tvve_model::ModelConfig;
use tvve_model::pipeline::Tvve;
use tvve_model::text::Vocabulary;
use tvve_train::TrainError;
use tvve_train::checkpoint::{TrainState, latest, load_weights, read_state, save};
use tvve_train::run::{read_run_files, write_run_files};

/// A run folder with one checkpoint; the run, the checkpoint folder and the model.
fn run_folder() -> (PathBuf, PathBuf, Tvve) {
    let run = std::env::temp_dir().join(format!("tvve-train-corpus-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&run);
    let config = ModelConfig::tiny();
    let vocabulary = Vocabulary::from_instructions(["open the drawer", "lift the red block"]);
    let tasks = vec!["open_drawer".to_string(), "pick_and_lift".to_string()];
    write_run_files(&run, &config, &vocabulary, &tasks).unwrap();
    let model = Tvve::new(&config, vocabulary.len(), &Device::flex());
    let state = TrainState {
        stage: 1,
        step: 20,
        seed: 7,
        total_steps: 100,
    };
    let dir = save(&run, &model, b"optimizer state", &state).unwrap();
    (run, dir, model)
}

#[test]
fn every_corpus_input_gives_its_error() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/corpus");
    let manifest = std::fs::read_to_string(root.join("expected.tsv")).unwrap();
    let (run, dir, model) = run_folder();
    let mut checked = Vec::new();
    let mut wrong = Vec::new();
    for line in manifest
        .lines()
        .filter(|l| !l.starts_with('#') && !l.is_empty())
    {
        let [file, target, expected] = line.splitn(3, '\t').collect::<Vec<_>>()[..] else {
            panic!("bad manifest line: {line}");
        };
        let path = match target {
            "model.burnpack" | "state.json" => dir.join(target),
            "latest" => run.join("checkpoints/latest"),
            _ => run.join(target),
        };
        let original = std::fs::read(&path).unwrap();
        std::fs::copy(root.join(file), &path).unwrap();
        let result: Result<(), TrainError> = match target {
            "model.burnpack" => load_weights(model.clone(), &dir).map(drop),
            "state.json" => read_state(&dir).map(drop),
            "latest" => latest(&run).map(drop),
            _ => read_run_files(&run).map(drop),
        };
        std::fs::write(&path, original).unwrap();
        let got = match result {
            Ok(()) => "<loaded without an error>".to_string(),
            Err(e) => e.to_string(),
        };
        if !got.contains(expected) || !got.contains(&path.display().to_string()) {
            wrong.push(format!("{file}: expected `{expected}`, got `{got}`"));
        }
        checked.push(file.to_string());
    }
    std::fs::remove_dir_all(&run).unwrap();
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
    assert!(checked.len() >= 30, "{} corpus entries", checked.len());
    for sub in [
        "burnpack",
        "state",
        "latest",
        "vocabulary",
        "tasks",
        "config",
    ] {
        for entry in std::fs::read_dir(root.join(sub)).unwrap() {
            let name = format!("{sub}/{}", entry.unwrap().file_name().to_string_lossy());
            assert!(checked.contains(&name), "{name} is not in expected.tsv");
        }
    }
}
