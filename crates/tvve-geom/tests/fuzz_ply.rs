//! The PLY reader ([`read_ply_from`]), whose input is any file a user hands it, fuzzed for a
//! bounded time.
//!
//! `FUZZ_CASES` proptest cases of mutated valid files (ascii, binary little- and big-endian, as
//! the writer and other tools write them): bit flips, byte overwrites, insertions, deletions,
//! truncation, four bytes of a huge value, a number of the text replaced by an edge value
//! (`4294967296`, `1e400`, `nan`, ...), a header line duplicated, and in a quarter of the cases
//! the vertex count replaced outright. Every case must return without a panic, every failure
//! must be a [`PlyError`] naming the file (never `Io`: the input is in memory), every cloud read
//! must have one colour in [0, 1] per point, and no single allocation may exceed
//! [`ply_bound`] of the input's size (a counting global allocator measures each call), so a
//! header announcing more vertices than the file holds is refused before it is allocated.
//!
//! Cases: 50,000 by default (`TVVE_FUZZ_CASES` overrides); 0.4 s in the dev profile on a
//! 2-core machine (1,000,000 cases found nothing more). Run: `cargo test -p tvve-geom --test
//! fuzz_ply`.
//!
//! Seeds (`tvve-geom/tests/fuzz_support/seeds.rs`): first the cases that failed before, from
//! `proptest-regressions/fuzz_ply/` (committed), then the cases of a fixed seed (the same on
//! every run) and those of the day's seed: `TVVE_FUZZ_SEED`, else today's UTC date as
//! `YYYYMMDD` (`.ci/run` prints the one it uses). The case counts are per seed. A failure
//! names its seed; replay it with
//! `TVVE_FUZZ_SEED=<seed> cargo test --release --all-features -p tvve-geom --test fuzz_ply`
//! (which appends the failing case to the regressions file: commit it).

use std::path::Path;

use proptest::prelude::*;
use tvve_geom::{PlyError, PlyFormat, PointCloud, World, read_ply_from, write_ply_to};

mod fuzz_support;

use fuzz_support::{Mutation, apply_all, count, largest_allocation, mutations};

const FUZZ_CASES: u32 = 50_000;

/// The allocation bound of the reader: the cloud holds two 12-byte arrays per point and a
/// point takes at least 3 bytes of input (three one-byte coordinates), so with doubling
/// growth one array is at most 8 bytes per input byte; plus a fixed 256 KiB for the first
/// reservation (4096 points) and the 64 KiB decoding buffer.
fn ply_bound(len: usize) -> usize {
    8 * len + (256 << 10)
}

fn sample() -> PointCloud<World> {
    let xyz = (0..7)
        .map(|i| [i as f32 * 0.25, -1.5 + i as f32, 1e-3 * i as f32])
        .collect();
    let rgb = (0..7).map(|i| [i as f32 / 7.0, 0.5, 1.0]).collect();
    PointCloud::new(xyz, rgb).unwrap()
}

/// Valid files to mutate: the writer's two encodings, a big-endian file with doubles, an
/// element before `vertex` and a list element after it, and an ascii file with comments, CRLF,
/// float colours and extra properties.
fn bases() -> Vec<Vec<u8>> {
    let written = |format| {
        let mut out = Vec::new();
        write_ply_to(&mut out, &sample(), format).unwrap();
        out
    };
    let mut big = b"ply\nformat binary_big_endian 1.0\ncomment scanner\nelement camera 1\n\
        property float fx\nproperty uchar id\nelement vertex 3\nproperty double x\n\
        property double y\nproperty double z\nproperty float nx\nproperty ushort red\n\
        property ushort green\nproperty ushort blue\nelement face 1\n\
        property list uchar int vertex_indices\nend_header\n"
        .to_vec();
    big.extend_from_slice(&500f32.to_be_bytes());
    big.push(7);
    for i in 0..3u16 {
        for v in [0.5f64 * i as f64, -2.0, 1e-9] {
            big.extend_from_slice(&v.to_be_bytes());
        }
        big.extend_from_slice(&1f32.to_be_bytes());
        for c in [i * 1000, 65535, 0] {
            big.extend_from_slice(&c.to_be_bytes());
        }
    }
    big.extend_from_slice(&[3, 0, 0, 0, 0, 0, 0, 0, 1, 0, 0, 0, 2]);
    let ascii = b"ply\r\nformat ascii 1.0\r\ncomment hand made\r\nobj_info x\r\n\
        element light 2\r\nproperty float power\r\nelement vertex 4\r\nproperty float x\r\n\
        property float y\r\nproperty int z\r\nproperty float r\r\nproperty float g\r\n\
        property float b\r\nproperty uchar alpha\r\nelement face 1\r\n\
        property list uchar int vertex_indices\r\nend_header\r\n1.5\r\n2\r\n\
        0 0 1 0.5 0.25 1 255\r\n\r\n1e-3 -4.5 7 0 0 0 0\r\n3.25 nan 2 1 1 1 9\r\n\
        -1 inf -3 0.1 0.2 0.3 4\r\n3 0 1 2\r\n"
        .to_vec();
    let mut chars = b"ply\nformat binary_little_endian 1.0\nelement vertex 5\n\
        property char x\nproperty uint8 y\nproperty int16 z\nproperty uchar diffuse_red\n\
        property uchar diffuse_green\nproperty uchar diffuse_blue\nend_header\n"
        .to_vec();
    for i in 0..5u8 {
        chars.extend_from_slice(&[i, 200 - i, i, 1, 10 * i, 20, 30]);
    }
    vec![
        written(PlyFormat::Ascii),
        written(PlyFormat::BinaryLittleEndian),
        big,
        ascii,
        chars,
    ]
}

/// A case: a base, its mutations, and maybe a vertex count written over the header's.
#[derive(Debug, Clone)]
struct Case {
    which: usize,
    edits: Vec<Mutation>,
    count: Option<String>,
}

fn case(bases: usize) -> impl Strategy<Value = Case> {
    let count = prop_oneof![
        (0u64..64).prop_map(|n| n.to_string()),
        Just(u32::MAX.to_string()),
        Just(u64::MAX.to_string()),
        Just("1000000000000".to_string()),
        Just("-3".to_string()),
        Just("99999999999999999999999".to_string()),
    ];
    (0..bases, mutations(), prop::option::weighted(0.25, count)).prop_map(
        |(which, edits, count)| Case {
            which,
            edits,
            count,
        },
    )
}

/// `bytes` with the number after the first `element vertex ` replaced by `count`.
fn with_vertex_count(bytes: &[u8], count: &str) -> Vec<u8> {
    let key = b"element vertex ";
    let Some(at) = bytes.windows(key.len()).position(|w| w == key) else {
        return bytes.to_vec();
    };
    let start = at + key.len();
    let len = bytes[start..]
        .iter()
        .take_while(|b| b.is_ascii_digit())
        .count();
    let mut out = bytes.to_vec();
    out.splice(start..start + len, count.bytes());
    out
}

fn check(bytes: &[u8]) -> Result<(), TestCaseError> {
    let (result, largest) = largest_allocation(|| read_ply_from(bytes, Path::new("fuzz.ply")));
    prop_assert!(
        largest <= ply_bound(bytes.len()),
        "allocated {largest} bytes for a {}-byte PLY file",
        bytes.len()
    );
    match result {
        Ok(cloud) => {
            count("ok");
            prop_assert_eq!(cloud.xyz().len(), cloud.rgb().len());
            let bad = cloud
                .rgb()
                .iter()
                .flatten()
                .find(|c| !(0.0..=1.0).contains(*c));
            prop_assert!(bad.is_none(), "colour {:?} outside [0, 1]", bad);
        }
        Err(e) => {
            let debug = format!("{e:?}");
            count(debug.split([' ', '{']).next().unwrap_or(""));
            prop_assert!(!matches!(e, PlyError::Io { .. }), "{e:?}");
            prop_assert!(e.to_string().starts_with("fuzz.ply: "), "{e}");
        }
    }
    Ok(())
}

#[test]
fn fuzz_ply_reader() {
    let bases = bases();
    for b in &bases {
        let cloud = read_ply_from(&b[..], Path::new("base.ply")).expect("bases are valid");
        assert!(cloud.len() >= 3);
    }
    let cases = fuzz_support::cases(FUZZ_CASES);
    fuzz_support::run("ply reader", cases, case(bases.len()), |c| {
        let mut bytes = match &c.count {
            Some(n) => with_vertex_count(&bases[c.which], n),
            None => bases[c.which].clone(),
        };
        apply_all(&mut bytes, &c.edits);
        check(&bytes)
    });
}

/// The bug the fuzzer found: a 60-byte header announcing 4294967295 vertices made the reader
/// reserve a million points (24 MB) before reading any.
#[test]
fn huge_vertex_count_is_not_reserved() {
    let text = b"ply\nformat ascii 1.0\nelement vertex 4294967295\nproperty float x\n\
        property float y\nproperty float z\nend_header\n1 2 3\n";
    let (r, largest) = largest_allocation(|| read_ply_from(&text[..], Path::new("x.ply")));
    let e = r.unwrap_err().to_string();
    assert!(
        e.contains("file ends after 1 of 4294967295 `vertex` records"),
        "{e}"
    );
    assert!(largest <= ply_bound(text.len()), "{largest}");
}

/// The second: `nan` as a colour value (of any type: ascii values are parsed as numbers) came
/// through as a NaN colour, since `clamp` keeps NaN. It is 0 now, as the writer writes it.
#[test]
fn nan_colour_is_zero() {
    let text = b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n\
        property float z\nproperty uchar red\nproperty uchar green\nproperty uchar blue\n\
        end_header\n1 2 3 nan 255 1e400\n";
    let cloud = read_ply_from(&text[..], Path::new("x.ply")).unwrap();
    assert_eq!(cloud.rgb(), [[0.0, 1.0, 1.0]]);
}
