//! Held-out validation during training: the greedy policy (the inference path of closed-loop
//! evaluation, no simulator) on samples of episodes no training sample comes from, and the
//! teacher-forced heatmap losses on the same samples.
//!
//! What it reports is what tells whether a policy will act well, not the training loss:
//! translation error of the stage-1 point and of the final point in millimetres (median, p90),
//! rotation error per Euler axis in degrees and exact-bin accuracy, gripper and collision
//! accuracy, the heatmap cross-entropy in excess of its target-entropy floor (0 = the predicted
//! heatmaps equal the soft targets), and `action_ok`, the share of samples whose whole action is
//! within [`OK_MM`], [`OK_DEG`] per axis and has the right gripper state. The same errors are
//! also broken down per task ([`TaskValidation`]): a multi-task mean hides which task fails.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};
use tvve_data::TrainingSample;
use tvve_geom::SceneBounds;
use tvve_model::ModelConfig;
use tvve_model::pipeline::{ActionTarget, Observation, StepOptions, Tvve, ViewSource};
use tvve_plot::quantile;

use crate::TrainError;
use crate::dataset::Dataset;

/// Position tolerance of `action_ok`, millimetres.
pub const OK_MM: f64 = 15.0;
/// Rotation tolerance of `action_ok` per Euler axis, degrees (two 5-degree bins).
pub const OK_DEG: f64 = 10.0;

/// Validation metrics over a set of samples.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ValidationMetrics {
    /// Samples evaluated.
    pub samples: usize,
    /// Stage-1 point to target distance, median, mm.
    pub stage1_mm_median: f64,
    /// Stage-1 point to target distance, 90th percentile, mm.
    pub stage1_mm_p90: f64,
    /// Final (stage-2) point to target distance, median, mm.
    pub final_mm_median: f64,
    /// Final point to target distance, 90th percentile, mm.
    pub final_mm_p90: f64,
    /// Mean rotation error per Euler axis (x, y, z) in degrees, cyclic bin distance.
    pub rotation_deg: [f64; 3],
    /// Share of samples with the exact bin, per axis.
    pub rotation_bin_accuracy: [f64; 3],
    /// Share of samples with all three bins exact.
    pub rotation_exact: f64,
    /// Share with the right gripper state.
    pub gripper_accuracy: f64,
    /// Share with the right ignore-collisions flag.
    pub collision_accuracy: f64,
    /// Stage-1 heatmap cross-entropy minus its floor (teacher-forced, no augmentation).
    pub coarse_excess: f64,
    /// Stage-2 heatmap cross-entropy minus its floor.
    pub fine_excess: f64,
    /// Share of samples within [`OK_MM`], [`OK_DEG`] per axis, with the right gripper state.
    pub action_ok: f64,
    /// The headline errors of each task's samples (records written before this field: empty).
    #[serde(default)]
    pub per_task: BTreeMap<String, TaskValidation>,
}

/// One task's share of a validation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TaskValidation {
    /// Samples of this task.
    pub samples: usize,
    /// Final point distance, median, mm.
    pub final_mm_median: f64,
    /// Final point distance, 90th percentile, mm.
    pub final_mm_p90: f64,
    /// Mean rotation error per Euler axis, degrees.
    pub rotation_deg: [f64; 3],
    /// Share with the right gripper state.
    pub gripper_accuracy: f64,
    /// Share within the `action_ok` tolerances.
    pub action_ok: f64,
}

impl ValidationMetrics {
    /// Whether `self` is better than `other`: more acceptable actions, then a smaller median
    /// final error.
    pub fn better_than(&self, other: &ValidationMetrics) -> bool {
        (self.action_ok, -self.final_mm_median) > (other.action_ok, -other.final_mm_median)
    }

    /// The progress-line summary.
    pub fn summary(&self) -> String {
        format!(
            "val ok {:.0}% final {:.0}mm s1 {:.0}mm rot {:.0}/{:.0}/{:.0}deg grip {:.0}%",
            100.0 * self.action_ok,
            self.final_mm_median,
            self.stage1_mm_median,
            self.rotation_deg[0],
            self.rotation_deg[1],
            self.rotation_deg[2],
            100.0 * self.gripper_accuracy
        )
    }
}

/// The error of one greedy action against its target.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SampleError {
    /// Stage-1 point distance, mm.
    pub stage1_mm: f64,
    /// Final point distance, mm.
    pub final_mm: f64,
    /// Cyclic bin distance per axis, degrees.
    pub rotation_deg: [f64; 3],
    /// Bins exact per axis.
    pub bin_exact: [bool; 3],
    /// Gripper right.
    pub gripper_ok: bool,
    /// Collision flag right.
    pub collision_ok: bool,
}

impl SampleError {
    /// Compares a greedy action with its target (`bins` rotation bins per axis).
    pub fn of(action: &tvve_model::pipeline::Action, target: &ActionTarget, bins: usize) -> Self {
        let mm = |p: [f64; 3]| {
            let t = target.position.xyz;
            1000.0 * ((p[0] - t[0]).powi(2) + (p[1] - t[1]).powi(2) + (p[2] - t[2]).powi(2)).sqrt()
        };
        let per_bin = 360.0 / bins as f64;
        let distance = |a: usize, b: usize| {
            let d = a.abs_diff(b) % bins;
            d.min(bins - d) as f64 * per_bin
        };
        SampleError {
            stage1_mm: mm(action.stage1_point),
            final_mm: mm(action.position),
            rotation_deg: std::array::from_fn(|i| {
                distance(action.rotation_bins[i], target.rotation_bins[i])
            }),
            bin_exact: std::array::from_fn(|i| action.rotation_bins[i] == target.rotation_bins[i]),
            gripper_ok: action.gripper_open == target.gripper_open,
            collision_ok: action.ignore_collisions == target.ignore_collisions,
        }
    }

    /// Within the `action_ok` tolerances.
    pub fn ok(&self) -> bool {
        self.final_mm <= OK_MM && self.rotation_deg.iter().all(|&d| d <= OK_DEG) && self.gripper_ok
    }
}

/// At most `max` samples spread evenly over `samples` (all of them when there are fewer), so
/// the same subset is used at every validation.
pub fn subset(samples: &[TrainingSample], max: usize) -> Vec<TrainingSample> {
    if samples.len() <= max || max == 0 {
        return samples.to_vec();
    }
    (0..max)
        .map(|i| samples[i * samples.len() / max].clone())
        .collect()
}

/// Evaluates `model` on `val` (converted with `data`'s vocabulary and tasks, no augmentation),
/// with the stage-2 views the stage being trained uses.
pub fn validate(
    model: &Tvve,
    config: &ModelConfig,
    data: &Dataset,
    val: &[TrainingSample],
    bounds: &SceneBounds,
    views: ViewSource,
) -> Result<ValidationMetrics, TrainError> {
    if val.is_empty() {
        return Err(TrainError::Option {
            option: "--val".into(),
            message: "no validation samples".into(),
        });
    }
    let pairs: Vec<(Observation, ActionTarget)> = val
        .iter()
        .enumerate()
        .map(|(i, s)| data.inputs(s, config, bounds, false, i as u64))
        .collect::<Result<_, _>>()?;
    let act_options = StepOptions {
        views,
        ..StepOptions::inference(*bounds)
    };
    let mut errors = Vec::with_capacity(pairs.len());
    for (obs, target) in &pairs {
        let action = model.act(config, obs, &act_options)?;
        errors.push(SampleError::of(&action, target, config.head.rotation_bins));
    }
    let loss_options = StepOptions {
        zoom_noise: false,
        teacher_noise: false,
        ..act_options
    };
    let (mut coarse, mut fine) = (0.0, 0.0);
    for chunk in pairs.chunks(8) {
        let (obs, targets): (Vec<Observation>, Vec<ActionTarget>) = chunk.iter().cloned().unzip();
        let out = model.losses(config, &obs, &targets, &loss_options)?;
        let l = &out.losses;
        let host = |t: burn::tensor::Tensor<1>| -> f64 {
            t.try_into_vec_as::<f32>()
                .expect("losses read back")
                .iter()
                .map(|&v| v as f64)
                .sum()
        };
        coarse += host(l.coarse.clone() - l.coarse_floor.clone());
        fine += host(l.fine.clone() - (l.heatmap_floor.clone() - l.coarse_floor.clone()));
    }
    let n = pairs.len() as f64;
    let mut metrics = summarise(&errors, coarse / n, fine / n);
    metrics.per_task = per_task(val.iter().map(|s| s.task.as_str()).zip(&errors));
    Ok(metrics)
}

/// The errors grouped by task name.
pub fn per_task<'a>(
    errors: impl IntoIterator<Item = (&'a str, &'a SampleError)>,
) -> BTreeMap<String, TaskValidation> {
    let mut groups: BTreeMap<String, Vec<SampleError>> = BTreeMap::new();
    for (task, e) in errors {
        groups.entry(task.to_string()).or_default().push(*e);
    }
    groups
        .into_iter()
        .map(|(task, errors)| {
            let m = summarise(&errors, f64::NAN, f64::NAN);
            let v = TaskValidation {
                samples: m.samples,
                final_mm_median: m.final_mm_median,
                final_mm_p90: m.final_mm_p90,
                rotation_deg: m.rotation_deg,
                gripper_accuracy: m.gripper_accuracy,
                action_ok: m.action_ok,
            };
            (task, v)
        })
        .collect()
}

/// A Markdown table of one validation's per-task errors.
pub fn per_task_table(metrics: &ValidationMetrics) -> String {
    let mut out = String::from(
        "| task | samples | final mm (median / p90) | rotation deg (x / y / z) | gripper | action ok |\n\
         |---|---|---|---|---|---|\n",
    );
    for (task, m) in &metrics.per_task {
        out += &format!(
            "| {task} | {} | {:.1} / {:.1} | {:.1} / {:.1} / {:.1} | {:.0} % | {:.0} % |\n",
            m.samples,
            m.final_mm_median,
            m.final_mm_p90,
            m.rotation_deg[0],
            m.rotation_deg[1],
            m.rotation_deg[2],
            100.0 * m.gripper_accuracy,
            100.0 * m.action_ok
        );
    }
    out
}

/// The metrics of a set of per-sample errors and the mean heatmap excesses.
pub fn summarise(
    errors: &[SampleError],
    coarse_excess: f64,
    fine_excess: f64,
) -> ValidationMetrics {
    let n = errors.len().max(1) as f64;
    let share =
        |f: &dyn Fn(&SampleError) -> bool| errors.iter().filter(|e| f(e)).count() as f64 / n;
    let stage1: Vec<f64> = errors.iter().map(|e| e.stage1_mm).collect();
    let fin: Vec<f64> = errors.iter().map(|e| e.final_mm).collect();
    ValidationMetrics {
        samples: errors.len(),
        stage1_mm_median: quantile(&stage1, 0.5),
        stage1_mm_p90: quantile(&stage1, 0.9),
        final_mm_median: quantile(&fin, 0.5),
        final_mm_p90: quantile(&fin, 0.9),
        rotation_deg: std::array::from_fn(|i| {
            errors.iter().map(|e| e.rotation_deg[i]).sum::<f64>() / n
        }),
        rotation_bin_accuracy: std::array::from_fn(|i| share(&|e| e.bin_exact[i])),
        rotation_exact: share(&|e| e.bin_exact.iter().all(|&b| b)),
        gripper_accuracy: share(&|e| e.gripper_ok),
        collision_accuracy: share(&|e| e.collision_ok),
        coarse_excess,
        fine_excess,
        action_ok: share(&|e| e.ok()),
        per_task: BTreeMap::new(),
    }
}

/// The last validation of each stage recorded in a run's `metrics.jsonl`: `(stage, step,
/// metrics)`, in stage order.
pub fn last_validations(
    run: &std::path::Path,
) -> Result<Vec<(u8, usize, ValidationMetrics)>, TrainError> {
    let path = run.join("metrics.jsonl");
    let text = std::fs::read_to_string(&path).map_err(|e| TrainError::io(&path, e))?;
    let mut last: std::collections::BTreeMap<u8, (usize, ValidationMetrics)> = Default::default();
    for line in text
        .lines()
        .filter(|l| l.contains("\"kind\":\"validation\""))
    {
        let v: serde_json::Value = serde_json::from_str(line).map_err(|e| TrainError::Data {
            path: path.display().to_string(),
            message: format!("not JSON lines: {e}"),
        })?;
        let fields: serde_json::Map<String, serde_json::Value> = v
            .as_object()
            .into_iter()
            .flatten()
            .filter_map(|(k, v)| k.strip_prefix("val_").map(|k| (k.to_string(), v.clone())))
            .collect();
        let metrics: ValidationMetrics =
            serde_json::from_value(fields.into()).map_err(|e| TrainError::Data {
                path: path.display().to_string(),
                message: format!("a validation record: {e}"),
            })?;
        let stage = v["stage"].as_u64().unwrap_or(0) as u8;
        let step = v["step"].as_u64().unwrap_or(0) as usize + 1;
        last.insert(stage, (step, metrics));
    }
    Ok(last
        .into_iter()
        .map(|(s, (step, m))| (s, step, m))
        .collect())
}

/// A Markdown table of validations (one row each).
pub fn validation_table(rows: &[(u8, usize, ValidationMetrics)]) -> String {
    let mut out = String::from(
        "| stage | step | samples | final mm (median / p90) | stage-1 mm (median) | rotation deg (x / y / z) | all bins exact | gripper | collision | action ok |\n\
         |---|---|---|---|---|---|---|---|---|---|\n",
    );
    for (stage, step, m) in rows {
        out += &format!(
            "| {stage} | {step} | {} | {:.1} / {:.1} | {:.1} | {:.1} / {:.1} / {:.1} | {:.0} % | {:.0} % | {:.0} % | {:.0} % |\n",
            m.samples,
            m.final_mm_median,
            m.final_mm_p90,
            m.stage1_mm_median,
            m.rotation_deg[0],
            m.rotation_deg[1],
            m.rotation_deg[2],
            100.0 * m.rotation_exact,
            100.0 * m.gripper_accuracy,
            100.0 * m.collision_accuracy,
            100.0 * m.action_ok
        );
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn last_validation_per_stage_reads_back_from_metrics() {
        let run = std::env::temp_dir().join(format!("tvve-lastval-{}", std::process::id()));
        std::fs::create_dir_all(&run).unwrap();
        let m = |mm: f64| {
            summarise(
                &[SampleError {
                    stage1_mm: 1.0,
                    final_mm: mm,
                    rotation_deg: [0.0; 3],
                    bin_exact: [true; 3],
                    gripper_ok: true,
                    collision_ok: false,
                }],
                0.1,
                0.2,
            )
        };
        let mut text = String::from("{\"stage\":1,\"step\":0,\"loss\":3.0}\n");
        for (stage, step, mm) in [(1, 9, 50.0), (1, 19, 20.0), (3, 4, 12.0)] {
            let mut line = serde_json::json!({"stage": stage, "step": step, "kind": "validation"});
            for (k, v) in serde_json::to_value(m(mm)).unwrap().as_object().unwrap() {
                line[format!("val_{k}")] = v.clone();
            }
            text += &format!("{line}\n");
        }
        std::fs::write(run.join("metrics.jsonl"), text).unwrap();
        let rows = last_validations(&run).unwrap();
        assert_eq!(rows.len(), 2);
        assert_eq!(
            (rows[0].0, rows[0].1, rows[0].2.final_mm_median),
            (1, 20, 20.0)
        );
        assert_eq!((rows[1].0, rows[1].1), (3, 5));
        let table = validation_table(&rows);
        assert!(table.contains("| 1 | 20 | 1 | 20.0 / 20.0 |"), "{table}");
        std::fs::remove_dir_all(run).unwrap();
    }

    #[test]
    fn summary_counts_tolerances_and_wraps_rotation_bins() {
        let good = SampleError {
            stage1_mm: 30.0,
            final_mm: 10.0,
            rotation_deg: [5.0, 0.0, 10.0],
            bin_exact: [false, true, false],
            gripper_ok: true,
            collision_ok: true,
        };
        let far = SampleError {
            final_mm: 40.0,
            ..good
        };
        let m = summarise(&[good, far], 0.5, 0.25);
        assert_eq!(m.samples, 2);
        assert_eq!(m.action_ok, 0.5);
        assert_eq!(m.final_mm_median, 25.0);
        assert_eq!(m.rotation_bin_accuracy, [0.0, 1.0, 0.0]);
        assert_eq!(m.rotation_exact, 0.0);
        assert!(m.better_than(&summarise(&[far, far], 0.0, 0.0)));
        assert!(!summarise(&[far, far], 0.0, 0.0).better_than(&m));
    }

    #[test]
    fn per_task_groups_errors_by_task_and_round_trips_through_json() {
        let good = SampleError {
            stage1_mm: 30.0,
            final_mm: 10.0,
            rotation_deg: [0.0, 0.0, 10.0],
            bin_exact: [true, true, false],
            gripper_ok: true,
            collision_ok: true,
        };
        let far = SampleError {
            final_mm: 90.0,
            gripper_ok: false,
            ..good
        };
        let errors = [good, far, good];
        let tasks = ["b_task", "a_task", "b_task"];
        let mut m = summarise(&errors, 0.0, 0.0);
        m.per_task = per_task(tasks.into_iter().zip(&errors));
        assert_eq!(m.per_task.len(), 2);
        let a = &m.per_task["a_task"];
        assert_eq!((a.samples, a.final_mm_median, a.action_ok), (1, 90.0, 0.0));
        let b = &m.per_task["b_task"];
        assert_eq!((b.samples, b.final_mm_median, b.action_ok), (2, 10.0, 1.0));
        let table = per_task_table(&m);
        assert!(table.find("a_task").unwrap() < table.find("b_task").unwrap());
        assert!(table.contains("| b_task | 2 | 10.0 / 10.0 |"), "{table}");
        let back: ValidationMetrics =
            serde_json::from_value(serde_json::to_value(&m).unwrap()).unwrap();
        assert_eq!(back.per_task, m.per_task);
        // Records written before the breakdown existed still read.
        let mut old = serde_json::to_value(&m).unwrap();
        old.as_object_mut().unwrap().remove("per_task");
        let old: ValidationMetrics = serde_json::from_value(old).unwrap();
        assert!(old.per_task.is_empty());
    }
}
