//! The `/act` request readers of the server fuzzed for a bounded time: the
//! TVV1 binary frame ([`decode_binary`]) and the JSON body ([`decode_json`]), each followed by
//! the field checks and back-projection of [`prepare`] when it decodes.
//!
//! `FUZZ_CASES` proptest cases per encoding of mutated valid requests (one or two 8 x 6
//! cameras over the table, or a 2 x 1 one; intrinsics in all three accepted forms): bit flips,
//! byte overwrites, insertions, deletions, truncation, four bytes of a huge value, a number of
//! the text replaced by an edge value (`18446744073709551616`, `1e400`, `-1`, ...), a line
//! duplicated, and for the binary frame in a quarter of the cases the header-length field
//! replaced. Every case must return
//! without a panic; every failure must be an [`ApiError`] of status 400 or 422 that names a
//! field (a path such as `cameras[0].depth`, or `body`, `header`, `frame`); a prepared request
//! must hold a non-empty cloud of finite points inside the bounds; and no single allocation may
//! exceed [`request_bound`] of the body's size (a counting global allocator measures each
//! call), so an array reference or a header length past the body is refused before anything
//! is allocated for it.
//!
//! Cases: 50,000 per encoding by default (`TVVE_FUZZ_CASES` overrides); 1.3 s for both (they
//! run in parallel) in the dev profile on a 2-core machine (1,000,000 each found nothing more).
//! Run: `cargo test -p tvve-serve --test fuzz_protocol`.
//!
//! Seeds (`tvve-geom/tests/fuzz_support/seeds.rs`): first the cases that failed before, from
//! `proptest-regressions/fuzz_protocol/` (committed), then the cases of a fixed seed (the same on
//! every run) and those of the day's seed: `TVVE_FUZZ_SEED`, else today's UTC date as
//! `YYYYMMDD` (`.ci/run` prints the one it uses). The case counts are per seed. A failure
//! names its seed; replay it with
//! `TVVE_FUZZ_SEED=<seed> cargo test --release --all-features -p tvve-serve --test fuzz_protocol`
//! (which appends the failing case to the regressions file: commit it).

use axum::http::StatusCode;
use proptest::prelude::*;
use serde_json::{Value, json};
use tvve_geom::SceneBounds;
use tvve_serve::ApiError;
use tvve_serve::protocol::{decode_binary, decode_json, encode_frame};
use tvve_serve::validate::{RequestRules, prepare};

// One copy of the fuzz support serves tvve-geom, tvve-serve, tvve-model and tvve-train.
#[path = "../../tvve-geom/tests/fuzz_support/mod.rs"]
mod fuzz_support;

use fuzz_support::{Mutation, apply_all, count, largest_allocation, mutations};

const FUZZ_CASES: u32 = 50_000;
const W: usize = 8;
const H: usize = 6;

/// The allocation bound of decoding and preparing a request: a depth value takes at least 2
/// bytes of a JSON body (`1,`) and becomes an 8-byte `Option<f32>` while parsing, then a
/// 12-byte point in each of the cloud's two arrays, so one allocation is at most 6 bytes per
/// body byte, 12 with doubling growth; plus 64 KiB for the fixed parts.
fn request_bound(len: usize) -> usize {
    12 * len + (64 << 10)
}

fn rules() -> RequestRules {
    RequestRules {
        tasks: vec!["open_drawer".into(), "pick_and_lift".into()],
        bounds: SceneBounds::RLBENCH,
        cameras: None,
    }
}

/// A `W` x `H` camera 1 m above the table looking down (the validate tests' camera), with `rgb`
/// and `depth` as given (inline arrays or payload references) and intrinsics in form `form`.
fn camera(name: &str, rgb: Value, depth: Value, form: usize) -> Value {
    sized(camera_of(name, rgb, depth, form), W, H)
}

fn sized(mut camera: Value, w: usize, h: usize) -> Value {
    camera["width"] = json!(w);
    camera["height"] = json!(h);
    camera
}

fn camera_of(name: &str, rgb: Value, depth: Value, form: usize) -> Value {
    let intrinsics = match form {
        0 => json!({"fx": 10.0, "fy": 10.0, "cx": 3.5, "cy": 2.5}),
        1 => json!([10.0, 0, 3.5, 0, 10.0, 2.5, 0, 0, 1]),
        _ => json!([[10.0, 0, 3.5], [0, 10.0, 2.5], [0, 0, 1]]),
    };
    json!({
        "name": name, "rgb": rgb, "depth": depth,
        "intrinsics": intrinsics,
        "extrinsics": [[1, 0, 0, 0.2], [0, -1, 0, 0], [0, 0, -1, 1.3], [0, 0, 0, 1]],
    })
}

fn request(cameras: Vec<Value>, extra: Value) -> Value {
    let mut r = json!({
        "cameras": cameras,
        "gripper": {"open": true, "pose": [0.2, 0, 1, 0, 1, 0, 0], "fingers": [0.04, 0.039]},
        "instruction": "open the drawer",
    });
    for (k, v) in extra.as_object().unwrap() {
        r[k] = v.clone();
    }
    r
}

fn pixels() -> (Vec<u8>, Vec<f32>) {
    let rgb = (0..W * H * 3).map(|i| (i * 7 % 256) as u8).collect();
    let depth = (0..W * H)
        .map(|i| {
            if i % 11 == 5 {
                f32::NAN
            } else {
                0.4 + i as f32 * 0.002
            }
        })
        .collect();
    (rgb, depth)
}

/// Valid JSON bodies: one camera, two cameras with every optional field, a named task, and a
/// 2 x 1 camera (so that mutations fall on the structure, not only on pixel values).
fn json_bases() -> Vec<Vec<u8>> {
    let (rgb, depth) = pixels();
    let depth: Vec<Value> = depth
        .iter()
        .map(|d| if d.is_nan() { Value::Null } else { json!(d) })
        .collect();
    let cam = |name, form| camera(name, json!(rgb), json!(depth), form);
    let bodies = [
        request(vec![cam("front", 0)], json!({})),
        request(
            vec![cam("front", 1), cam("wrist", 2)],
            json!({"views": "random", "seed": 12, "step": 3}),
        ),
        request(vec![cam("overhead", 2)], json!({"task": "pick_and_lift"})),
        request(
            vec![sized(
                camera_of("tiny", json!([1, 2, 3, 4, 5, 6]), json!([0.5, null]), 1),
                2,
                1,
            )],
            json!({"views": "learned", "task": "open_drawer"}),
        ),
    ];
    bodies
        .iter()
        .map(|b| serde_json::to_vec(b).unwrap())
        .collect()
}

/// Valid binary frames: the arrays in the payload (one with padding between them), the
/// header pretty-printed in one of them so that line mutations have lines to work on.
fn binary_bases() -> Vec<Vec<u8>> {
    let (rgb, depth) = pixels();
    let mut payload = rgb.clone();
    payload.push(0xee);
    let depth_at = payload.len();
    depth.iter().for_each(|d| payload.extend(d.to_le_bytes()));
    let r = |offset: usize| json!({"offset": offset, "len": W * H * 3, "dtype": "u8"});
    let d = json!({"offset": depth_at, "len": W * H, "dtype": "f32"});
    let one = request(vec![camera("front", r(0), d.clone(), 0)], json!({}));
    let two = request(
        vec![
            camera("front", r(0), d.clone(), 1),
            camera("wrist", r(0), d, 2),
        ],
        json!({"views": "fixed", "seed": 1}),
    );
    vec![
        encode_frame(&serde_json::to_vec(&one).unwrap(), &payload),
        encode_frame(&serde_json::to_vec_pretty(&two).unwrap(), &payload),
    ]
}

/// A case: a base, its mutations, and maybe a header-length field written over the frame's.
#[derive(Debug, Clone)]
struct Case {
    which: usize,
    edits: Vec<Mutation>,
    header_len: Option<u32>,
}

fn case(bases: usize, binary: bool) -> impl Strategy<Value = Case> {
    let len = prop_oneof![0u32..2048, Just(u32::MAX), Just(0x8000_0000)];
    let len = if binary {
        prop::option::weighted(0.25, len).boxed()
    } else {
        Just(None).boxed()
    };
    (0..bases, mutations(), len).prop_map(|(which, edits, header_len)| Case {
        which,
        edits,
        header_len,
    })
}

/// A failure must be a 400 or 422 naming a field.
fn named(e: &ApiError) -> Result<(), TestCaseError> {
    prop_assert!(
        e.status == StatusCode::BAD_REQUEST || e.status == StatusCode::UNPROCESSABLE_ENTITY,
        "{e}"
    );
    let named = |f: &str| f.split('.').all(|s| !s.is_empty() && !s.starts_with('?'));
    prop_assert!(
        e.field.as_deref().is_some_and(named) && !e.message.is_empty(),
        "error without a field: {e:?}"
    );
    Ok(())
}

fn check(body: &[u8], binary: bool) -> Result<(), TestCaseError> {
    let (result, largest) = largest_allocation(|| {
        let decoded = if binary {
            decode_binary(body)
        } else {
            decode_json(body)
        };
        decoded.and_then(|r| prepare(r, &rules()))
    });
    prop_assert!(
        largest <= request_bound(body.len()),
        "allocated {largest} bytes for a {}-byte body",
        body.len()
    );
    match result {
        Err(e) => {
            // Counted by status and field, without indices.
            let field = e.field.as_deref().unwrap_or("").split('[').next();
            count(&format!("{} {}", e.status.as_u16(), field.unwrap_or("")));
            named(&e)?;
        }
        Ok(p) => {
            count("prepared");
            let b = rules().bounds;
            prop_assert!(!p.cloud.is_empty());
            let inside = p.cloud.xyz().iter().all(|q| {
                (0..3).all(|a| {
                    q[a].is_finite()
                        && f64::from(q[a]) >= b.min()[a] - 1e-6
                        && f64::from(q[a]) <= b.max()[a] + 1e-6
                })
            });
            prop_assert!(inside, "a point outside the bounds");
        }
    }
    Ok(())
}

fn fuzz(what: &str, bases: Vec<Vec<u8>>, binary: bool) {
    for b in &bases {
        let r = if binary {
            decode_binary(b)
        } else {
            decode_json(b)
        };
        prepare(r.expect("bases decode"), &rules()).expect("bases are valid");
    }
    let cases = fuzz_support::cases(FUZZ_CASES);
    fuzz_support::run(what, cases, case(bases.len(), binary), |c| {
        let mut body = bases[c.which].clone();
        if let Some(n) = c.header_len {
            body[4..8].copy_from_slice(&n.to_le_bytes());
        }
        apply_all(&mut body, &c.edits);
        check(&body, binary)
    });
}

#[test]
fn fuzz_binary_frame() {
    fuzz("TVV1 binary frame", binary_bases(), true);
}

#[test]
fn fuzz_json_act_body() {
    fuzz("/act JSON body", json_bases(), false);
}
