//! The sample cache reader ([`SampleCache::open`], then every record through
//! [`SampleCache::get`]) fuzzed for a bounded time. The cache is bytes from disk: a file that
//! `tvve data cache` wrote, possibly truncated by a full disk or damaged since.
//!
//! `FUZZ_CASES` proptest cases of mutated valid caches (one, three and no samples; clouds of 0
//! to 40 points): bit flips, byte overwrites, insertions, deletions, truncation, four bytes of a
//! huge value, and in half of the cases the payload length and checksums recomputed afterwards
//! so that mutations get past them to the offset table and the record decoder (otherwise
//! nearly every case would stop at a checksum). Every case must return without a panic; every
//! failure must be a [`DataError::Cache`] naming the file; a decoded sample must have one colour
//! per point and finite coordinates; and no single allocation may exceed [`cache_bound`] of the
//! file's size (a counting global allocator measures each call), so a count or length larger
//! than the file is an error before it is allocated.
//!
//! Cases: 50,000 by default (`TVVE_FUZZ_CASES` overrides); 1.6 s in the dev profile on a 2-core
//! machine (one file write per case, in `/dev/shm` where there is one). Run: `cargo test -p
//! tvve-data --test fuzz_cache`.
//!
//! Seeds (`tvve-geom/tests/fuzz_support/seeds.rs`): first the cases that failed before, from
//! `proptest-regressions/fuzz_cache/` (committed), then the cases of a fixed seed (the same on
//! every run) and those of the day's seed: `TVVE_FUZZ_SEED`, else today's UTC date as
//! `YYYYMMDD` (`.ci/run` prints the one it uses). The case counts are per seed. A failure
//! names its seed; replay it with
//! `TVVE_FUZZ_SEED=<seed> cargo test --release --all-features -p tvve-data --test fuzz_cache`
//! (which appends the failing case to the regressions file: commit it).

use std::path::{Path, PathBuf};

use proptest::prelude::*;
use tvve_data::{DataError, SampleCache, TargetAction, TrainingSample, write_cache};
use tvve_geom::PointCloud;

#[allow(dead_code)]
mod fuzz_support;

use fuzz_support::{Mutation, apply, count, largest_allocation, mutation};

const FUZZ_CASES: u32 = 50_000;

/// The allocation bound: a point takes 9 bytes of a record and 24 bytes of the decoded cloud
/// (12 per array), an offset 8 bytes of the file and of the table, an instruction at least 4
/// bytes and 24 decoded (its `String`), so one allocation is at most 6 bytes per file byte,
/// 12 with doubling growth; plus 64 KiB.
fn cache_bound(len: usize) -> usize {
    12 * len + (64 << 10)
}

fn sample(i: usize, points: usize) -> TrainingSample {
    TrainingSample {
        task: "close_jar".into(),
        variation: i as i64,
        instructions: vec!["close the red jar".into(), "screw the lid on".into()],
        frame: 4 + i,
        keyframe: 9,
        step: 2,
        cloud: PointCloud::new(
            (0..points)
                .map(|k| [k as f32 * 0.01, 0.5, -0.25 + i as f32])
                .collect(),
            vec![[0.2, 0.4, 1.0]; points],
        )
        .unwrap(),
        proprio: [1.0, 0.04, 0.039],
        action: TargetAction {
            position: [0.1, -0.2, 0.9],
            quaternion: [0.0, 1.0, 0.0, 0.0],
            gripper_open: i.is_multiple_of(2),
            ignore_collisions: true,
        },
    }
}

/// A scratch folder of this process and `test`: in `/dev/shm` where there is one (a file write
/// there costs microseconds; on a busy disk, milliseconds), else in the temp folder.
fn scratch(test: &str) -> PathBuf {
    let shm = Path::new("/dev/shm");
    let root = if shm.is_dir() {
        shm.to_path_buf()
    } else {
        std::env::temp_dir()
    };
    let dir = root.join(format!("tvve-fuzz-cache-{}-{test}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn bases(dir: &Path) -> Vec<Vec<u8>> {
    let sets = [
        vec![sample(0, 12)],
        vec![sample(0, 40), sample(1, 0), sample(2, 5)],
        vec![],
    ];
    sets.iter()
        .map(|s| {
            let path = dir.join("base.tvvecache");
            write_cache(&path, s).unwrap();
            let bytes = std::fs::read(&path).unwrap();
            std::fs::remove_file(&path).unwrap();
            bytes
        })
        .collect()
}

/// The cache's checksum (multiply-rotate over 8-byte words), as `cache.rs` computes it.
fn checksum(bytes: &[u8]) -> u64 {
    const K: u64 = 0x9E37_79B9_7F4A_7C15;
    let mut h = 0xCBF2_9CE4_8422_2325u64 ^ bytes.len() as u64;
    let mut words = bytes.chunks_exact(8);
    for w in &mut words {
        h = (h ^ u64::from_le_bytes(w.try_into().unwrap()))
            .wrapping_mul(K)
            .rotate_left(29);
    }
    for &b in words.remainder() {
        h = (h ^ b as u64).wrapping_mul(K).rotate_left(29);
    }
    h
}

/// Recomputes the header's payload length, the offset table's checksum and that of every
/// record the table reaches.
fn repair_checksums(file: &mut [u8]) {
    if file.len() < 32 {
        return;
    }
    let payload = (file.len() - 32) as u64;
    file[16..24].copy_from_slice(&payload.to_le_bytes());
    let count = u32::from_le_bytes(file[12..16].try_into().unwrap()) as usize;
    let Some(table) = file
        .get(32..32 + 8 * count.min(1 << 20))
        .map(<[u8]>::to_vec)
    else {
        return;
    };
    file[24..32].copy_from_slice(&checksum(&table).to_le_bytes());
    for off in table.chunks_exact(8) {
        let at = 32usize.saturating_add(u64::from_le_bytes(off.try_into().unwrap()) as usize);
        let Some(len) = file.get(at..at.saturating_add(8)) else {
            continue;
        };
        let len = u64::from_le_bytes(len.try_into().unwrap()) as usize;
        let body = at + 16;
        if let Some(b) = file.get(body..body.saturating_add(len)) {
            let sum = checksum(b);
            file[at + 8..at + 16].copy_from_slice(&sum.to_le_bytes());
        }
    }
}

/// One colour per point and finite coordinates, what every cache the writer wrote decodes to
/// (proprioception and action are stored as the sample had them, NaN included).
fn finite_cloud(s: &TrainingSample) -> bool {
    s.cloud.xyz().len() == s.cloud.rgb().len()
        && s.cloud.xyz().iter().flatten().all(|v| v.is_finite())
}

fn check(path: &Path, bytes: &[u8]) -> Result<(), TestCaseError> {
    std::fs::write(path, bytes).unwrap();
    let (result, largest) = largest_allocation(|| {
        let cache = SampleCache::open(path)?;
        (0..cache.len().min(64))
            .map(|i| cache.get(i))
            .collect::<Result<Vec<_>, _>>()
    });
    prop_assert!(
        largest <= cache_bound(bytes.len()),
        "allocated {largest} bytes for a {}-byte cache",
        bytes.len()
    );
    match result {
        Ok(samples) => {
            count("ok".into());
            for s in &samples {
                prop_assert!(finite_cloud(s), "{s:?}");
            }
        }
        Err(DataError::Cache { path: p, problem }) => {
            count(problem.split(':').next().unwrap_or("").into());
            prop_assert_eq!(p, path.to_path_buf());
        }
        Err(e) => prop_assert!(false, "not a cache error: {e:?}"),
    }
    Ok(())
}

#[test]
fn fuzz_sample_cache() {
    let dir = scratch("fuzz");
    let bases = bases(&dir);
    let path = dir.join("fuzz.tvvecache");
    let strategy = (
        0..bases.len(),
        prop::collection::vec(mutation(), 1..6),
        any::<bool>(),
    );
    let cases = std::env::var("TVVE_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(FUZZ_CASES);
    fuzz_support::run(
        "sample cache",
        cases,
        strategy,
        |(which, edits, repair): (usize, Vec<Mutation>, bool)| {
            let mut bytes = bases[which].clone();
            edits.iter().for_each(|m| apply(&mut bytes, m));
            if repair {
                repair_checksums(&mut bytes);
            }
            check(&path, &bytes)
        },
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn checksum_repair_matches_the_writer() {
    let dir = scratch("repair");
    for b in bases(&dir) {
        let mut copy = b.clone();
        repair_checksums(&mut copy);
        assert_eq!(copy, b);
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
