//! A simulator frame as the model reads it: every rendered camera back-projected into one world
//! cloud (the fusion `tvve-data` applies to recorded episodes), cropped to the scene bounds, and
//! the gripper state for the proprioception.

use tvve_geom::{PointCloud, SceneBounds, World};
use tvve_run::GripperState;
use tvve_sim::SimFrame;

use crate::EvalError;

/// The fused, cropped world cloud of all cameras of `frame`.
pub fn fuse_cameras(
    frame: &SimFrame,
    bounds: &SceneBounds,
) -> Result<PointCloud<World>, EvalError> {
    let mut cloud = PointCloud::default();
    for (name, image) in &frame.images {
        let calibration = frame.observation.cameras.get(*name).ok_or_else(|| {
            EvalError::option(
                "cameras",
                format!("frame has an image of {name} but no calibration"),
            )
        })?;
        let camera = calibration
            .camera(image.width, image.height)
            .map_err(tvve_sim::SimError::from)?;
        let points = camera
            .depth_to_points(&image.depth, &image.rgb)
            .map_err(tvve_sim::SimError::from)?;
        cloud.extend(&points);
    }
    cloud.drop_non_finite();
    // An empty crop stays empty: the model then reports the empty cloud.
    let _ = cloud.crop(bounds);
    Ok(cloud)
}

/// The gripper state of `frame`.
pub fn gripper_state(frame: &SimFrame) -> GripperState {
    let o = &frame.observation;
    GripperState {
        open: o.gripper_open > 0.5,
        fingers: o.gripper_joint_positions.unwrap_or([0.0; 2]),
    }
}
