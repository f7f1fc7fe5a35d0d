//! The typed contents of `low_dim_obs.pkl`: RLBench's `Demo` (a list of `Observation`s) with the
//! fields of `rlbench/demo.py` and `rlbench/backend/observation.py`, converted from and to the
//! generic pickle [`Value`] tree.
//!
//! Optional fields and their defaults: `ignore_collisions` exists only in PerAct's fork (absent ->
//! `None`; samples then use [`crate::SampleOptions::default_ignore_collisions`]);
//! `joint_forces`, `gripper_matrix`, `gripper_joint_positions`, `gripper_touch_forces` and
//! `task_low_dim_state` may be `None` when RLBench's observation config disabled them. Required:
//! `gripper_open`, `gripper_pose` (7) and `joint_velocities`. Unknown `misc` keys and extra Demo
//! attributes are kept, so a read-write round trip loses nothing.

use std::collections::BTreeMap;
use std::path::Path;

use nalgebra::{Matrix3, Matrix4};
pub use tvve_geom::CameraCalibration;

use crate::DataError;
use crate::pickle::{NdArray, Value};

/// RLBench's camera names, in the order of `Observation.__init__`.
pub const CAMERA_NAMES: [&str; 5] = [
    "left_shoulder",
    "right_shoulder",
    "overhead",
    "wrist",
    "front",
];

/// One frame of low-dimensional state.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Observation {
    /// Joint velocities (7).
    pub joint_velocities: Vec<f64>,
    /// Joint positions (7).
    pub joint_positions: Vec<f64>,
    /// Joint forces (7), if recorded.
    pub joint_forces: Option<Vec<f64>>,
    /// 1.0 open, 0.0 closed.
    pub gripper_open: f64,
    /// World pose of the tool tip: x, y, z, qx, qy, qz, qw.
    pub gripper_pose: [f64; 7],
    /// The same pose as a row-major 4x4, if recorded.
    pub gripper_matrix: Option<[f64; 16]>,
    /// Finger joint positions (2), if recorded.
    pub gripper_joint_positions: Option<[f64; 2]>,
    /// Finger touch forces (6), if recorded.
    pub gripper_touch_forces: Option<Vec<f64>>,
    /// Task-specific state, if recorded.
    pub task_low_dim_state: Option<Vec<f64>>,
    /// PerAct's flag for the waypoint being executed (absent in stock RLBench).
    pub ignore_collisions: Option<bool>,
    /// Calibration per camera present in `misc`.
    pub cameras: BTreeMap<String, CameraCalibration>,
    /// Other `misc` entries, kept as they are.
    pub misc_extra: Vec<(String, Value)>,
}

/// A demonstration.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Demo {
    /// The frames.
    pub observations: Vec<Observation>,
    /// NumPy's `RandomState.get_state()` tuple the scene was created with (None when unknown).
    pub random_seed: Value,
    /// PerAct's `variation_number` attribute, if present.
    pub variation_number: Option<i64>,
    /// Other Demo attributes (e.g. stock RLBench's `num_reset_attempts`), kept as they are.
    pub extra: Vec<(String, Value)>,
}

const IMAGE_FIELDS: [&str; 4] = ["rgb", "depth", "mask", "point_cloud"];

impl Demo {
    /// Reads a `Demo` from an unpickled value; `path` names the file in errors.
    pub fn from_value(value: &Value, path: &Path) -> Result<Demo, DataError> {
        let Value::Object { name, state, .. } = value else {
            return Err(DataError::field(
                path,
                "<root>",
                format!("expected a Demo object, got {}", value.type_name()),
            ));
        };
        if name != "Demo" {
            return Err(DataError::field(
                path,
                "<root>",
                format!("expected a Demo object, got {name}"),
            ));
        }
        let mut demo = Demo {
            random_seed: Value::None,
            ..Demo::default()
        };
        for (key, v) in state {
            match key.as_str() {
                "_observations" => {
                    let list = match v {
                        Value::List(l) | Value::Tuple(l) => l,
                        other => {
                            return Err(DataError::field(
                                path,
                                "_observations",
                                format!("expected a list, got {}", other.type_name()),
                            ));
                        }
                    };
                    demo.observations = list
                        .iter()
                        .enumerate()
                        .map(|(i, o)| Observation::from_value(o, path, i))
                        .collect::<Result<_, _>>()?;
                }
                "random_seed" => demo.random_seed = v.clone(),
                "variation_number" => {
                    demo.variation_number = Some(int(v, path, "variation_number")?)
                }
                _ => demo.extra.push((key.clone(), v.clone())),
            }
        }
        if !state.iter().any(|(k, _)| k == "_observations") {
            return Err(DataError::field(path, "_observations", "missing"));
        }
        Ok(demo)
    }

    /// The pickle value of this demo: a `rlbench.demo.Demo` instance.
    pub fn to_value(&self) -> Value {
        let mut state = vec![
            (
                "_observations".to_string(),
                Value::List(
                    self.observations
                        .iter()
                        .map(Observation::to_value)
                        .collect(),
                ),
            ),
            ("random_seed".to_string(), self.random_seed.clone()),
        ];
        if let Some(v) = self.variation_number {
            state.push(("variation_number".to_string(), Value::Int(v)));
        }
        state.extend(self.extra.iter().cloned());
        Value::Object {
            module: "rlbench.demo".into(),
            name: "Demo".into(),
            state,
        }
    }
}

impl Observation {
    fn from_value(value: &Value, path: &Path, index: usize) -> Result<Observation, DataError> {
        let field = |name: &str| format!("observation {index} {name}");
        let Value::Object { name, state, .. } = value else {
            return Err(DataError::field(
                path,
                field("<object>"),
                format!("expected an Observation, got {}", value.type_name()),
            ));
        };
        if name != "Observation" {
            return Err(DataError::field(
                path,
                field("<object>"),
                format!("expected an Observation, got {name}"),
            ));
        }
        let get = |key: &str| {
            state
                .iter()
                .find(|(k, _)| k == key)
                .map(|(_, v)| v)
                .filter(|v| !matches!(v, Value::None))
        };
        let required =
            |key: &str| get(key).ok_or_else(|| DataError::field(path, field(key), "missing"));
        let numbers = |key: &str, v: &Value| numbers(v, path, &field(key));
        let optional = |key: &str| get(key).map(|v| numbers(key, v)).transpose();
        let fixed = |key: &str, v: &Value, n: usize| -> Result<Vec<f64>, DataError> {
            let got = numbers(key, v)?;
            if got.len() != n {
                return Err(DataError::field(
                    path,
                    field(key),
                    format!("expected {n} numbers, got {}", got.len()),
                ));
            }
            Ok(got)
        };
        let pose = fixed("gripper_pose", required("gripper_pose")?, 7)?;
        let mut obs = Observation {
            joint_velocities: numbers("joint_velocities", required("joint_velocities")?)?,
            joint_positions: optional("joint_positions")?.unwrap_or_default(),
            joint_forces: optional("joint_forces")?,
            gripper_open: scalar(required("gripper_open")?, path, &field("gripper_open"))?,
            gripper_pose: pose.try_into().expect("checked length"),
            gripper_matrix: get("gripper_matrix")
                .map(|v| {
                    fixed("gripper_matrix", v, 16).map(|m| m.try_into().expect("checked length"))
                })
                .transpose()?,
            gripper_joint_positions: get("gripper_joint_positions")
                .map(|v| fixed("gripper_joint_positions", v, 2).map(|m| [m[0], m[1]]))
                .transpose()?,
            gripper_touch_forces: optional("gripper_touch_forces")?,
            task_low_dim_state: optional("task_low_dim_state")?,
            ignore_collisions: get("ignore_collisions")
                .map(|v| scalar(v, path, &field("ignore_collisions")).map(|x| x != 0.0))
                .transpose()?,
            ..Observation::default()
        };
        if let Some(misc) = get("misc") {
            read_misc(misc, path, &field("misc"), &mut obs)?;
        }
        Ok(obs)
    }

    fn to_value(&self) -> Value {
        let arr =
            |v: &[f64]| Value::Array(NdArray::from_f64(vec![v.len()], v).expect("shape matches"));
        let opt = |v: &Option<Vec<f64>>| v.as_deref().map_or(Value::None, arr);
        let mut state: Vec<(String, Value)> = Vec::new();
        for cam in CAMERA_NAMES {
            for kind in IMAGE_FIELDS {
                state.push((format!("{cam}_{kind}"), Value::None));
            }
        }
        state.extend([
            ("joint_velocities".to_string(), arr(&self.joint_velocities)),
            ("joint_positions".to_string(), arr(&self.joint_positions)),
            ("joint_forces".to_string(), opt(&self.joint_forces)),
            ("gripper_open".to_string(), Value::Float(self.gripper_open)),
            ("gripper_pose".to_string(), arr(&self.gripper_pose)),
            (
                "gripper_matrix".to_string(),
                self.gripper_matrix.map_or(Value::None, |m| {
                    Value::Array(NdArray::from_f64(vec![4, 4], &m).expect("16 values"))
                }),
            ),
            (
                "gripper_joint_positions".to_string(),
                self.gripper_joint_positions
                    .map_or(Value::None, |v| arr(&v)),
            ),
            (
                "gripper_touch_forces".to_string(),
                opt(&self.gripper_touch_forces),
            ),
            (
                "task_low_dim_state".to_string(),
                opt(&self.task_low_dim_state),
            ),
        ]);
        if let Some(ic) = self.ignore_collisions {
            let flag = if ic { 1.0 } else { 0.0 };
            state.push((
                "ignore_collisions".to_string(),
                Value::Array(NdArray::from_f64(vec![], &[flag]).expect("0-d")),
            ));
        }
        let mut misc: Vec<(Value, Value)> = Vec::new();
        for (cam, c) in &self.cameras {
            let m4: Vec<f64> = (0..16).map(|i| c.extrinsics[(i / 4, i % 4)]).collect();
            let m3: Vec<f64> = (0..9).map(|i| c.intrinsics[(i / 3, i % 3)]).collect();
            misc.push((
                Value::Str(format!("{cam}_camera_extrinsics")),
                Value::Array(NdArray::from_f64(vec![4, 4], &m4).expect("16")),
            ));
            misc.push((
                Value::Str(format!("{cam}_camera_intrinsics")),
                Value::Array(NdArray::from_f64(vec![3, 3], &m3).expect("9")),
            ));
            misc.push((
                Value::Str(format!("{cam}_camera_near")),
                Value::Float(c.near),
            ));
            misc.push((Value::Str(format!("{cam}_camera_far")), Value::Float(c.far)));
        }
        misc.extend(
            self.misc_extra
                .iter()
                .map(|(k, v)| (Value::Str(k.clone()), v.clone())),
        );
        state.push(("misc".to_string(), Value::Dict(misc)));
        Value::Object {
            module: "rlbench.backend.observation".into(),
            name: "Observation".into(),
            state,
        }
    }
}

/// The `misc` keys of a camera's calibration, after `<camera>`.
const CALIBRATION_SUFFIXES: [&str; 4] = [
    "_camera_extrinsics",
    "_camera_intrinsics",
    "_camera_near",
    "_camera_far",
];

/// Splits `misc` into per-camera calibrations and the rest.
fn read_misc(
    misc: &Value,
    path: &Path,
    field: &str,
    obs: &mut Observation,
) -> Result<(), DataError> {
    let Value::Dict(entries) = misc else {
        return Err(DataError::field(
            path,
            field,
            format!("expected a dict, got {}", misc.type_name()),
        ));
    };
    let mut parts: BTreeMap<String, [Option<&Value>; 4]> = BTreeMap::new();
    for (k, v) in entries {
        let Value::Str(key) = k else {
            obs.misc_extra.push((format!("{k:?}"), v.clone()));
            continue;
        };
        let slot = CALIBRATION_SUFFIXES
            .iter()
            .enumerate()
            .find_map(|(i, suffix)| key.strip_suffix(suffix).map(|cam| (i, cam)));
        match slot {
            Some((i, cam)) if CAMERA_NAMES.contains(&cam) => {
                parts.entry(cam.to_string()).or_default()[i] = Some(v)
            }
            _ => obs.misc_extra.push((key.clone(), v.clone())),
        }
    }
    for (cam, [e, k, n, f]) in parts {
        let name = |what: &str| format!("{field} {cam}_camera_{what}");
        fn need<'v>(
            v: Option<&'v Value>,
            path: &Path,
            field: String,
        ) -> Result<&'v Value, DataError> {
            v.ok_or_else(|| DataError::field(path, field, "missing"))
        }
        let e = numbers(
            need(e, path, name("extrinsics"))?,
            path,
            &name("extrinsics"),
        )?;
        let k = numbers(
            need(k, path, name("intrinsics"))?,
            path,
            &name("intrinsics"),
        )?;
        if e.len() != 16 || k.len() != 9 {
            return Err(DataError::field(
                path,
                name("extrinsics/intrinsics"),
                format!(
                    "expected 4x4 and 3x3, got {} and {} numbers",
                    e.len(),
                    k.len()
                ),
            ));
        }
        obs.cameras.insert(
            cam.clone(),
            CameraCalibration {
                extrinsics: Matrix4::from_row_slice(&e),
                intrinsics: Matrix3::from_row_slice(&k),
                near: scalar(need(n, path, name("near"))?, path, &name("near"))?,
                far: scalar(need(f, path, name("far"))?, path, &name("far"))?,
            },
        );
    }
    Ok(())
}

/// A numeric array or list as f64s (row-major).
fn numbers(v: &Value, path: &Path, field: &str) -> Result<Vec<f64>, DataError> {
    match v {
        Value::Array(a) => Ok(a.to_f64_vec()),
        Value::List(items) | Value::Tuple(items) => {
            items.iter().map(|x| scalar(x, path, field)).collect()
        }
        other => Err(DataError::field(
            path,
            field,
            format!("expected numbers, got {}", other.type_name()),
        )),
    }
}

/// A number: int, float, bool, or a one-element array.
fn scalar(v: &Value, path: &Path, field: &str) -> Result<f64, DataError> {
    v.as_f64().ok_or_else(|| {
        DataError::field(
            path,
            field,
            format!("expected a number, got {}", v.type_name()),
        )
    })
}

fn int(v: &Value, path: &Path, field: &str) -> Result<i64, DataError> {
    match v {
        Value::Int(i) => Ok(*i),
        other => scalar(other, path, field).map(|x| x as i64),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pickle::{read_pickle, write_pickle};

    fn observation() -> Observation {
        let calib = tvve_geom::rlbench_camera_rig(128).unwrap()[0].1;
        Observation {
            joint_velocities: vec![0.0; 7],
            joint_positions: vec![0.1; 7],
            gripper_open: 1.0,
            gripper_pose: [0.3, 0.0, 1.0, 0.0, 1.0, 0.0, 0.0],
            gripper_joint_positions: Some([0.04, 0.04]),
            ignore_collisions: Some(true),
            cameras: BTreeMap::from([("front".to_string(), calib)]),
            misc_extra: vec![("variation_index".to_string(), Value::Int(2))],
            ..Observation::default()
        }
    }

    #[test]
    fn round_trips_through_pickle_bytes() {
        let demo = Demo {
            observations: vec![observation(), observation()],
            random_seed: Value::None,
            variation_number: Some(4),
            extra: vec![("num_reset_attempts".to_string(), Value::Int(1))],
        };
        let bytes = write_pickle(&demo.to_value());
        let back = Demo::from_value(&read_pickle(&bytes).unwrap(), Path::new("mem.pkl")).unwrap();
        assert_eq!(back, demo);
    }

    /// Replaces one field of observation 0 in the pickled value.
    fn with_field(key: &str, value: Value) -> Value {
        let mut v = Demo {
            observations: vec![observation()],
            ..Demo::default()
        }
        .to_value();
        if let Value::Object { state, .. } = &mut v
            && let Some((_, Value::List(obs))) =
                state.iter_mut().find(|(k, _)| k == "_observations")
            && let Value::Object { state, .. } = &mut obs[0]
        {
            state.retain(|(k, _)| k != key);
            state.push((key.to_string(), value));
        }
        v
    }

    #[test]
    fn wrong_types_name_the_field_and_optional_fields_default() {
        let path = Path::new("episode7/low_dim_obs.pkl");
        let err = Demo::from_value(&with_field("gripper_pose", Value::Str("x".into())), path)
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("episode7")
                && err.contains("observation 0 gripper_pose")
                && err.contains("str"),
            "{err}"
        );
        let short = Value::Array(NdArray::from_f64(vec![6], &[0.0; 6]).unwrap());
        let err = Demo::from_value(&with_field("gripper_pose", short), path)
            .unwrap_err()
            .to_string();
        assert!(err.contains("expected 7 numbers, got 6"), "{err}");
        let err = Demo::from_value(&with_field("gripper_open", Value::None), path)
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("gripper_open") && err.contains("missing"),
            "{err}"
        );
        // Stock RLBench has no ignore_collisions: None, not an error.
        let stock = Demo::from_value(&with_field("ignore_collisions", Value::None), path).unwrap();
        assert_eq!(stock.observations[0].ignore_collisions, None);
        let err = Demo::from_value(&Value::List(vec![]), path)
            .unwrap_err()
            .to_string();
        assert!(err.contains("expected a Demo object"), "{err}");
    }
}
