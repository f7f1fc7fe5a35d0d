//! The pickle module against real Python: demos written by `write_pickle` must load in Python
//! as `rlbench` `Demo`/`Observation` instances with NumPy arrays (stand-in classes, see
//! `tests/python/rlbench_standins.py`), and demos pickled by Python at protocols 2-5 must read
//! back with the right values. Needs python3 with numpy: skipped (with a note) where they are
//! missing, required when CI is set.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use tvve_data::pickle::{DType, NdArray, Value, read_pickle, write_pickle};

const SCRIPTS: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/python");

fn numpy_available() -> bool {
    if Command::new("python3")
        .args(["-c", "import numpy"])
        .output()
        .is_ok_and(|o| o.status.success())
    {
        return true;
    }
    assert!(
        std::env::var_os("CI").is_none(),
        "CI must install python3 + numpy (see .ci/run)"
    );
    eprintln!("skipped: python3 with numpy not found");
    false
}

/// Runs `python3 tests/python/<script> args...`; panics with its output unless it succeeds.
fn python(script: &str, args: &[&str]) -> String {
    let out = Command::new("python3")
        .arg(Path::new(SCRIPTS).join(script))
        .args(args)
        .env("PYTHONDONTWRITEBYTECODE", "1")
        .output()
        .expect("run python3");
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(
        out.status.success(),
        "{script} {args:?} failed:\n{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    stdout
}

/// A file in the temp dir, removed when dropped.
struct TempFile(PathBuf);

impl TempFile {
    fn new(name: &str) -> Self {
        let file = format!("tvve-pickle-{}-{name}.pkl", std::process::id());
        Self(std::env::temp_dir().join(file))
    }

    fn path(&self) -> &str {
        self.0.to_str().expect("UTF-8 temp path")
    }
}

impl Drop for TempFile {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.0);
    }
}

fn array(shape: Vec<usize>, f: impl Fn(usize) -> f64) -> Value {
    let n = shape.iter().product();
    let v: Vec<f64> = (0..n).map(f).collect();
    Value::Array(NdArray::from_f64(shape, &v).unwrap())
}

fn demo(n: usize) -> Value {
    let observations = (0..n)
        .map(|i| {
            let o = i as f64;
            let misc = Value::Dict(vec![
                (
                    Value::Str("front_camera_intrinsics".into()),
                    array(vec![3, 3], |k| if k % 4 == 0 { 100.0 + o } else { 0.0 }),
                ),
                (
                    Value::Str("front_camera_extrinsics".into()),
                    array(vec![4, 4], |k| f64::from(u8::from(k % 5 == 0))),
                ),
                (Value::Str("front_camera_near".into()), Value::Float(0.01)),
            ]);
            Value::object(
                "rlbench.backend.observation",
                "Observation",
                vec![
                    ("front_rgb".into(), Value::None),
                    (
                        "gripper_pose".into(),
                        array(vec![7], |k| o + k as f64 * 0.1),
                    ),
                    ("joint_positions".into(), array(vec![7], |k| -o - k as f64)),
                    ("gripper_matrix".into(), array(vec![4, 4], |k| k as f64)),
                    ("gripper_open".into(), Value::Float(1.0)),
                    ("ignore_collisions".into(), array(vec![], |_| 1.0)),
                    ("misc".into(), misc),
                ],
            )
        })
        .collect();
    let state: Vec<u32> = (0..624).collect();
    let seed = Value::Tuple(vec![
        Value::Str("MT19937".into()),
        Value::Array(NdArray::from_u32(vec![624], &state).unwrap()),
        Value::Int(624),
        Value::Int(0),
        Value::Float(0.0),
    ]);
    Value::object(
        "rlbench.demo",
        "Demo",
        vec![
            ("_observations".into(), Value::List(observations)),
            ("random_seed".into(), seed),
            ("num_reset_attempts".into(), Value::Int(1)),
        ],
    )
}

#[test]
fn python_loads_written_demo() {
    if !numpy_available() {
        return;
    }
    let file = TempFile::new("written");
    std::fs::write(&file.0, write_pickle(&demo(3))).unwrap();
    let out = python("check_demo_pickle.py", &[file.path(), "3"]);
    assert_eq!(out.trim(), "ok");
}

fn f64s(v: Option<&Value>) -> (Vec<usize>, Vec<f64>) {
    let a = v.and_then(Value::as_array).expect("an array");
    (a.shape().to_vec(), a.to_f64_vec())
}

fn close(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-12)
}

#[test]
fn reads_demos_pickled_by_python() {
    if !numpy_available() {
        return;
    }
    let n = 100;
    for protocol in 2..=5 {
        let file = TempFile::new(&format!("python-p{protocol}"));
        let count = n.to_string();
        python(
            "make_demo_pickle.py",
            &[file.path(), &count, &protocol.to_string()],
        );
        let bytes = std::fs::read(&file.0).unwrap();
        let t = Instant::now();
        let demo = read_pickle(&bytes).unwrap_or_else(|e| panic!("protocol {protocol}: {e}"));
        let took = t.elapsed();
        eprintln!(
            "protocol {protocol}: read {n} observations ({} KiB) in {:.2} ms",
            bytes.len() / 1024,
            took.as_secs_f64() * 1e3
        );
        assert!(matches!(&demo, Value::Object { name, .. } if name == "Demo"));
        let obs = demo.get("_observations").and_then(Value::as_list).unwrap();
        assert_eq!(obs.len(), n);
        for (i, o) in obs.iter().enumerate() {
            let f = i as f64;
            let (shape, pose) = f64s(o.get("gripper_pose"));
            let want: Vec<f64> = (0..7).map(|k| f + 0.1 * k as f64).collect();
            assert!(shape == [7] && close(&pose, &want), "{i}: {pose:?}");
            let (_, joints) = f64s(o.get("joint_positions"));
            assert!(close(&joints[..2], &[-f, -f - 0.1]), "{i}: {joints:?}");
            let (shape, m) = f64s(o.get("gripper_matrix"));
            assert_eq!(shape, [4, 4]);
            assert_eq!(m[5], f + 5.0);
            // Written from a Fortran-order array (a transpose): C order on reading.
            let (_, low) = f64s(o.get("task_low_dim_state"));
            assert_eq!(low, [0.0, 3.0, 6.0, 1.0, 4.0, 7.0, 2.0, 5.0, 8.0]);
            assert_eq!(o.get("gripper_open").and_then(Value::as_f64), Some(f % 2.0));
            assert_eq!(
                o.get("ignore_collisions").and_then(Value::as_f64),
                Some(1.0)
            );
            assert!(o.get("front_rgb").unwrap().is_none());
            let misc = o.get("misc").unwrap();
            let (shape, k) = f64s(misc.get("front_camera_intrinsics"));
            assert!(shape == [3, 3] && k[0] == f + 1.0 && k[1] == f);
            assert_eq!(
                misc.get("wrist_camera_far").and_then(Value::as_f64),
                Some(4.5)
            );
            let idx = misc.get("keypoint_idxs").and_then(Value::as_array).unwrap();
            assert_eq!(
                (idx.dtype(), idx.to_f64_vec()),
                (DType::I64, vec![3.0, 7.0])
            );
        }
        let seed = demo.get("random_seed").and_then(Value::as_list).unwrap();
        assert_eq!(seed[0].as_str(), Some("MT19937"));
        let mt = seed[1].as_array().unwrap();
        assert_eq!((mt.dtype(), mt.shape()), (DType::U32, &[624usize][..]));

        // What we read, written back, loads in Python again.
        let again = TempFile::new(&format!("rewritten-p{protocol}"));
        std::fs::write(&again.0, write_pickle(&demo)).unwrap();
        let out = python("check_demo_pickle.py", &[again.path(), &count]);
        assert_eq!(out.trim(), "ok");
    }
}
