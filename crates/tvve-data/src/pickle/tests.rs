//! Tests of the pickle reader and writer: round trips, CPython/NumPy fixtures of protocols 1-5,
//! byte order and Fortran order, and failure on truncated, malformed or hostile input.

mod fixtures;

use proptest::prelude::*;

use super::*;

fn f64s(shape: Vec<usize>, offset: f64) -> Value {
    let n: usize = shape.iter().product();
    let v: Vec<f64> = (0..n).map(|i| offset + i as f64 * 0.25).collect();
    Value::Array(NdArray::from_f64(shape, &v).unwrap())
}

fn observation(i: usize) -> Value {
    let o = i as f64;
    let misc = Value::Dict(vec![
        (
            Value::Str("front_camera_intrinsics".into()),
            f64s(vec![3, 3], o),
        ),
        (Value::Str("front_camera_near".into()), Value::Float(0.01)),
        (Value::Str("keypoint".into()), Value::Int(i as i64)),
        (Value::Int(7), Value::Str("non-string key".into())),
    ]);
    Value::object(
        "rlbench.backend.observation",
        "Observation",
        vec![
            ("gripper_pose".into(), f64s(vec![7], o)),
            ("gripper_matrix".into(), f64s(vec![4, 4], o)),
            ("joint_positions".into(), f64s(vec![7], -o)),
            ("gripper_joint_positions".into(), f64s(vec![2], o)),
            (
                "ignore_collisions".into(),
                Value::Array(NdArray::scalar_f64(1.0)),
            ),
            (
                "gripper_open".into(),
                Value::Float(if i.is_multiple_of(2) { 1.0 } else { 0.0 }),
            ),
            ("front_rgb".into(), Value::None),
            ("gripper_touch_forces".into(), Value::None),
            ("misc".into(), misc),
        ],
    )
}

fn demo(n: usize) -> Value {
    let mt: Vec<u32> = (0..624u32).map(|i| i.wrapping_mul(2_654_435_761)).collect();
    let seed = Value::Tuple(vec![
        Value::Str("MT19937".into()),
        Value::Array(NdArray::from_u32(vec![624], &mt).unwrap()),
        Value::Int(624),
        Value::Int(0),
        Value::Float(0.0),
    ]);
    Value::object(
        "rlbench.demo",
        "Demo",
        vec![
            (
                "_observations".into(),
                Value::List((0..n).map(observation).collect()),
            ),
            ("random_seed".into(), seed),
            ("num_reset_attempts".into(), Value::Int(1)),
            ("variation_number".into(), Value::Int(3)),
        ],
    )
}

fn array(v: &Value) -> &NdArray {
    v.as_array()
        .unwrap_or_else(|| panic!("expected an array, got {v:?}"))
}

fn err_kind(bytes: &[u8]) -> PickleErrorKind {
    match read_pickle(bytes) {
        Ok(v) => panic!("expected an error, got {v:?}"),
        Err(e) => e.kind,
    }
}

#[test]
fn demo_round_trips() {
    let d = demo(3);
    let bytes = write_pickle(&d);
    assert_eq!(&bytes[..2], b"\x80\x03");
    let back = read_pickle(&bytes).unwrap();
    assert_eq!(back, d);
    let obs = back.get("_observations").and_then(Value::as_list).unwrap();
    assert_eq!(obs.len(), 3);
    assert_eq!(
        array(obs[1].get("gripper_matrix").unwrap()).shape(),
        &[4, 4]
    );
    let ic = array(obs[0].get("ignore_collisions").unwrap());
    assert!(ic.shape().is_empty());
    assert_eq!(obs[0].get("ignore_collisions").unwrap().as_f64(), Some(1.0));
    let misc = obs[2].get("misc").unwrap();
    assert_eq!(misc.get("keypoint").and_then(Value::as_i64), Some(2));
    assert_eq!(
        array(misc.get("front_camera_intrinsics").unwrap()).to_f64_vec()[8],
        4.0
    );
    let seed = back.get("random_seed").and_then(Value::as_list).unwrap();
    assert_eq!(seed[0].as_str(), Some("MT19937"));
    assert_eq!(array(&seed[1]).dtype(), DType::U32);
    assert_eq!(array(&seed[1]).len(), 624);
}

#[test]
fn scalars_and_containers_round_trip() {
    let ints = [
        0,
        1,
        255,
        256,
        65535,
        65536,
        -1,
        -129,
        1 << 31,
        -(1 << 31) - 1,
        1 << 40,
    ];
    let mut items: Vec<Value> = ints.iter().map(|&i| Value::Int(i)).collect();
    items.extend([i64::MAX, i64::MIN].map(Value::Int));
    items.extend([
        Value::Bool(true),
        Value::Bool(false),
        Value::None,
        Value::Float(-0.5),
    ]);
    items.push(Value::Bytes((0..=255u8).cycle().take(300).collect()));
    items.push(Value::Bytes(b"short".to_vec()));
    items.push(Value::Str("ünïcødé".into()));
    items.push(Value::List((0..2500).map(Value::Int).collect()));
    items.push(Value::Dict(
        (0..1500).map(|i| (Value::Int(i), Value::None)).collect(),
    ));
    for n in 0..6 {
        items.push(Value::Tuple((0..n).map(Value::Int).collect()));
    }
    items.push(Value::Global {
        module: "numpy".into(),
        name: "float64".into(),
    });
    items.push(Value::object("m", "Empty", vec![]));
    for dtype_array in [
        NdArray::from_f32(vec![2], &[1.5, -3.0]).unwrap(),
        NdArray::from_i64(vec![1, 2], &[i64::MIN, 5]).unwrap(),
        NdArray::from_i32(vec![0, 3], &[]).unwrap(),
        NdArray::from_u8(vec![3], &[0, 128, 255]).unwrap(),
        NdArray::from_bytes(DType::Bool, vec![2], vec![1, 0]).unwrap(),
        NdArray::from_bytes(DType::U16, vec![1], vec![1, 2]).unwrap(),
    ] {
        items.push(Value::Array(dtype_array));
    }
    let v = Value::List(items);
    assert_eq!(read_pickle(&write_pickle(&v)).unwrap(), v);
}

#[test]
fn ints_and_floats_match_cpython() {
    // `pickle.dumps(x, protocol=3)` for each x.
    let cases: &[(i64, &[u8])] = &[
        (255, b"\x80\x03K\xff."),
        (256, b"\x80\x03M\x00\x01."),
        (65536, b"\x80\x03J\x00\x00\x01\x00."),
        (-1, b"\x80\x03J\xff\xff\xff\xff."),
        (1 << 31, b"\x80\x03\x8a\x05\x00\x00\x00\x80\x00."),
        (-(1 << 31) - 1, b"\x80\x03\x8a\x05\xff\xff\xff\x7f\xff."),
        (
            i64::MAX,
            b"\x80\x03\x8a\x08\xff\xff\xff\xff\xff\xff\xff\x7f.",
        ),
        (
            i64::MIN,
            b"\x80\x03\x8a\x08\x00\x00\x00\x00\x00\x00\x00\x80.",
        ),
        (127 << 48, b"\x80\x03\x8a\x07\x00\x00\x00\x00\x00\x00\x7f."),
    ];
    for &(i, py) in cases {
        assert_eq!(write_pickle(&Value::Int(i)), py, "{i}");
        assert_eq!(read_pickle(py).unwrap(), Value::Int(i));
    }
    let half = b"\x80\x03G\xbf\xe0\x00\x00\x00\x00\x00\x00.";
    assert_eq!(write_pickle(&Value::Float(-0.5)), half);
}

#[test]
fn numpy2_protocol2_codecs_bytes() {
    let a = read_pickle(fixtures::P2).unwrap();
    assert_eq!(array(&a).dtype(), DType::F64);
    assert_eq!(array(&a).shape(), &[3]);
    assert_eq!(array(&a).to_f64_vec(), [1.5, -2.0, 3.25]);
}

#[test]
fn numpy2_protocol4_frame_memo_and_scalar() {
    let v = read_pickle(fixtures::P4).unwrap();
    let items = v.as_list().unwrap();
    assert_eq!(array(&items[0]).to_f64_vec(), [0.0, 1.0, 2.0]);
    // The scalar's dtype is the first array's, fetched with BINGET after its BUILD.
    assert!(array(&items[1]).shape().is_empty());
    assert_eq!(items[1].as_f64(), Some(2.5));
}

#[test]
fn numpy2_protocol5_frombuffer_bytearray8() {
    let v = read_pickle(fixtures::P5).unwrap();
    let a = array(&v);
    assert_eq!((a.dtype(), a.shape()), (DType::U16, &[2usize, 2][..]));
    assert_eq!(a.to_f64_vec(), [0.0, 1.0, 2.0, 3.0]);
}

#[test]
fn big_endian_is_swapped() {
    let v = read_pickle(fixtures::BIG_ENDIAN).unwrap();
    assert_eq!(array(&v).to_f64_vec(), [1.0, -2.0]);
    assert_eq!(&array(&v).bytes()[..8], &1.0f64.to_le_bytes());
}

#[test]
fn fortran_order_becomes_c_order() {
    let v = read_pickle(fixtures::FORTRAN).unwrap();
    let a = array(&v);
    assert_eq!((a.dtype(), a.shape()), (DType::I32, &[2usize, 3][..]));
    assert_eq!(a.to_f64_vec(), [0.0, 1.0, 2.0, 3.0, 4.0, 5.0]);
}

#[test]
fn instances_with_slots_and_protocol1() {
    let s = read_pickle(fixtures::SLOTS).unwrap();
    assert!(
        matches!(&s, Value::Object { module, name, .. } if module == "__main__" && name == "Slots")
    );
    assert_eq!(s.get("a"), Some(&Value::Int(1)));
    assert_eq!(s.get("b"), Some(&Value::Int(2)));
    let p = read_pickle(fixtures::PROTO1).unwrap();
    assert!(matches!(&p, Value::Object { name, .. } if name == "Plain"));
    assert_eq!(p.get("x").and_then(Value::as_f64), Some(2.5));
    assert!(p.get("y").unwrap().is_none());
}

#[test]
fn object_arrays_are_rejected() {
    let e = read_pickle(fixtures::OBJECT_ARRAY).unwrap_err();
    assert_eq!(e.kind, PickleErrorKind::Unsupported);
    assert!(e.to_string().contains("object arrays"), "{e}");
    assert_eq!(e.opcode, Some(b'b'));
}

#[test]
fn every_truncation_fails() {
    let demo = write_pickle(&demo(2));
    let all = [
        fixtures::P2,
        fixtures::P4,
        fixtures::P5,
        fixtures::FORTRAN,
        fixtures::SLOTS,
        fixtures::PROTO1,
        &demo,
    ];
    for bytes in all {
        read_pickle(bytes).unwrap();
        for n in 0..bytes.len() {
            let e = read_pickle(&bytes[..n]).unwrap_err();
            assert_eq!(e.kind, PickleErrorKind::Truncated, "prefix {n}: {e}");
        }
    }
}

#[test]
fn malformed_input_errors() {
    use PickleErrorKind as K;
    let e = read_pickle(b"\x80\x03\xff.").unwrap_err();
    assert_eq!(
        (e.kind, e.offset, e.opcode),
        (K::UnknownOpcode, Some(2), Some(0xff))
    );
    assert!(e.to_string().contains("at byte 2"), "{e}");
    assert_eq!(err_kind(b"\x80\x03t."), K::StackUnderflow);
    assert_eq!(err_kind(b"\x80\x03(K\x01\x86."), K::StackUnderflow);
    assert_eq!(err_kind(b"\x80\x03."), K::StackUnderflow);
    assert_eq!(err_kind(b"\x80\x03h\x05."), K::MemoMiss);
    assert_eq!(err_kind(b"\x80\x03j\xff\xff\xff\xff."), K::MemoMiss);
    assert_eq!(err_kind(b"\x80\x06N."), K::Unsupported);
    assert_eq!(err_kind(b"\x80\x03NQ."), K::Unsupported);
    assert_eq!(err_kind(b"\x80\x05\x97."), K::Unsupported);
    assert_eq!(err_kind(b"\x80\x03K\x01a."), K::StackUnderflow);
    assert_eq!(err_kind(b"\x80\x03]K\x01s."), K::StackUnderflow);
    assert_eq!(err_kind(b"\x80\x03K\x01K\x02R."), K::Invalid);
    assert_eq!(
        err_kind(b"\x80\x03\x8a\x09\x00\x00\x00\x00\x00\x00\x00\x00\x01."),
        K::Unsupported
    );
    // Lengths far beyond the input are refused before anything is allocated.
    assert_eq!(err_kind(b"\x80\x03X\xff\xff\xff\xff"), K::Truncated);
    assert_eq!(
        err_kind(b"\x80\x04\x8e\xff\xff\xff\xff\xff\xff\xff\xff"),
        K::Truncated
    );
    assert_eq!(err_kind(b"\x80\x03C\x05ab"), K::Truncated);
    // An array whose shape disagrees with its buffer.
    let mut bad = fixtures::FORTRAN.to_vec();
    let at = bad.windows(5).position(|w| w == b"K\x02K\x03\x86").unwrap();
    bad[at + 3] = 4;
    assert_eq!(err_kind(&bad), K::SizeMismatch);
    // A `_reconstruct` array that never gets its BUILD.
    let mut unbuilt = fixtures::FORTRAN.to_vec();
    let build = unbuilt.len() - 2;
    unbuilt[build] = b'0'; // POP the state instead of BUILD
    assert_eq!(err_kind(&unbuilt), K::Invalid);
}

#[test]
fn deep_cyclic_and_exploding_values_fail() {
    use PickleErrorKind as K;
    let nested = |depth: usize| {
        let mut b = b"\x80\x02]".to_vec();
        b.extend(std::iter::repeat_n(0x85, depth));
        b.push(b'.');
        b
    };
    let deepest = read_pickle(&nested(MAX_DEPTH - 1)).unwrap();
    assert_eq!(read_pickle(&write_pickle(&deepest)).unwrap(), deepest);
    assert_eq!(err_kind(&nested(MAX_DEPTH + 1)), K::TooDeep);
    assert_eq!(err_kind(&nested(1_000_000)), K::TooDeep);
    // A list that contains itself.
    assert_eq!(err_kind(b"\x80\x02]q\x00h\x00a."), K::TooDeep);
    // t[i+1] = (t[i], t[i]): 2^60 leaves from a few hundred bytes.
    let mut b = b"\x80\x02N\x85q\x00".to_vec();
    for i in 0..60u8 {
        b.extend([b'h', i, b'h', i, 0x86, b'q', i + 1]);
    }
    b.push(b'.');
    assert_eq!(err_kind(&b), K::TooLarge);
}

#[test]
fn ndarray_constructors_check_shapes() {
    let e = NdArray::from_f64(vec![2, 2], &[1.0; 3]).unwrap_err();
    assert_eq!(e.kind, PickleErrorKind::SizeMismatch);
    assert!(NdArray::from_f64(vec![usize::MAX, 2], &[]).is_err());
    let a = NdArray::from_f64(vec![], &[4.5]).unwrap();
    assert_eq!((a.len(), a.is_empty()), (1, false));
    assert_eq!(Value::Array(a).as_f64(), Some(4.5));
    assert_eq!(Value::Int(3).as_f64(), Some(3.0));
    assert_eq!(Value::Dict(vec![]).type_name(), "dict");
    assert_eq!(
        DType::from_numpy_str(DType::U16.numpy_str()),
        Some(DType::U16)
    );
}

proptest! {
    #[test]
    fn random_bytes_never_panic(bytes in prop::collection::vec(any::<u8>(), 0..600)) {
        let _ = read_pickle(&bytes);
        let mut with_header = b"\x80\x03".to_vec();
        with_header.extend(&bytes);
        let _ = read_pickle(&with_header);
    }

    #[test]
    fn mutated_pickles_never_panic(
        edits in prop::collection::vec((any::<prop::sample::Index>(), any::<u8>()), 1..8),
        which in 0usize..4,
    ) {
        let demo = write_pickle(&demo(1));
        let base = [fixtures::P4, fixtures::P5, fixtures::SLOTS, demo.as_slice()][which];
        let mut bytes = base.to_vec();
        for (i, b) in edits {
            let at = i.index(bytes.len());
            bytes[at] = b;
        }
        let _ = read_pickle(&bytes);
    }
}
