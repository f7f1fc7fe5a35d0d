//! The `GET /info` document: what a client needs to build a request for this server (the run's
//! tasks, the model's sizes, which cameras are fused, the scene bounds, the encodings and the
//! limits), and the protocol's conventions in words.

use serde_json::{Value, json};

use crate::options::ServeOptions;
use crate::protocol::{BINARY_CONTENT_TYPE, JSON_CONTENT_TYPE};
use crate::queue::PolicyInfo;

/// RLBench's cameras, what a policy trained on RLBench-format data has seen.
pub const TYPICAL_CAMERAS: [&str; 5] = [
    "front",
    "left_shoulder",
    "right_shoulder",
    "overhead",
    "wrist",
];

/// RLBench's image size (width, height).
pub const TYPICAL_IMAGE_SIZE: [usize; 2] = [128, 128];

/// The `/info` document.
pub fn info_document(policy: &PolicyInfo, options: &ServeOptions) -> Value {
    let c = &policy.config;
    let (lo, hi) = (options.bounds.min(), options.bounds.max());
    json!({
        "run": policy.run.display().to_string(),
        "checkpoint": policy.checkpoint.display().to_string(),
        "model": {
            "name": c.name,
            "image_size": c.image_size,
            "patch_size": c.patch_size,
            "width": c.width,
            "depth": c.depth,
            "heads": c.heads,
            "num_tasks": c.num_tasks,
            "virtual_views": c.mvep.views,
            "experts": c.moe.experts,
            "vocabulary": policy.vocabulary,
            "max_tokens": c.text.max_tokens,
        },
        "tasks": policy.tasks,
        "cameras": {
            "fused": options.cameras,
            "typical": TYPICAL_CAMERAS,
            "typical_image_size": TYPICAL_IMAGE_SIZE,
            "note": "any number of cameras of any size; `fused` null = all of the request's",
        },
        "scene_bounds": [lo[0], lo[1], lo[2], hi[0], hi[1], hi[2]],
        "encodings": [JSON_CONTENT_TYPE, BINARY_CONTENT_TYPE],
        "max_body_bytes": options.max_body_bytes,
        "queue": options.queue,
        "timeout_s": options.timeout.as_secs_f64(),
        "conventions": {
            "frame": "world frame, metres (RLBench: z up, table top at z = 0.752)",
            "extrinsics": "camera-to-world 4x4, OpenCV camera axes (x right, y down, z forward)",
            "intrinsics": "OpenCV K = [[fx, 0, cx], [0, fy, cy], [0, 0, 1]], pixels, pixel centres at integers",
            "rgb": "u8, row-major HWC, row 0 = top",
            "depth": "f32 metres along the optical axis; NaN (JSON: null) = invalid pixel",
            "quaternion": "xyzw",
            "action": "[x y z qx qy qz qw gripper_open ignore_collisions]",
        },
    })
}
