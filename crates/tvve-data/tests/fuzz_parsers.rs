//! The readers of outside bytes in tvve-data (pickles and PNGs as other tools wrote them),
//! fuzzed for a bounded time.
//!
//! Each parser gets 50,000 proptest cases of mutated valid inputs (bit flips, byte overwrites,
//! insertions, deletions, truncation, lengths and image sizes overwritten with huge values; for
//! PNG, chunk CRCs are repaired half the time so mutations reach the header checks and the
//! inflater instead of stopping at the first CRC). Every case must return without a panic, every
//! failure must be a named error ([`PickleError`] with an offset, [`DataError::Png`] or another
//! [`DataError`] naming the file), and no single allocation may exceed a fixed multiple of the
//! input's size (a counting global allocator measures each call), so a declared length larger
//! than the input is an error before anything is allocated.
//!
//! Cases per parser: `FUZZ_CASES` (50,000, about a second each in the dev profile; override
//! with the environment variable `TVVE_FUZZ_CASES`). Run: `cargo test -p tvve-data --test
//! fuzz_parsers --release`.
//!
//! Seeds (`tvve-geom/tests/fuzz_support/seeds.rs`): first the cases that failed before, from
//! `proptest-regressions/fuzz_parsers/` (committed), then the cases of a fixed seed (the same on
//! every run) and those of the day's seed: `TVVE_FUZZ_SEED`, else today's UTC date as
//! `YYYYMMDD` (`.ci/run` prints the one it uses). The case counts are per seed. A failure
//! names its seed; replay it with
//! `TVVE_FUZZ_SEED=<seed> cargo test --release --all-features -p tvve-data --test fuzz_parsers`
//! (which appends the failing case to the regressions file: commit it).

use std::path::Path;

use proptest::prelude::*;
use tvve_data::codec::{encode_depth, encode_mask};
use tvve_data::pickle::{NdArray, Value, read_pickle, write_pickle};
use tvve_data::{DataError, Demo, decode_depth_png, decode_mask_png};

#[allow(dead_code)]
#[path = "../src/pickle/tests/fixtures.rs"]
mod fixtures;
mod fuzz_support;

use fuzz_support::{
    Mutation, apply, count, encode_png, encode_png_with, largest_allocation, mutation, repair_crcs,
};

const FUZZ_CASES: u32 = 50_000;

fn cases() -> u32 {
    std::env::var("TVVE_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(FUZZ_CASES)
}

/// The allocation bound of the pickle reader: linear in the input (the stack, arena and memo
/// hold at most one item per input byte, the value tree a budget of 8 units per input byte),
/// plus the tree builder's stack of at most `MAX_DEPTH` half-built containers (a value that
/// contains itself reaches that depth from a 57-byte pickle, the fuzzer found: about 150 KiB).
fn pickle_bound(len: usize) -> usize {
    64 * len + (256 << 10)
}

/// The allocation bound of PNG decoding: the output buffer may be at most deflate's ratio times
/// the widest pixel expansion of the input (`image_io`'s `MAX_EXPANSION`), plus the decoder's
/// fixed buffers (inflate window and tables).
fn png_bound(len: usize) -> usize {
    1032 * 32 * len + (1 << 20)
}

// ---- pickles ----

/// Valid pickles to mutate: CPython/NumPy fixtures (protocols 1-5) and the writer's Demo-like
/// values (an Observation with arrays and a misc dict, descriptions, a variation number).
fn pickle_bases() -> Vec<Vec<u8>> {
    let arr = |n: usize| Value::Array(NdArray::from_f64(vec![n], &vec![0.25; n]).unwrap());
    let misc = Value::Dict(vec![
        (Value::Str("front_camera_near".into()), Value::Float(0.01)),
        (Value::Str("front_camera_far".into()), Value::Float(4.5)),
        (
            Value::Str("front_camera_extrinsics".into()),
            Value::Array(NdArray::from_f64(vec![4, 4], &[0.5; 16]).unwrap()),
        ),
    ]);
    let obs = Value::object(
        "rlbench.backend.observation",
        "Observation",
        vec![
            ("joint_velocities".into(), arr(7)),
            ("gripper_open".into(), Value::Float(1.0)),
            ("gripper_pose".into(), arr(7)),
            ("front_rgb".into(), Value::None),
            ("misc".into(), misc),
        ],
    );
    let demo = Value::object(
        "rlbench.demo",
        "Demo",
        vec![
            (
                "_observations".into(),
                Value::List(vec![obs.clone(), obs.clone()]),
            ),
            (
                "random_seed".into(),
                Value::Tuple(vec![
                    Value::Str("MT19937".into()),
                    Value::Array(NdArray::from_u32(vec![8], &[7; 8]).unwrap()),
                    Value::Int(624),
                    Value::Bool(false),
                    Value::Float(0.0),
                ]),
            ),
        ],
    );
    let descriptions = Value::List(vec![Value::Str("reach the red target".into()); 3]);
    vec![
        fixtures::P2.to_vec(),
        fixtures::P4.to_vec(),
        fixtures::P5.to_vec(),
        fixtures::BIG_ENDIAN.to_vec(),
        fixtures::FORTRAN.to_vec(),
        fixtures::SLOTS.to_vec(),
        fixtures::PROTO1.to_vec(),
        write_pickle(&demo),
        write_pickle(&obs),
        write_pickle(&descriptions),
        write_pickle(&Value::Int(3)),
    ]
}

fn check_pickle(bytes: &[u8]) -> Result<(), TestCaseError> {
    let (result, largest) = largest_allocation(|| read_pickle(bytes));
    prop_assert!(
        largest <= pickle_bound(bytes.len()),
        "allocated {largest} bytes for a {}-byte pickle",
        bytes.len()
    );
    count(match &result {
        Ok(_) => "ok".into(),
        Err(e) => format!("{:?}", e.kind),
    });
    if let Ok(v) = &result {
        // What decodes is then interpreted as a Demo: field errors, never a panic.
        let _ = Demo::from_value(v, Path::new("low_dim_obs.pkl"));
    }
    if let Err(e) = result {
        prop_assert!(e.offset.is_some(), "error without an offset: {e}");
        let msg = e.to_string();
        prop_assert!(
            msg.starts_with("pickle: ") && msg.contains(" at byte "),
            "{msg}"
        );
    }
    Ok(())
}

#[test]
fn fuzz_pickle_reader() {
    let bases = pickle_bases();
    for b in &bases {
        read_pickle(b).expect("bases are valid");
    }
    let strategy = (0..bases.len(), prop::collection::vec(mutation(), 1..6));
    fuzz_support::run("pickle reader", cases(), strategy, |(which, edits)| {
        let mut bytes = bases[which].clone();
        edits.iter().for_each(|m| apply(&mut bytes, m));
        check_pickle(&bytes)
    });
}

// ---- PNG depth and mask images ----

/// Valid images to mutate: an RLBench depth image and a mask (8-bit RGB), an RGBA, a 16-bit RGB
/// and a 1-bit palette image (the widest expansion), all small.
fn png_bases() -> Vec<Vec<u8>> {
    use png::{BitDepth as D, ColorType as C};
    let (w, h) = (12u32, 9u32);
    let n = (w * h) as usize;
    let depth: Vec<u8> = (0..n)
        .flat_map(|i| encode_depth(0.5 + i as f32 * 0.01, 0.01, 4.5))
        .collect();
    let mask: Vec<u8> = (0..n)
        .flat_map(|i| encode_mask([31, 88, 10, 65_536 + 7][i % 4]))
        .collect();
    let rgba: Vec<u8> = (0..4 * n).map(|i| (i * 37 % 251) as u8).collect();
    let rgb16: Vec<u8> = (0..6 * n).map(|i| (i * 11 % 256) as u8).collect();
    let bits: Vec<u8> = (0..h).flat_map(|_| [0b1010_0110u8, 0b0101_0000]).collect();
    vec![
        encode_png(w, h, C::Rgb, D::Eight, &depth),
        encode_png(w, h, C::Rgb, D::Eight, &mask),
        encode_png(w, h, C::Rgba, D::Eight, &rgba),
        encode_png(w, h, C::Rgb, D::Sixteen, &rgb16),
        encode_png_with(w, h, C::Indexed, D::One, &bits, |e| {
            e.set_palette(vec![0, 0, 0, 200, 10, 10]);
            e.set_trns(vec![255, 128]);
        }),
    ]
}

/// PNG-specific mutations on top of the generic ones: the IHDR width and height.
#[derive(Debug, Clone)]
struct PngCase {
    which: usize,
    edits: Vec<Mutation>,
    size: Option<(u32, u32)>,
    repair: bool,
}

fn png_case(bases: usize) -> impl Strategy<Value = PngCase> {
    let dim = prop_oneof![0u32..64, Just(u32::MAX), Just(0x7fff_ffff), 1u32..100_000];
    (
        0..bases,
        prop::collection::vec(mutation(), 0..5),
        prop::option::weighted(0.25, (dim.clone(), dim)),
        any::<bool>(),
    )
        .prop_map(|(which, edits, size, repair)| PngCase {
            which,
            edits,
            size,
            repair,
        })
}

fn check_png(bytes: &[u8]) -> Result<(), TestCaseError> {
    let path = Path::new("fuzz/0.png");
    let ((depth, mask), largest) = largest_allocation(|| {
        (
            decode_depth_png(bytes, 0.01, 4.5, path),
            decode_mask_png(bytes, path),
        )
    });
    prop_assert!(
        largest <= png_bound(bytes.len()),
        "allocated {largest} bytes for a {}-byte PNG",
        bytes.len()
    );
    match depth {
        Ok(d) => prop_assert_eq!(d.metres.len(), d.width * d.height),
        Err(e) => named(&e)?,
    }
    count(match &mask {
        Ok(_) => "ok".into(),
        Err(DataError::Png { message, .. }) => message
            .split([':', '(', ','])
            .next()
            .unwrap_or("")
            .trim()
            .chars()
            .take(48)
            .collect(),
        Err(e) => format!("{e}"),
    });
    match mask {
        Ok(m) => prop_assert_eq!(m.handles.len(), m.width * m.height),
        Err(e) => named(&e)?,
    }
    Ok(())
}

/// A PNG failure must be one of the image errors and name the file.
fn named(e: &DataError) -> Result<(), TestCaseError> {
    prop_assert!(
        matches!(
            e,
            DataError::Png { .. } | DataError::AllZeroDepth { .. } | DataError::ImageSize { .. }
        ),
        "unexpected error kind: {e:?}"
    );
    prop_assert!(e.to_string().starts_with("fuzz/0.png: "), "{e}");
    Ok(())
}

#[test]
fn fuzz_png_depth_and_mask() {
    let bases = png_bases();
    for b in &bases {
        decode_mask_png(b, Path::new("base.png")).expect("bases are valid");
    }
    fuzz_support::run(
        "png depth and mask",
        cases(),
        png_case(bases.len()),
        |case| {
            let mut bytes = bases[case.which].clone();
            if let Some((w, h)) = case.size {
                bytes[16..20].copy_from_slice(&w.to_be_bytes());
                bytes[20..24].copy_from_slice(&h.to_be_bytes());
            }
            case.edits.iter().for_each(|m| apply(&mut bytes, m));
            if case.repair || case.size.is_some() {
                repair_crcs(&mut bytes);
            }
            check_png(&bytes)
        },
    );
}

/// The bug the fuzzer found first: a valid 60-byte PNG whose header declares 60000 x 60000 RGB
/// pixels made the reader allocate 10.8 GB before reading any pixel data.
#[test]
fn huge_declared_size_is_refused_before_allocating() {
    let mut bytes = png_bases()[0].clone();
    bytes[16..20].copy_from_slice(&60_000u32.to_be_bytes());
    bytes[20..24].copy_from_slice(&60_000u32.to_be_bytes());
    repair_crcs(&mut bytes);
    let (r, largest) = largest_allocation(|| decode_mask_png(&bytes, Path::new("x.png")));
    let e = r.unwrap_err().to_string();
    assert!(e.contains("declares 60000x60000 pixels"), "{e}");
    assert!(largest < 1 << 20, "{largest}");
    bytes[16..20].copy_from_slice(&4000u32.to_be_bytes());
    bytes[20..24].copy_from_slice(&4000u32.to_be_bytes());
    repair_crcs(&mut bytes);
    let e = decode_mask_png(&bytes, Path::new("x.png"))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("more than a") && e.contains("-byte file can hold"),
        "{e}"
    );
}

#[test]
fn crc_repair_matches_the_encoder() {
    let bases = png_bases();
    let mut copy = bases[0].clone();
    repair_crcs(&mut copy);
    assert_eq!(copy, bases[0]);
}
