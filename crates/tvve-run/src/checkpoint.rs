//! Checkpoints: `RUN/checkpoints/stageS-step-NNNNNNNN/{model.safetensors, model.burnpack,
//! optimizer.burnpack, state.json}` plus `RUN/checkpoints/latest` naming the newest.
//! `model.safetensors` is the portable weights file (names = module paths); `model.burnpack`
//! holds the same tensors with burn's parameter ids, which the optimizer state is keyed by, so
//! a resumed run continues with its Adam/LAMB moments instead of silently restarting them.
//! Every file is written to a temporary name and renamed into place ([`crate::atomic`]), and
//! `latest` is replaced last, so a crash at any point leaves the previous checkpoint intact and
//! `latest` pointing at a complete one.
//! With validation, `RUN/checkpoints/stageS-best/` holds the checkpoint with the best held-out
//! metrics so far (its `validation.json` says which) and `RUN/checkpoints/best` names it.
//! [`prune`] keeps the newest few step checkpoints of a stage, so that a long run does not fill
//! the disk (an 18-task `quick` run of 18,000 steps would otherwise keep 90 of 48 MB).

use std::fs;
use std::path::{Path, PathBuf};

use burn::module::Module;
use burn::store::{ModuleRecord, ModuleSnapshot, SafetensorsStore, burn_pack};
use burn::tensor::{Bytes, DType};
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use tvve_model::pipeline::Tvve;

use crate::atomic::write_atomic;
use crate::error::RunError;

/// What, besides the weights and the optimizer, a run needs to continue exactly.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrainState {
    /// Stage (1, 2 or 3).
    pub stage: u8,
    /// Steps completed in this stage.
    pub step: usize,
    /// The run's seed (every random choice is a function of seed and step).
    pub seed: u64,
    /// Total steps the stage was started with.
    pub total_steps: usize,
}

/// Which checkpoint of a run to load.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum CheckpointChoice {
    /// The newest (`checkpoints/latest`).
    #[default]
    Latest,
    /// The best by held-out validation (`checkpoints/best`).
    Best,
}

impl std::str::FromStr for CheckpointChoice {
    type Err = RunError;

    fn from_str(s: &str) -> Result<Self, RunError> {
        match s {
            "latest" => Ok(CheckpointChoice::Latest),
            "best" => Ok(CheckpointChoice::Best),
            other => Err(RunError::Option {
                option: "--checkpoint".into(),
                message: format!("`{other}`: expected latest or best"),
            }),
        }
    }
}

/// The files of a complete checkpoint.
pub const CHECKPOINT_FILES: [&str; 4] = [
    "model.safetensors",
    "model.burnpack",
    "optimizer.burnpack",
    "state.json",
];

/// The model's weights as safetensors bytes.
pub fn model_bytes(model: &Tvve) -> Result<Vec<u8>, RunError> {
    let mut store = SafetensorsStore::from_bytes(None);
    model
        .save_into(&mut store)
        .map_err(|e| RunError::Checkpoint(format!("serialising weights: {e}")))?;
    store
        .get_bytes()
        .map_err(|e| RunError::Checkpoint(format!("serialising weights: {e}")))
}

/// Loads safetensors weights into `model`.
pub fn load_model_bytes(model: &mut Tvve, bytes: Vec<u8>, origin: &Path) -> Result<(), RunError> {
    let mut store = SafetensorsStore::from_bytes(Some(bytes));
    model
        .load_from(&mut store)
        .map_err(|e| RunError::Checkpoint(format!("{}: {e}", origin.display())))?;
    Ok(())
}

/// The model's parameters with their ids (burnpack bytes).
pub fn model_record_bytes(model: &Tvve) -> Result<Vec<u8>, RunError> {
    let bytes = model
        .clone()
        .into_record()
        .into_bytes()
        .map_err(|e| RunError::Checkpoint(format!("serialising weights: {e}")))?;
    Ok(bytes.to_vec())
}

/// Loads the weights of checkpoint folder `dir` (its `model.burnpack`) into `model`; errors
/// name the file.
pub fn load_weights(model: Tvve, dir: &Path) -> Result<Tvve, RunError> {
    let path = dir.join("model.burnpack");
    let bytes = fs::read(&path).map_err(|e| RunError::io(&path, e))?;
    load_model_record(model, bytes, &path)
}

/// Loads a burnpack record (weights and parameter ids) into `model`; `origin` names it in
/// errors.
pub fn load_model_record(model: Tvve, bytes: Vec<u8>, origin: &Path) -> Result<Tvve, RunError> {
    let bad =
        |e: &dyn std::fmt::Display| RunError::Checkpoint(format!("{}: {e}", origin.display()));
    // Shared, so that the second reader below costs no copy.
    let bytes = Bytes::from_bytes_vec(bytes).shared();
    // burn loads a tensor of another dtype into a float parameter with a panic ("Expected
    // float dtype, got I32": one corrupted letter of the metadata), so the dtypes are checked
    // first. Reading is lazy: only the header and metadata are parsed, tensors are views.
    let tensors = burn_pack::Reader::from_bytes(bytes.clone())
        .and_then(burn_pack::Reader::into_tensors)
        .map_err(|e| bad(&e))?;
    let dtypes = float_dtypes(&model);
    if let Some(t) = tensors.iter().find(|t| !dtypes.contains(&t.dtype)) {
        return Err(bad(&format!(
            "tensor `{}` is {:?}, the model's parameters are {dtypes:?}",
            t.name, t.dtype
        )));
    }
    let record = ModuleRecord::from_bytes(bytes).map_err(|e| bad(&e))?;
    model.try_load_record(record).map_err(|e| bad(&e))
}

/// The dtypes of a module's float parameters.
fn float_dtypes<M: Module>(model: &M) -> Vec<DType> {
    struct Dtypes(Vec<DType>);
    impl burn::module::ModuleVisitor for Dtypes {
        fn visit_float<const D: usize>(
            &mut self,
            param: &burn::module::Param<burn::tensor::Tensor<D>>,
        ) {
            let dtype = param.val().dtype();
            if !self.0.contains(&dtype) {
                self.0.push(dtype);
            }
        }
    }
    let mut d = Dtypes(Vec::new());
    model.visit(&mut d);
    d.0
}

/// The folder of the checkpoint at `step`.
pub fn step_dir(run: &Path, stage: u8, step: usize) -> PathBuf {
    run.join("checkpoints")
        .join(format!("stage{stage}-step-{step:08}"))
}

/// The four files of a checkpoint, each written atomically, into `dir`.
fn write_files(
    dir: &Path,
    model: &Tvve,
    optimizer: &[u8],
    state: &TrainState,
) -> Result<(), RunError> {
    fs::create_dir_all(dir).map_err(|e| RunError::io(dir, e))?;
    write_atomic(&dir.join("model.safetensors"), &model_bytes(model)?)?;
    write_atomic(&dir.join("model.burnpack"), &model_record_bytes(model)?)?;
    write_atomic(&dir.join("optimizer.burnpack"), optimizer)?;
    let json = serde_json::to_vec_pretty(state).expect("TrainState serialises");
    write_atomic(&dir.join("state.json"), &json)
}

/// Writes a checkpoint and then points `latest` at it.
pub fn save(
    run: &Path,
    model: &Tvve,
    optimizer: &[u8],
    state: &TrainState,
) -> Result<PathBuf, RunError> {
    let dir = step_dir(run, state.stage, state.step);
    write_files(&dir, model, optimizer, state)?;
    let name = dir
        .file_name()
        .expect("step dir has a name")
        .to_string_lossy()
        .into_owned();
    write_atomic(&run.join("checkpoints").join("latest"), name.as_bytes())?;
    Ok(dir)
}

/// Step checkpoints a stage keeps by default ([`prune`]): enough to step back from a bad last
/// one, and each stage's last one, which the next stage starts from, is always among them.
pub const DEFAULT_KEEP: usize = 3;

/// Deletes stage `stage`'s step checkpoints (`stageS-step-N/`) but the newest `keep` by step;
/// `keep` 0 keeps all. The one `checkpoints/latest` names is never deleted, whatever its step
/// (call this after [`save`] has pointed `latest` at the new one), nor are other stages' or the
/// best checkpoints (`stageS-best/` is no step folder). Returns the folders removed, oldest
/// first.
pub fn prune(run: &Path, stage: u8, keep: usize) -> Result<Vec<PathBuf>, RunError> {
    if keep == 0 {
        return Ok(Vec::new());
    }
    let root = run.join("checkpoints");
    let latest = match fs::read(root.join("latest")) {
        Ok(bytes) => Some(String::from_utf8_lossy(&bytes).trim().to_owned()),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => None,
        Err(e) => return Err(RunError::io(&root.join("latest"), e)),
    };
    let prefix = format!("stage{stage}-step-");
    let mut steps: Vec<(usize, String)> = Vec::new();
    for entry in fs::read_dir(&root).map_err(|e| RunError::io(&root, e))? {
        let entry = entry.map_err(|e| RunError::io(&root, e))?;
        let name = entry.file_name().to_string_lossy().into_owned();
        let step = name
            .strip_prefix(&prefix)
            .filter(|digits| !digits.is_empty() && digits.bytes().all(|b| b.is_ascii_digit()))
            .and_then(|digits| digits.parse().ok());
        if let Some(step) = step
            && entry.path().is_dir()
        {
            steps.push((step, name));
        }
    }
    steps.sort();
    let old = steps.len().saturating_sub(keep);
    let mut removed = Vec::new();
    for (_, name) in steps.into_iter().take(old) {
        if latest.as_deref() == Some(name.as_str()) {
            continue;
        }
        let dir = root.join(&name);
        fs::remove_dir_all(&dir).map_err(|e| RunError::io(&dir, e))?;
        removed.push(dir);
    }
    Ok(removed)
}

/// Writes the stage's best-so-far checkpoint (replacing the previous best) with its
/// validation metrics (training's held-out errors, as `validation.json`), then points `best`
/// at it. `latest` is left alone.
pub fn save_best(
    run: &Path,
    model: &Tvve,
    optimizer: &[u8],
    state: &TrainState,
    metrics: &impl Serialize,
) -> Result<PathBuf, RunError> {
    let name = format!("stage{}-best", state.stage);
    let dir = run.join("checkpoints").join(&name);
    // Each file is replaced atomically, so every file is complete, but a crash between two
    // files can leave the weights of the new best beside the state of the previous one;
    // `validation.json` is written after the weights and names what they scored.
    write_files(&dir, model, optimizer, state)?;
    let m = serde_json::to_vec_pretty(metrics).expect("metrics serialise");
    write_atomic(&dir.join("validation.json"), &m)?;
    write_atomic(&run.join("checkpoints").join("best"), name.as_bytes())?;
    Ok(dir)
}

/// The validation metrics of stage `stage`'s best checkpoint (what [`save_best`] wrote), if it
/// has one.
pub fn read_best_metrics<M: DeserializeOwned>(
    run: &Path,
    stage: u8,
) -> Result<Option<M>, RunError> {
    let path = run
        .join("checkpoints")
        .join(format!("stage{stage}-best"))
        .join("validation.json");
    if !path.is_file() {
        return Ok(None);
    }
    let bytes = fs::read(&path).map_err(|e| RunError::io(&path, e))?;
    serde_json::from_slice(&bytes)
        .map(Some)
        .map_err(|e| RunError::Checkpoint(format!("{}: {e}", path.display())))
}

/// The checkpoint with the best validation metrics (of the newest stage that validated).
pub fn best(run: &Path) -> Result<Option<PathBuf>, RunError> {
    pointed(run, "best")
}

/// The newest complete checkpoint of a run, if any.
pub fn latest(run: &Path) -> Result<Option<PathBuf>, RunError> {
    pointed(run, "latest")
}

fn pointed(run: &Path, pointer_name: &str) -> Result<Option<PathBuf>, RunError> {
    let pointer = run.join("checkpoints").join(pointer_name);
    if !pointer.is_file() {
        return Ok(None);
    }
    let bytes = fs::read(&pointer).map_err(|e| RunError::io(&pointer, e))?;
    let bad = |why: String| RunError::Checkpoint(format!("{}: {why}", pointer.display()));
    let name = std::str::from_utf8(&bytes)
        .map_err(|e| bad(format!("not UTF-8 text (byte {})", e.valid_up_to())))?
        .trim();
    // One folder of `checkpoints/`: a corrupted pointer must not lead out of the run.
    if name.is_empty() || name == "." || name == ".." || name.contains(['/', '\\', '\0']) {
        let shown: String = name.chars().take(80).collect();
        return Err(bad(format!(
            "`{}` is not the name of a checkpoint folder",
            shown.escape_debug()
        )));
    }
    let dir = run.join("checkpoints").join(name);
    for file in CHECKPOINT_FILES {
        if !dir.join(file).is_file() {
            return Err(RunError::Checkpoint(format!(
                "{} names {}, which lacks {file}",
                pointer.display(),
                dir.display()
            )));
        }
    }
    Ok(Some(dir))
}

/// Reads `state.json` of a checkpoint folder.
pub fn read_state(dir: &Path) -> Result<TrainState, RunError> {
    let path = dir.join("state.json");
    let text = fs::read(&path).map_err(|e| RunError::io(&path, e))?;
    serde_json::from_slice(&text)
        .map_err(|e| RunError::Checkpoint(format!("{}: {e}", path.display())))
}

/// Reads a file of a checkpoint folder.
pub fn read_file(dir: &Path, name: &str) -> Result<Vec<u8>, RunError> {
    let path = dir.join(name);
    fs::read(&path).map_err(|e| RunError::io(&path, e))
}

/// Every float parameter's values of a module, concatenated in module order (for exact
/// comparisons: the safetensors bytes themselves are not canonical, their header order may
/// vary).
pub fn parameter_values<M: Module>(model: &M) -> Vec<f32> {
    struct Collect(Vec<f32>);
    impl burn::module::ModuleVisitor for Collect {
        fn visit_float<const D: usize>(
            &mut self,
            param: &burn::module::Param<burn::tensor::Tensor<D>>,
        ) {
            self.0.extend(
                param
                    .val()
                    .try_to_vec_as::<f32>()
                    .expect("parameters read back as f32"),
            );
        }
    }
    let mut c = Collect(Vec::new());
    model.visit(&mut c);
    c.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn latest_ignores_a_checkpoint_folder_that_was_never_pointed_to() {
        let run = std::env::temp_dir().join(format!("tvve-latest-{}", std::process::id()));
        let a = step_dir(&run, 1, 10);
        fs::create_dir_all(&a).unwrap();
        for f in CHECKPOINT_FILES {
            fs::write(a.join(f), b"x").unwrap();
        }
        write_atomic(&run.join("checkpoints/latest"), b"stage1-step-00000010").unwrap();
        // A crash while writing step 20: its folder exists, half full, latest not yet moved.
        let b = step_dir(&run, 1, 20);
        fs::create_dir_all(&b).unwrap();
        fs::write(b.join("model.safetensors"), b"partial").unwrap();
        assert_eq!(latest(&run).unwrap(), Some(a));
        fs::remove_dir_all(&run).unwrap();
    }

    /// A run folder with step checkpoints `steps` of `stage` (files "x"), a best folder, and
    /// `latest` naming `latest_step`.
    fn fake_run(name: &str, stage: u8, steps: &[usize], latest_step: usize) -> PathBuf {
        let run = std::env::temp_dir().join(format!("tvve-prune-{name}-{}", std::process::id()));
        let _ = fs::remove_dir_all(&run);
        for &step in steps {
            let dir = step_dir(&run, stage, step);
            fs::create_dir_all(&dir).unwrap();
            for f in CHECKPOINT_FILES {
                fs::write(dir.join(f), b"x").unwrap();
            }
        }
        fs::create_dir_all(run.join("checkpoints/stage1-best")).unwrap();
        let latest = format!("stage{stage}-step-{latest_step:08}");
        write_atomic(&run.join("checkpoints/latest"), latest.as_bytes()).unwrap();
        run
    }

    fn names(run: &Path) -> Vec<String> {
        let mut names: Vec<String> = fs::read_dir(run.join("checkpoints"))
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        names
    }

    #[test]
    fn prune_keeps_the_newest_of_the_stage_by_step_and_what_is_pointed_to() {
        // Steps out of name order (100 sorts before 20 as text) and a stage-2 folder.
        let run = fake_run("newest", 1, &[5, 20, 100, 40, 60], 100);
        fs::create_dir_all(step_dir(&run, 2, 1)).unwrap();
        let removed = prune(&run, 1, 2).unwrap();
        assert_eq!(
            removed,
            vec![
                step_dir(&run, 1, 5),
                step_dir(&run, 1, 20),
                step_dir(&run, 1, 40)
            ]
        );
        assert_eq!(
            names(&run),
            [
                "latest",
                "stage1-best",
                "stage1-step-00000060",
                "stage1-step-00000100",
                "stage2-step-00000001"
            ]
        );
        assert_eq!(latest(&run).unwrap(), Some(step_dir(&run, 1, 100)));
        // Nothing more to do; 0 keeps all.
        assert!(prune(&run, 1, 2).unwrap().is_empty());
        assert!(prune(&run, 1, 0).unwrap().is_empty());
        fs::remove_dir_all(&run).unwrap();
    }

    #[test]
    fn prune_never_deletes_the_checkpoint_latest_names() {
        // `latest` names an older step than the newest folder (a crash left step 30 half
        // written): keeping one keeps both, the newest by step and the one latest names.
        let run = fake_run("pointed", 3, &[10, 20, 30], 20);
        fs::remove_file(step_dir(&run, 3, 30).join("state.json")).unwrap();
        prune(&run, 3, 1).unwrap();
        assert_eq!(
            names(&run),
            [
                "latest",
                "stage1-best",
                "stage3-step-00000020",
                "stage3-step-00000030"
            ]
        );
        assert_eq!(latest(&run).unwrap(), Some(step_dir(&run, 3, 20)));
        fs::remove_dir_all(&run).unwrap();
    }
}
