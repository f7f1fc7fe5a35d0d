//! Unit tests of [`super::prepare`]: a valid single-camera request, then one broken field at a
//! time, each answered with the field's path.

use super::*;
use crate::protocol::CameraFrame;
use axum::http::StatusCode;
use tvve_model::pipeline::ViewSource;

const W: usize = 8;
const H: usize = 6;

/// A camera 1 m above the table looking straight down (OpenCV axes: z down the world's -z).
fn camera(name: &str) -> CameraFrame {
    CameraFrame {
        name: name.into(),
        width: W,
        height: H,
        rgb: vec![128; W * H * 3],
        depth: vec![0.5; W * H],
        intrinsics: [[10.0, 0.0, 3.5], [0.0, 10.0, 2.5], [0.0, 0.0, 1.0]],
        extrinsics: [
            [1.0, 0.0, 0.0, 0.2],
            [0.0, -1.0, 0.0, 0.0],
            [0.0, 0.0, -1.0, 1.3],
            [0.0, 0.0, 0.0, 1.0],
        ],
    }
}

fn request() -> ActRequest {
    ActRequest {
        cameras: vec![camera("front"), camera("wrist")],
        gripper: GripperInput {
            pose: Some([0.2, 0.0, 1.0, 0.0, 1.0, 0.0, 0.0]),
            open: true,
            fingers: None,
        },
        instruction: "open the drawer".into(),
        task: None,
        views: ViewSource::Learned,
        seed: 0,
        step: 0,
    }
}

fn rules() -> RequestRules {
    RequestRules {
        tasks: vec!["open_drawer".into(), "pick_and_lift".into()],
        bounds: SceneBounds::RLBENCH,
        cameras: None,
    }
}

fn field_of(r: ActRequest) -> (StatusCode, String, String) {
    let e = prepare(r, &rules()).unwrap_err();
    (e.status, e.field.unwrap_or_default(), e.message)
}

#[test]
fn a_valid_request_is_fused_and_cropped() {
    let mut r = request();
    r.cameras[0].depth[3] = f32::NAN;
    let p = prepare(r, &rules()).unwrap();
    assert_eq!(p.cloud.len(), 2 * W * H - 1);
    assert!(p.cloud.xyz().iter().all(|q| (q[2] - 0.8).abs() < 1e-5));
    assert_eq!(p.task.name, "open_drawer");
    assert!(p.task.inferred);
    assert_eq!(p.gripper.fingers, [FINGER_OPEN; 2]);
    assert_eq!(p.cameras_used, ["front", "wrist"]);
}

#[test]
fn only_the_configured_cameras_are_fused() {
    let mut rules = rules();
    rules.cameras = Some(vec!["wrist".into()]);
    let mut r = request();
    r.cameras[0].depth.clear(); // broken, but ignored
    let p = prepare(r, &rules).unwrap();
    assert_eq!(p.cameras_used, ["wrist"]);
    rules.cameras = Some(vec!["overhead".into()]);
    let e = prepare(request(), &rules).unwrap_err();
    assert_eq!(e.field.as_deref(), Some("cameras"));
    assert!(
        e.message.contains("front, wrist") && e.message.contains("overhead"),
        "{e}"
    );
}

#[test]
fn every_broken_field_is_named() {
    let mut r = request();
    r.cameras[1].depth.pop();
    let (s, f, m) = field_of(r);
    assert_eq!(
        (s, f.as_str()),
        (StatusCode::UNPROCESSABLE_ENTITY, "cameras[1].depth")
    );
    assert!(m.contains("48") && m.contains("47"), "{m}");

    let mut r = request();
    r.cameras[0].rgb.push(0);
    assert_eq!(field_of(r).1, "cameras[0].rgb");

    let mut r = request();
    r.cameras[0].depth[9] = f32::INFINITY;
    let (_, f, m) = field_of(r);
    assert_eq!(f, "cameras[0].depth");
    assert!(m.contains("row 1, column 1") && m.contains("inf"), "{m}");

    let mut r = request();
    r.cameras[0].depth[0] = 0.0;
    assert!(field_of(r).2.contains("never 0"));

    let mut r = request();
    r.cameras[1].extrinsics[0][3] = f64::NAN;
    let (_, f, m) = field_of(r);
    assert_eq!(f, "cameras[1].extrinsics");
    assert!(m.contains("E[0][3]") && m.contains("NaN"), "{m}");

    let mut r = request();
    r.cameras[1].extrinsics[0][0] = 2.0;
    assert!(field_of(r).2.contains("not a rotation"));

    let mut r = request();
    r.cameras[0].intrinsics[0][0] = -10.0;
    let (_, f, m) = field_of(r);
    assert_eq!(f, "cameras[0].intrinsics");
    assert!(m.contains("PyRep"), "{m}");

    let mut r = request();
    r.cameras[0].width = 0;
    assert_eq!(field_of(r).1, "cameras[0].width");

    let mut r = request();
    r.cameras[1].name = "front".into();
    assert_eq!(field_of(r).1, "cameras[1].name");

    let mut r = request();
    r.gripper.pose = Some([0.0, 0.0, f64::INFINITY, 0.0, 0.0, 0.0, 1.0]);
    assert_eq!(field_of(r).1, "gripper.pose[2]");

    let mut r = request();
    r.task = Some("fly".into());
    assert_eq!(field_of(r).1, "task");

    let mut r = request();
    r.instruction = "  ".into();
    assert_eq!(field_of(r).1, "instruction");

    let mut r = request();
    r.cameras.clear();
    assert_eq!(field_of(r).1, "cameras");
}

#[test]
fn a_cloud_outside_the_bounds_is_a_422_naming_the_bounds() {
    let mut r = request();
    for c in &mut r.cameras {
        c.depth.iter_mut().for_each(|d| *d = 5.0); // 3.7 m below the table
    }
    let (s, f, m) = field_of(r);
    assert_eq!(
        (s, f.as_str()),
        (StatusCode::UNPROCESSABLE_ENTITY, "cameras")
    );
    assert!(m.contains("96 valid points") && m.contains("-0.3"), "{m}");
}
