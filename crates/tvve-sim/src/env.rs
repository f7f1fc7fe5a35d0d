//! The environment: a task in a world, stepped by keyframe actions exactly as RLBench's
//! `MoveArmThenGripper(EndEffectorPoseViaPlanning, Discrete)`: plan and move the arm (one control
//! step per path configuration), then open or close the gripper (attach-on-close grasp of a
//! graspable object between the fingers; release and settle on open). Observations carry
//! RLBench's fields; with recording on, every control step is kept, so a demo is the dense
//! trajectory RLBench writes.

use std::collections::BTreeMap;

use tvve_data::Observation;
use tvve_geom::{SceneBounds, SeededRng};

use crate::SimError;
use crate::action::Action;
use crate::cameras::camera_calibrations;
use crate::object::{ObjectRole, ObjectShape};
use crate::perturb::{self, Perturbation, SceneLook, offset_calibration};
use crate::planner::plan_motion;
use crate::raster::{Lighting, Rasteriser, RgbdImage};
use crate::scene_draw::SceneMeshes;
use crate::task::Task;
use crate::world::{FINGER_OPEN, PHYSICS_DT, SUBSTEPS, World};

/// Control steps the gripper takes to open or close.
const GRIPPER_STEPS: usize = 4;
/// RLBench's episode length: at most this many policy steps (keyframe actions).
pub const MAX_POLICY_STEPS: usize = 25;
/// Half thickness of a drawer handle (the fingers stop on it).
pub const HANDLE_HALF: f64 = 0.01;
/// Control steps objects get to settle after a release.
const SETTLE_STEPS: usize = 30;

/// Environment settings.
#[derive(Debug, Clone, PartialEq)]
pub struct EnvOptions {
    /// Camera image size (RLBench: 128).
    pub image_size: usize,
    /// Render camera images into observations.
    pub render: bool,
    /// Workspace bounds for actions.
    pub bounds: SceneBounds,
    /// Light direction, colour and ambient term.
    pub lighting: Lighting,
    /// Colosseum-style perturbation factors, drawn from the episode seed.
    pub perturbations: Vec<Perturbation>,
    /// Let the arm push objects (see [`World::enable_arm_contacts`]); on by default, as
    /// RLBench's arm is a physical body. Off leaves the arm a ghost that only the planner's
    /// collision checks keep out of things.
    pub arm_contacts: bool,
}

impl Default for EnvOptions {
    fn default() -> Self {
        EnvOptions {
            image_size: 128,
            render: true,
            bounds: SceneBounds::RLBENCH,
            lighting: Lighting::default(),
            perturbations: Vec::new(),
            arm_contacts: true,
        }
    }
}

impl EnvOptions {
    /// The defaults without rendering: planning, physics and success checks only (fast; what
    /// expert checks and tests use).
    pub fn blind() -> Self {
        EnvOptions {
            render: false,
            ..EnvOptions::default()
        }
    }
}

/// One recorded frame.
#[derive(Debug, Clone)]
pub struct SimFrame {
    /// Low-dimensional state with camera calibrations.
    pub observation: Observation,
    /// Per camera: RGB, depth (m) and mask, if rendering.
    pub images: Vec<(&'static str, RgbdImage)>,
}

/// A task being played.
pub struct Env {
    /// The world.
    pub world: World,
    task: Box<dyn Task>,
    variation: usize,
    options: EnvOptions,
    meshes: SceneMeshes,
    raster: Rasteriser,
    recording: bool,
    frames: Vec<SimFrame>,
    ignore_collisions: bool,
    policy_steps: usize,
    look: SceneLook,
}

impl Env {
    /// Sets up `task` for `seed` and `variation`.
    pub fn new(
        task: Box<dyn Task>,
        seed: u64,
        variation: usize,
        mut options: EnvOptions,
    ) -> Result<Env, SimError> {
        let mut world = World::new();
        world.variation = variation;
        task.init(&mut world, &mut SeededRng::new(seed), variation)?;
        let look = perturb::apply(&options.perturbations, seed, &mut world);
        if options.arm_contacts {
            world.enable_arm_contacts();
        }
        if options.perturbations.contains(&Perturbation::LightColor) {
            options.lighting.colour = look.light;
        }
        let meshes = SceneMeshes::new(&world, &look);
        Ok(Env {
            world,
            task,
            variation,
            options,
            meshes,
            raster: Rasteriser::new(),
            recording: false,
            frames: Vec::new(),
            ignore_collisions: false,
            policy_steps: 0,
            look,
        })
    }

    /// The task.
    pub fn task(&self) -> &dyn Task {
        self.task.as_ref()
    }

    /// The variation.
    pub fn variation(&self) -> usize {
        self.variation
    }

    /// Keep every control step's frame (for demos); off by default.
    pub fn set_recording(&mut self, on: bool) {
        self.recording = on;
    }

    /// The frames recorded so far (taken out).
    pub fn take_frames(&mut self) -> Vec<SimFrame> {
        std::mem::take(&mut self.frames)
    }

    /// Policy steps taken so far.
    pub fn policy_steps(&self) -> usize {
        self.policy_steps
    }

    /// Whether the task is solved.
    pub fn success(&self) -> bool {
        self.task.success(&self.world)
    }

    /// The current frame (rendered if the options say so).
    pub fn observe(&mut self) -> Result<SimFrame, SimError> {
        let tcp = self.world.tcp();
        let size = self.options.image_size;
        let calibrations: Vec<_> = camera_calibrations(&tcp, size)?
            .into_iter()
            .map(|(name, c)| (name, offset_calibration(&self.look, name, &c)))
            .collect();
        let mut images = Vec::new();
        if self.options.render {
            let items = self.meshes.items(&self.world, true);
            for (name, calib) in &calibrations {
                let camera = calib.camera(size, size)?;
                let mut img = RgbdImage {
                    width: size,
                    height: size,
                    rgb: Vec::new(),
                    depth: Vec::new(),
                    mask: Vec::new(),
                };
                self.raster.render(
                    &camera,
                    calib.near as f32,
                    calib.far as f32,
                    &items,
                    &self.options.lighting,
                    &mut img,
                );
                images.push((*name, img));
            }
        }
        let arm = &self.world.arm;
        let p = tcp.translation;
        let q = tcp.rotation.to_xyzw();
        let m = tcp.to_matrix4();
        let observation = Observation {
            joint_velocities: arm.dq.to_vec(),
            joint_positions: arm.q.to_vec(),
            joint_forces: Some(vec![0.0; 7]),
            gripper_open: if arm.finger / FINGER_OPEN > 0.9 {
                1.0
            } else {
                0.0
            },
            gripper_pose: [p.x, p.y, p.z, q[0], q[1], q[2], q[3]],
            gripper_matrix: Some(std::array::from_fn(|i| m[(i / 4, i % 4)])),
            gripper_joint_positions: Some([arm.finger, arm.finger]),
            gripper_touch_forces: None,
            task_low_dim_state: None,
            ignore_collisions: Some(self.ignore_collisions),
            cameras: calibrations
                .into_iter()
                .map(|(n, c)| (n.to_string(), c))
                .collect::<BTreeMap<_, _>>(),
            misc_extra: Vec::new(),
        };
        Ok(SimFrame {
            observation,
            images,
        })
    }

    /// Executes one keyframe action; returns whether the task is solved afterwards. An invalid
    /// action is an error (the episode ends as a failure); so is a physics blow-up.
    pub fn step(&mut self, action: &[f64; 9]) -> Result<bool, SimError> {
        if self.policy_steps >= MAX_POLICY_STEPS {
            return Err(SimError::EpisodeOver {
                steps: MAX_POLICY_STEPS,
            });
        }
        self.policy_steps += 1;
        let action = Action::parse(action, &self.options.bounds)?;
        let path = plan_motion(&self.world, &action.pose, action.ignore_collisions)?;
        self.ignore_collisions = action.ignore_collisions;
        if self.recording && self.frames.is_empty() {
            let first = self.observe()?;
            self.frames.push(first);
        }
        let dt = PHYSICS_DT as f64 * SUBSTEPS as f64;
        for q in path {
            let prev = self.world.arm.q;
            self.world.arm.dq = std::array::from_fn(|j| (q[j] - prev[j]) / dt);
            self.world.arm.q = q;
            self.advance()?;
        }
        self.world.arm.dq = [0.0; 7];
        let open_now = self.world.arm.finger / FINGER_OPEN > 0.9;
        if action.gripper_open != open_now {
            self.actuate_gripper(action.gripper_open)?;
        } else {
            self.advance()?;
        }
        Ok(self.success())
    }

    fn advance(&mut self) -> Result<(), SimError> {
        self.world.control_step()?;
        if self.recording {
            let frame = self.observe()?;
            self.frames.push(frame);
        }
        Ok(())
    }

    fn actuate_gripper(&mut self, open: bool) -> Result<(), SimError> {
        if open {
            // A gripped drawer or hinge comes to rest with the stopped hand before the fingers
            // let go (released at once, it would carry on at the hand's last speed).
            if self.world.grip.is_some() {
                self.advance()?;
            }
            self.world.release();
        }
        let (from, to) = (self.world.arm.finger, if open { FINGER_OPEN } else { 0.0 });
        let grasp = if open {
            None
        } else {
            self.graspable_between_fingers()
        };
        let stop = grasp.map_or(to, |(_, width)| width);
        for k in 1..=GRIPPER_STEPS {
            let a = k as f64 / GRIPPER_STEPS as f64;
            self.world.arm.finger = (from + a * (to - from)).max(stop);
            if k == GRIPPER_STEPS
                && let Some((i, _)) = grasp
            {
                self.world.attach(i);
            }
            self.advance()?;
        }
        if open {
            for _ in 0..SETTLE_STEPS {
                // Loose objects falling or rolling; a drawer or hinge (its joint friction stops
                // it) does not hold the arm up.
                let moving = self.world.objects.iter().any(|o| {
                    let b = &self.world.physics.bodies[o.body];
                    o.spec.role == ObjectRole::Graspable
                        && b.is_dynamic()
                        && b.linvel().length() > 1e-3
                });
                if !moving {
                    break;
                }
                self.advance()?;
            }
        }
        Ok(())
    }

    /// A graspable object whose centre lies between the fingers (RLBench's proximity-sensor
    /// grasp) and which fits between them, with the finger opening that touches it: a box's
    /// half extent along the finger axis (tool y) in its current orientation, so that a long
    /// object is grasped across, not along.
    fn graspable_between_fingers(&self) -> Option<(usize, f64)> {
        let tcp = self.world.tcp();
        let tcp_inv = tcp.inverse();
        self.world.objects.iter().enumerate().find_map(|(i, o)| {
            let pose = self.world.object_pose(i);
            let (point, half) = match (o.spec.role, o.spec.shape) {
                (ObjectRole::Sliding { handle, .. }, _) => {
                    (pose.transform_point(handle.into()), HANDLE_HALF)
                }
                (ObjectRole::Revolute { grip, .. }, _) => {
                    (pose.transform_point(grip.into()), HANDLE_HALF)
                }
                (ObjectRole::Graspable, ObjectShape::Cuboid { half }) => {
                    let r = (tcp.rotation.inverse() * pose.rotation).to_matrix();
                    let across: f64 = (0..3).map(|j| r[(1, j)].abs() * half[j]).sum();
                    (pose.translation, across)
                }
                (ObjectRole::Graspable, ObjectShape::Sphere { radius }) => {
                    (pose.translation, radius)
                }
                _ => return None,
            };
            let c = tcp_inv.transform_point(point);
            // Between the jaws: across them along tool y (the finger axis), within their width
            // along x and their length along z.
            let inside = c.y.abs() < FINGER_OPEN && c.x.abs() < 0.02 && c.z.abs() < 0.03;
            (inside && half < FINGER_OPEN).then_some((i, half))
        })
    }
}
