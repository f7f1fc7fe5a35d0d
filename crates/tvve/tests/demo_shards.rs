//! Sharded demo generation (`tvve sim gen --shard I/N`): shard 0/1 is the unsharded request
//! file for file, and the shards of a request fill episode0..episodeN-1 of one dataset from
//! disjoint seeds, with nothing left over.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use tvve::demos::{DemoRequest, generate_demos};
use tvve_eval::spec::Shard;
use tvve_sim::EnvOptions;

fn request(out: &Path, shard: Option<Shard>) -> DemoRequest {
    DemoRequest {
        task: "reach_target".into(),
        episodes: 5,
        out: out.to_path_buf(),
        seed: 3,
        variation: None,
        options: EnvOptions {
            image_size: 32,
            ..EnvOptions::default()
        },
        shard,
    }
}

/// Every file under `dir` (relative path -> bytes).
fn files(dir: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    fn walk(root: &Path, dir: &Path, out: &mut BTreeMap<PathBuf, Vec<u8>>) {
        for entry in std::fs::read_dir(dir).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                walk(root, &path, out);
            } else {
                let bytes = std::fs::read(&path).unwrap();
                out.insert(path.strip_prefix(root).unwrap().to_path_buf(), bytes);
            }
        }
    }
    let mut out = BTreeMap::new();
    walk(dir, dir, &mut out);
    out
}

fn episodes(out: &Path) -> Vec<String> {
    let dir = out.join("reach_target/all_variations/episodes");
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

#[test]
fn shards_fill_one_dataset_and_one_shard_is_the_unsharded_request() {
    let root = std::env::temp_dir().join(format!("tvve-demo-shards-{}", std::process::id()));
    let (whole, single, sharded) = (
        root.join("whole"),
        root.join("single"),
        root.join("sharded"),
    );
    let all = generate_demos(&request(&whole, None), &mut |_| {}).unwrap();
    let one = Shard::WHOLE;
    assert_eq!(
        generate_demos(&request(&single, Some(one)), &mut |_| {}).unwrap(),
        all
    );
    assert!(
        files(&whole) == files(&single),
        "shard 0/1 differs from the unsharded run"
    );
    assert_eq!((all.written, all.stride, all.seeds.start), (5, 1, 3));

    let mut written = 0;
    for index in [1, 0] {
        let shard = Shard::new(index, 2).unwrap();
        let summary = generate_demos(&request(&sharded, Some(shard)), &mut |_| {}).unwrap();
        assert_eq!(summary.stride, 2);
        assert_eq!(summary.seeds.start, 3 + index as u64);
        assert_eq!(summary.written, [3, 2][index]);
        written += summary.written;
    }
    assert_eq!(written, 5);
    let want: Vec<String> = (0..5).map(|i| format!("episode{i}")).collect();
    assert_eq!(
        episodes(&sharded),
        want,
        "no collisions, no scratch folders left"
    );
    std::fs::remove_dir_all(&root).ok();
}
