//! Loading a run folder and its checkpoints fuzzed for a bounded time: the
//! weights (`model.burnpack` through [`load_model_record`], what `tvve eval`, `tvve serve` and
//! `--resume` load through [`tvve_train::checkpoint::load_weights`], and the portable
//! `model.safetensors` through [`load_model_bytes`]), and the small files around them
//! (`state.json`, the `latest` pointer, `config.toml`, `vocabulary.json`, `tasks.json`, read by
//! [`read_state`], [`latest`] and [`read_run_files`]).
//!
//! Proptest cases of mutated files of a real run folder (an untrained tiny model saved by
//! [`save`], in `/dev/shm` where there is one): bit flips, byte overwrites, insertions,
//! deletions, truncation, four bytes of a huge value, a number replaced by an edge value, a
//! line duplicated. Mutations of the weights fall in the header and metadata three times in
//! four (the tensor data behind them is not interpreted), and in a quarter of the cases a dtype
//! name of the metadata is first replaced by another (`F32` by `I32`, `QFloat`, ...). Every
//! case must return without a panic; every failure must be a [`TrainError`] naming the file
//! (never `Io`: the files are there and readable); weights that load must have the model's
//! shapes and dtype; and no single allocation may exceed [`load_bound`] of the file's size (a
//! counting global allocator measures each call), so a length in a header larger than the file
//! is an error before it is allocated.
//!
//! Cases: [`WEIGHT_CASES`] = 10,000 weights (2 ms each: a 750 KB checkpoint) and
//! [`FILE_CASES`] = 50,000 small files by default (`TVVE_FUZZ_CASES` overrides both); 27 s for
//! both (they run in parallel) in the dev profile on a 2-core machine (40,000 and 300,000 found
//! nothing more). Run: `cargo test -p tvve-train --test fuzz_checkpoint`.
//!
//! Seeds (`tvve-geom/tests/fuzz_support/seeds.rs`): first the cases that failed before, from
//! `proptest-regressions/fuzz_checkpoint/` (committed), then the cases of a fixed seed (the same on
//! every run) and those of the day's seed: `TVVE_FUZZ_SEED`, else today's UTC date as
//! `YYYYMMDD` (`.ci/run` prints the one it uses). The case counts are per seed. A failure
//! names its seed; replay it with
//! `TVVE_FUZZ_SEED=<seed> cargo test --release --all-features -p tvve-train --test fuzz_checkpoint`
//! (which appends the failing case to the regressions file: commit it).

use std::path::{Path, PathBuf};

use burn::module::{Module, ModuleVisitor, Param};
use burn::tensor::{Device, Tensor};
use proptest::prelude::*;
use tvve_model::ModelConfig;
use tvve_model::pipeline::Tvve;
use tvve_model::text::Vocabulary;
use tvve_train::TrainError;
use tvve_train::checkpoint::{
    TrainState, latest, load_model_bytes, load_model_record, read_state, save,
};
use tvve_train::run::{read_run_files, write_run_files};

// One copy of the fuzz support serves tvve-geom, tvve-serve, tvve-model and tvve-train.
#[path = "../../tvve-geom/tests/fuzz_support/mod.rs"]
mod fuzz_support;

use fuzz_support::{Mutation, apply_within, count, largest_allocation, mutations};

/// Cases of the weights (a load of a 750 KB checkpoint costs about 2 ms).
const WEIGHT_CASES: u32 = 10_000;
/// Cases of the small files.
const FILE_CASES: u32 = 50_000;

/// The allocation bound of loading a file of `len` bytes: the file itself, each tensor copied
/// once into the model (at most the file's size), twice for headroom, plus 1 MiB for the
/// fixed parts (metadata tables, the model's own structures).
fn load_bound(len: usize) -> usize {
    2 * len + (1 << 20)
}

/// A run folder with an untrained tiny model and one checkpoint, under `name`.
fn run_folder(name: &str) -> (PathBuf, PathBuf, Tvve) {
    let run = fuzz_support::scratch_dir(name);
    let config = ModelConfig::tiny();
    let vocabulary = Vocabulary::from_instructions(["open the drawer", "lift the red block"]);
    let tasks = vec!["open_drawer".to_string(), "pick_and_lift".to_string()];
    write_run_files(&run, &config, &vocabulary, &tasks).unwrap();
    let device = Device::flex();
    let model = Tvve::new(&config, vocabulary.len(), &device);
    let state = TrainState {
        stage: 1,
        step: 20,
        seed: 7,
        total_steps: 100,
    };
    let dir = save(&run, &model, b"optimizer state", &state).unwrap();
    (run, dir, model)
}

/// Every float parameter's dtype and shape, in module order.
fn layout(model: &Tvve) -> Vec<String> {
    struct Shapes(Vec<String>);
    impl ModuleVisitor for Shapes {
        fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<D>>) {
            let t = param.val();
            self.0.push(format!("{:?} {:?}", t.dtype(), t.shape()));
        }
    }
    let mut s = Shapes(Vec::new());
    model.visit(&mut s);
    s.0
}

/// A failure must name `file` and not be an i/o error.
fn named(e: &TrainError, file: &Path) -> Result<(), TestCaseError> {
    let msg = e.to_string();
    // Counted by file and the last line of the message (TOML errors quote the line first).
    let what = msg.replace(&file.display().to_string(), "FILE");
    let what = what
        .lines()
        .last()
        .unwrap_or("")
        .rsplit(": ")
        .next()
        .unwrap_or("");
    count(&format!(
        "{}: {}",
        file.file_name().unwrap().to_string_lossy(),
        what.split(['`', '(', '"']).next().unwrap_or("")
    ));
    prop_assert!(!matches!(e, TrainError::Io { .. }), "{e:?}");
    prop_assert!(msg.contains(&file.display().to_string()), "{msg}");
    Ok(())
}

/// dtype names of burnpack (CBOR text) and safetensors (JSON) metadata, for [`swap_dtype`].
const DTYPES: [&str; 12] = [
    "F32", "I32", "U32", "F16", "BF16", "F64", "I64", "U8", "Bool", "BOOL", "QFloat", "Flex32",
];

/// A case: which file, its mutations, whether they stay within the first `head` bytes, and
/// maybe a dtype name replaced by another (occurrence, new name).
#[derive(Debug, Clone)]
struct Case {
    which: usize,
    edits: Vec<Mutation>,
    head_only: bool,
    swap: Option<(prop::sample::Index, prop::sample::Index)>,
}

fn case(files: usize) -> impl Strategy<Value = Case> {
    let index = any::<prop::sample::Index>;
    let swap = prop::option::weighted(0.25, (index(), index()));
    (0..files, mutations(), prop::bool::weighted(0.75), swap).prop_map(
        |(which, edits, head_only, swap)| Case {
            which,
            edits,
            head_only,
            swap,
        },
    )
}

/// Replaces one dtype name of `bytes[..head]` (the occurrence `at` picks) with `to`'s.
fn swap_dtype(bytes: &mut Vec<u8>, head: usize, at: prop::sample::Index, to: prop::sample::Index) {
    let head = head.min(bytes.len());
    let found: Vec<(usize, usize)> = (0..head)
        .filter_map(|i| {
            let d = DTYPES
                .iter()
                .find(|d| bytes[i..head].starts_with(d.as_bytes()))?;
            Some((i, d.len()))
        })
        .collect();
    if found.is_empty() {
        return;
    }
    let (i, n) = found[at.index(found.len())];
    bytes.splice(i..i + n, DTYPES[to.index(DTYPES.len())].bytes());
}

/// Bytes before the tensor data of a burnpack (header and CBOR metadata, rounded up to 256)
/// or a safetensors file (length and JSON header).
fn head_len(bytes: &[u8], burnpack: bool) -> usize {
    if burnpack {
        let n = u32::from_le_bytes(bytes[6..10].try_into().unwrap()) as usize;
        (10 + n).div_ceil(256) * 256
    } else {
        8 + u64::from_le_bytes(bytes[..8].try_into().unwrap()) as usize
    }
}

#[test]
fn fuzz_checkpoint_weights() {
    let (run, dir, model) = run_folder("weights");
    let expected = layout(&model);
    let files = ["model.burnpack", "model.safetensors"];
    let bases: Vec<Vec<u8>> = files
        .iter()
        .map(|f| std::fs::read(dir.join(f)).unwrap())
        .collect();
    let heads: Vec<usize> = bases
        .iter()
        .zip([true, false])
        .map(|(b, burnpack)| head_len(b, burnpack))
        .collect();
    let cases = fuzz_support::cases(WEIGHT_CASES);
    fuzz_support::run("checkpoint weights", cases, case(files.len()), |c| {
        let mut bytes = bases[c.which].clone();
        if let Some((at, to)) = c.swap {
            swap_dtype(&mut bytes, heads[c.which], at, to);
        }
        let limit = c.head_only.then_some(heads[c.which]);
        c.edits
            .iter()
            .for_each(|m| apply_within(&mut bytes, m, limit));
        let origin = dir.join(files[c.which]);
        let len = bytes.len();
        let (result, largest) = largest_allocation(|| match c.which {
            0 => load_model_record(model.clone(), bytes, &origin),
            _ => {
                let mut m = model.clone();
                load_model_bytes(&mut m, bytes, &origin).map(|()| m)
            }
        });
        prop_assert!(
            largest <= load_bound(len),
            "allocated {largest} bytes for a {len}-byte {}",
            files[c.which]
        );
        match result {
            Ok(m) => {
                count("loaded");
                prop_assert_eq!(layout(&m), expected.clone());
            }
            Err(e) => named(&e, &origin)?,
        }
        Ok(())
    });
    std::fs::remove_dir_all(&run).unwrap();
}

#[test]
fn fuzz_run_files_and_checkpoint_metadata() {
    let (run, dir, _) = run_folder("metadata");
    let files = [
        dir.join("state.json"),
        run.join("checkpoints/latest"),
        run.join("config.toml"),
        run.join("vocabulary.json"),
        run.join("tasks.json"),
    ];
    let bases: Vec<Vec<u8>> = files.iter().map(|f| std::fs::read(f).unwrap()).collect();
    let cases = fuzz_support::cases(FILE_CASES);
    fuzz_support::run("run files", cases, case(files.len()), |c| {
        let mut bytes = bases[c.which].clone();
        c.edits
            .iter()
            .for_each(|m| apply_within(&mut bytes, m, None));
        let file = &files[c.which];
        std::fs::write(file, &bytes).unwrap();
        let (result, largest) = largest_allocation(|| match c.which {
            0 => read_state(&dir).map(|s| format!("{s:?}")),
            1 => latest(&run).map(|d| format!("{d:?}")),
            // What a policy then does with them: encode an instruction.
            _ => read_run_files(&run).map(|(c, v, t)| {
                let e = v.encode("open the red drawer", c.text.max_tokens);
                format!("{:?} {}", e.ids, t.len())
            }),
        });
        std::fs::write(file, &bases[c.which]).unwrap();
        prop_assert!(
            largest <= load_bound(bytes.len()),
            "allocated {largest} bytes for a {}-byte {}",
            bytes.len(),
            file.display()
        );
        match result {
            Ok(_) => count("ok"),
            Err(e) => named(&e, file)?,
        }
        Ok(())
    });
    std::fs::remove_dir_all(&run).unwrap();
}

/// The bug the dtype swaps found: one letter of a tensor's dtype changed (`F32` to `I32` or
/// `U32`, whose byte length the shape still matches) made burn panic while loading ("Expected
/// float dtype, got I32"). It is an error naming the file and the tensor now.
#[test]
fn a_changed_dtype_is_refused() {
    let (run, dir, model) = run_folder("dtype");
    let base = std::fs::read(dir.join("model.burnpack")).unwrap();
    let at = base.windows(4).position(|w| w == b"cF32").unwrap();
    for dtype in ["I32", "U32", "F16", "BF1"] {
        let mut bytes = base.clone();
        bytes[at + 1..at + 4].copy_from_slice(dtype.as_bytes());
        let origin = dir.join("model.burnpack");
        let e = load_model_record(model.clone(), bytes, &origin)
            .err()
            .unwrap_or_else(|| panic!("{dtype} loaded"))
            .to_string();
        assert!(e.contains(&origin.display().to_string()), "{e}");
        if dtype.ends_with("32") {
            let says = format!("is {dtype}, the model's parameters are [F32]");
            assert!(e.contains("tensor `") && e.contains(&says), "{e}");
        }
    }
    std::fs::remove_dir_all(&run).unwrap();
}
