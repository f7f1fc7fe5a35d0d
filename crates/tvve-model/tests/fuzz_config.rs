//! Model config loading ([`ModelConfig::from_toml_file`], what `tvve train
//! --config FILE` and every run folder's `config.toml` go through) fuzzed for a bounded time.
//!
//! `FUZZ_CASES` proptest cases of mutated valid files (the shipped `quick`, `small` and `paper`
//! presets and `tiny`'s TOML): bit flips, byte overwrites, insertions, deletions, truncation,
//! four bytes of a huge value, a number replaced by an edge value (`0`, `-1`, `4294967296`,
//! `1e400`, `nan`, ...), a line duplicated; in half of the cases the result is then made ASCII so
//! that it gets past the UTF-8 check. Every case must return without a panic; every
//! failure must be a [`ModelError::Config`] naming the file; a config that loads must have
//! every size positive and within [`ModelConfig`]'s limits, and the derived quantities the
//! model and `tvve bench model` compute from it (patches, MAC estimate, proprioception) must not
//! overflow; and no single allocation may exceed [`toml_bound`] of the file's size (a counting
//! global allocator measures each call).
//!
//! Cases: 50,000 by default (`TVVE_FUZZ_CASES` overrides); 2 s in the dev profile on a 2-core
//! machine (one file write per case, in `/dev/shm` where there is one; 500,000 cases found
//! nothing more). Run: `cargo test -p tvve-model --test fuzz_config`.
//!
//! Seeds (`tvve-geom/tests/fuzz_support/seeds.rs`): first the cases that failed before, from
//! `proptest-regressions/fuzz_config/` (committed), then the cases of a fixed seed (the same on
//! every run) and those of the day's seed: `TVVE_FUZZ_SEED`, else today's UTC date as
//! `YYYYMMDD` (`.ci/run` prints the one it uses). The case counts are per seed. A failure
//! names its seed; replay it with
//! `TVVE_FUZZ_SEED=<seed> cargo test --release --all-features -p tvve-model --test fuzz_config`
//! (which appends the failing case to the regressions file: commit it).

use std::path::{Path, PathBuf};

use proptest::prelude::*;
use tvve_model::cost::step_macs;
use tvve_model::{ModelConfig, ModelError};

// One copy of the fuzz support serves tvve-geom, tvve-serve, tvve-model and tvve-train.
#[path = "../../tvve-geom/tests/fuzz_support/mod.rs"]
mod fuzz_support;

use fuzz_support::{Mutation, apply_all, count, largest_allocation, mutations};

const FUZZ_CASES: u32 = 50_000;

/// The allocation bound of reading and parsing a config: the text itself, and the parser's
/// tables of keys and values (a few dozen bytes per input byte at most), plus 64 KiB.
fn toml_bound(len: usize) -> usize {
    64 * len + (64 << 10)
}

fn bases() -> Vec<Vec<u8>> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("configs");
    let mut out: Vec<Vec<u8>> = ["quick.toml", "small.toml", "paper.toml"]
        .iter()
        .map(|f| std::fs::read(dir.join(f)).unwrap())
        .collect();
    out.push(ModelConfig::tiny().to_toml().into_bytes());
    out
}

fn scratch() -> PathBuf {
    fuzz_support::scratch_dir("config").join("fuzz.toml")
}

fn check(path: &Path, bytes: &[u8]) -> Result<(), TestCaseError> {
    std::fs::write(path, bytes).unwrap();
    let (result, largest) = largest_allocation(|| ModelConfig::from_toml_file(path));
    prop_assert!(
        largest <= toml_bound(bytes.len()),
        "allocated {largest} bytes for a {}-byte config",
        bytes.len()
    );
    match result {
        Ok(c) => {
            count("ok");
            prop_assert!(c.patches_per_side() >= 1 && c.search_grid >= 1);
            prop_assert!(c.language_dim() >= 1);
            let macs = step_macs(&c);
            prop_assert!(macs.total() >= macs.mvt1);
            prop_assert_eq!(c.proprioception(true, [0.04; 2], 3).len(), c.proprio_dim);
        }
        Err(ModelError::Config {
            source_name,
            message,
        }) => {
            // TOML errors quote the line first and say what is wrong last.
            let what = message.lines().last().unwrap_or("");
            count(what.split(['`', '"']).next().unwrap_or(""));
            prop_assert_eq!(source_name, path.display().to_string());
            prop_assert!(!message.is_empty());
        }
        Err(other) => prop_assert!(false, "not a config error: {other:?}"),
    }
    Ok(())
}

/// A case: a base, its mutations, and whether the result is then made ASCII (half the cases:
/// otherwise most would stop at the UTF-8 check).
#[derive(Debug, Clone)]
struct Case {
    which: usize,
    edits: Vec<Mutation>,
    ascii: bool,
}

#[test]
fn fuzz_config_toml() {
    let bases = bases();
    let path = scratch();
    for b in &bases {
        std::fs::write(&path, b).unwrap();
        ModelConfig::from_toml_file(&path).expect("bases are valid");
    }
    let cases = fuzz_support::cases(FUZZ_CASES);
    let strategy =
        (0..bases.len(), mutations(), any::<bool>()).prop_map(|(which, edits, ascii)| Case {
            which,
            edits,
            ascii,
        });
    fuzz_support::run("config toml", cases, strategy, |c| {
        let mut bytes = bases[c.which].clone();
        apply_all(&mut bytes, &c.edits);
        if c.ascii {
            bytes.iter_mut().for_each(|b| *b &= 0x7f);
        }
        check(&path, &bytes)
    });
    let _ = std::fs::remove_dir_all(path.parent().unwrap());
}
