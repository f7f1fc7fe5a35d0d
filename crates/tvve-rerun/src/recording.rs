//! [`RerunRecording`]: a `.rrd` file that receives every inference step as a
//! [`StepObserver`]. Entities (world frame, metres, z up):
//!
//! - `world/cloud`: the fused point cloud the policy was given (thinned to a point budget);
//! - `world/stage1/view_K`, `world/stage2/view_K`: each virtual camera as a transform and a
//!   pinhole, with its rendered view (`.../rgb`) and heatmap overlay (`.../heatmap`) beneath;
//! - `world/stage1_point`: MVT-1's point, where stage 2 zooms in;
//! - `world/action`: the predicted gripper pose (axes) and `world/action/point` (green open,
//!   red closed);
//! - `step`: a text log of the task, instruction, views and action; `timings/*`: stage times.
//!
//! Timelines: `step` counts every step recorded, `episode` numbers episodes (requests for the
//! server) and `episode_step` is the policy step within one.

use std::path::{Path, PathBuf};

use rerun::{RecordingStream, RecordingStreamBuilder};
use tvve_geom::Camera;
use tvve_model::pipeline::{
    ActTrace, Action, Observation, ObserverError, StepContext, StepObserver,
};
use tvve_render::FeatureImages;

use crate::convert::{frustum, heatmap_rgba, thinned_cloud};

/// Most cloud points logged per step (the fused cloud of five 128 px cameras has ~80k).
pub const DEFAULT_POINT_BUDGET: usize = 40_000;

/// A Rerun recording written to a file.
pub struct RerunRecording {
    stream: RecordingStream,
    path: PathBuf,
    steps: i64,
    point_budget: usize,
}

impl RerunRecording {
    /// Starts the recording `path` (created or truncated), application id `application`.
    pub fn create(path: &Path, application: &'static str) -> Result<Self, ObserverError> {
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir)
                .map_err(|e| ObserverError(format!("{}: {e}", dir.display())))?;
        }
        let stream = RecordingStreamBuilder::new(application)
            .save(path)
            .map_err(|e| ObserverError(format!("{}: {e}", path.display())))?;
        let recording = RerunRecording {
            stream,
            path: path.to_path_buf(),
            steps: 0,
            point_budget: DEFAULT_POINT_BUDGET,
        };
        recording.log_static("world", &rerun::ViewCoordinates::RIGHT_HAND_Z_UP())?;
        Ok(recording)
    }

    /// At most `budget` cloud points per step.
    pub fn with_point_budget(mut self, budget: usize) -> Self {
        self.point_budget = budget.max(1);
        self
    }

    /// The file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Steps recorded so far.
    pub fn steps(&self) -> usize {
        self.steps as usize
    }

    fn error(&self, e: impl std::fmt::Display) -> ObserverError {
        ObserverError(format!("{}: {e}", self.path.display()))
    }

    fn log(&self, entity: &str, archetype: &impl rerun::AsComponents) -> Result<(), ObserverError> {
        self.stream
            .log(entity, archetype)
            .map_err(|e| self.error(e))
    }

    fn log_static(
        &self,
        entity: &str,
        archetype: &impl rerun::AsComponents,
    ) -> Result<(), ObserverError> {
        self.stream
            .log_static(entity, archetype)
            .map_err(|e| self.error(e))
    }

    /// One virtual camera: its pose, frustum, rendered view and heatmap.
    fn log_view(
        &self,
        entity: &str,
        camera: &Camera,
        target: [f64; 3],
        images: &FeatureImages,
        view: usize,
        heatmap: Option<&Vec<f32>>,
    ) -> Result<(), ObserverError> {
        let pose = camera.camera_to_world();
        let t = pose.translation;
        let [qx, qy, qz, qw] = pose.rotation.to_xyzw();
        self.log(
            entity,
            &rerun::Transform3D::from_translation_rotation(
                [t.x as f32, t.y as f32, t.z as f32],
                rerun::Quaternion::from_xyzw([qx as f32, qy as f32, qz as f32, qw as f32]),
            ),
        )?;
        let f = frustum(camera, target.into());
        self.log(
            entity,
            &rerun::Pinhole::from_focal_length_and_resolution(f.focal, f.resolution)
                .with_principal_point(f.principal)
                .with_image_plane_distance(f.image_plane_distance),
        )?;
        let size = [images.width() as u32, images.height() as u32];
        let rgb = images.rgb_u8(view);
        self.log(
            &format!("{entity}/rgb"),
            &rerun::Image::from_rgb24(rgb, size),
        )?;
        if let Some(h) = heatmap.filter(|h| h.len() == images.width() * images.height()) {
            self.log(
                &format!("{entity}/heatmap"),
                &rerun::Image::from_rgba32(heatmap_rgba(h), size).with_draw_order(10.0),
            )?;
        }
        Ok(())
    }
}

impl StepObserver for RerunRecording {
    fn observe(
        &mut self,
        context: &StepContext<'_>,
        observation: &Observation,
        action: &Action,
        trace: &ActTrace,
    ) -> Result<(), ObserverError> {
        self.stream.set_time_sequence("step", self.steps);
        self.stream
            .set_time_sequence("episode", context.episode as i64);
        self.stream
            .set_time_sequence("episode_step", context.step as i64);
        self.steps += 1;

        let (positions, colours) = thinned_cloud(&observation.cloud, self.point_budget);
        self.log(
            "world/cloud",
            &rerun::Points3D::new(positions)
                .with_colors(
                    colours
                        .into_iter()
                        .map(|[r, g, b]| rerun::Color::from_rgb(r, g, b)),
                )
                .with_radii([0.002f32]),
        )?;

        let centre = trace
            .cube_to_world
            .apply(tvve_geom::CubePoint::new([0.0; 3]))
            .xyz;
        for (k, camera) in trace.stage1_cameras_world().iter().enumerate() {
            self.log_view(
                &format!("world/stage1/view_{k}"),
                camera,
                centre,
                &trace.stage1_images,
                k,
                trace.stage1_heatmaps.get(k),
            )?;
        }
        for (k, camera) in trace
            .stage2_cameras_world(&action.cameras)
            .iter()
            .enumerate()
        {
            self.log_view(
                &format!("world/stage2/view_{k}"),
                camera,
                action.stage1_point,
                &trace.stage2_images,
                k,
                trace.stage2_heatmaps.get(k),
            )?;
        }

        let p1 = action.stage1_point.map(|v| v as f32);
        self.log(
            "world/stage1_point",
            &rerun::Points3D::new([p1])
                .with_colors([rerun::Color::from_rgb(255, 220, 0)])
                .with_radii([0.008f32])
                .with_labels(["stage 1"]),
        )?;
        let p = action.position.map(|v| v as f32);
        let [qx, qy, qz, qw] = action.rotation_xyzw.map(|v| v as f32);
        self.log(
            "world/action",
            &rerun::Transform3D::from_translation_rotation(
                p,
                rerun::Quaternion::from_xyzw([qx, qy, qz, qw]),
            ),
        )?;
        self.log("world/action", &rerun::TransformAxes3D::new(0.08))?;
        let (colour, label) = if action.gripper_open {
            (rerun::Color::from_rgb(40, 200, 80), "open")
        } else {
            (rerun::Color::from_rgb(220, 40, 40), "closed")
        };
        // Under the action's transform: the gripper's own origin.
        self.log(
            "world/action/point",
            &rerun::Points3D::new([[0.0f32; 3]])
                .with_colors([colour])
                .with_radii([0.01f32])
                .with_labels([label]),
        )?;
        let [x, y, z] = action.position;
        self.log(
            "step",
            &rerun::TextLog::new(format!(
                "{} episode {} step {} ({} views): \"{}\" -> position ({x:.3}, {y:.3}, {z:.3}) m, \
                 rotation xyzw ({qx:.3}, {qy:.3}, {qz:.3}, {qw:.3}), gripper {label}, \
                 ignore collisions {}",
                context.task,
                context.episode,
                context.step,
                context.views,
                context.instruction,
                action.ignore_collisions,
            )),
        )?;
        let t = action.timings;
        for (name, ms) in [
            ("stage1_render", t.stage1_render),
            ("mvt1", t.mvt1),
            ("mvep", t.mvep),
            ("stage2_render", t.stage2_render),
            ("mvt2_head", t.mvt2_head),
        ] {
            self.log(&format!("timings/{name}_ms"), &rerun::Scalars::single(ms))?;
        }
        // Each step reaches the file before the next begins, so a server or an evaluation that
        // is stopped (Ctrl-C) leaves a readable recording of every step it answered.
        self.stream.flush_blocking().map_err(|e| self.error(e))
    }

    fn finish(&mut self) -> Result<(), ObserverError> {
        self.stream.flush_blocking().map_err(|e| self.error(e))
    }
}
