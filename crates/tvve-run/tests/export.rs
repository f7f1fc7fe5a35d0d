//! `export_run`: the exported folder loads as a run with exactly the checkpoint's weights, says
//! where they came from, and refuses what would mix or lose files.

use std::path::{Path, PathBuf};

use burn::tensor::Device;
use tvve_model::ModelConfig;
use tvve_model::pipeline::Tvve;
use tvve_model::text::Vocabulary;
use tvve_run::checkpoint::{TrainState, parameter_values, save};
use tvve_run::export::{EXPORT_FILE, WEIGHTS_FILE, export_run, is_exported, read_export_info};
use tvve_run::folder::write_run_files;
use tvve_run::{CheckpointChoice, RunError, TrainedRun};

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("tvve-export-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

/// A tiny run with two checkpoints of differently seeded weights (steps 1 and 2; latest = 2).
fn two_checkpoint_run(dir: &Path) {
    let config = ModelConfig::tiny();
    let vocabulary = Vocabulary::from_instructions(["reach the red target"]);
    write_run_files(dir, &config, &vocabulary, &["reach_target".to_string()]).unwrap();
    let device = Device::flex();
    for step in [1, 2] {
        device.seed(step as u64);
        let model = Tvve::new(&config, vocabulary.len(), &device);
        let state = TrainState {
            stage: 1,
            step,
            seed: 0,
            total_steps: 2,
        };
        save(dir, &model, b"optimizer", &state).unwrap();
    }
}

#[test]
fn an_exported_run_loads_with_the_checkpoints_exact_weights() {
    let run = temp_dir("source");
    two_checkpoint_run(&run);
    let out = temp_dir("out");
    let info = export_run(&run, CheckpointChoice::Latest, &out).unwrap();
    assert_eq!(
        (info.checkpoint.as_str(), info.stage, info.step),
        ("stage1-step-00000002", 1, 2)
    );
    assert_eq!(read_export_info(&out).unwrap(), info);
    assert!(is_exported(&out) && !is_exported(&run));
    let mut files: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    files.sort();
    assert_eq!(
        files,
        [
            "config.toml",
            EXPORT_FILE,
            WEIGHTS_FILE,
            "tasks.json",
            "vocabulary.json"
        ]
    );
    assert_eq!(
        std::fs::metadata(out.join(WEIGHTS_FILE)).unwrap().len(),
        info.weights_bytes
    );

    let device = Device::flex();
    let trained = TrainedRun::load(&run, &device).unwrap();
    let exported = TrainedRun::load(&out, &device).unwrap();
    assert_eq!(exported.tasks, trained.tasks);
    assert_eq!(exported.checkpoint, out);
    let (a, b) = (
        parameter_values(&trained.model),
        parameter_values(&exported.model),
    );
    assert!(!a.is_empty() && a == b, "exported weights differ");
    // And not those of the older checkpoint: the export is of the one asked for.
    let older = {
        let model = Tvve::new(&trained.config, trained.vocabulary.len(), &device);
        tvve_run::checkpoint::load_weights(model, &tvve_run::checkpoint::step_dir(&run, 1, 1))
            .unwrap()
    };
    assert!(parameter_values(&older) != b);

    // An export has one checkpoint: `best` names it and refuses.
    let e = TrainedRun::load_checkpoint(&out, &device, CheckpointChoice::Best)
        .err()
        .expect("best of an export is refused");
    assert!(e.to_string().contains("stage1-step-00000002"), "{e}");
    for d in [run, out] {
        std::fs::remove_dir_all(d).unwrap();
    }
}

#[test]
fn export_refuses_a_used_folder_an_export_and_a_missing_best() {
    let run = temp_dir("refuse");
    two_checkpoint_run(&run);
    let out = temp_dir("refuse-out");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("notes.txt"), b"mine").unwrap();
    let e = export_run(&run, CheckpointChoice::Latest, &out).unwrap_err();
    assert!(
        matches!(&e, RunError::Option { option, .. } if option == "--out"),
        "{e}"
    );
    assert!(e.to_string().contains("not empty"), "{e}");
    assert_eq!(std::fs::read(out.join("notes.txt")).unwrap(), b"mine");

    // No validation, so no best checkpoint.
    let empty = temp_dir("refuse-best");
    let e = export_run(&run, CheckpointChoice::Best, &empty).unwrap_err();
    assert!(e.to_string().contains("checkpoints/best"), "{e}");

    let first = temp_dir("refuse-first");
    export_run(&run, CheckpointChoice::Latest, &first).unwrap();
    let e = export_run(&first, CheckpointChoice::Latest, &temp_dir("refuse-again")).unwrap_err();
    assert!(e.to_string().contains("exported run already"), "{e}");
    for d in [run, out, first] {
        std::fs::remove_dir_all(d).unwrap();
    }
    let _ = std::fs::remove_dir_all(empty);
}
