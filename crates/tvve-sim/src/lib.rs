//! The built-in RLBench-like simulator of tvve: `quickstart` and every evaluation run on it,
//! without CoppeliaSim.
//!
//! - [`World`]: rapier3d physics (fixed step, enhanced determinism) with RLBench's table, the
//!   task objects (drawers and hinges on real joints), and a position-controlled 7-DoF Panda
//!   ([`robot`]) whose links and fingers push what they touch, with a parallel gripper opening
//!   along the tool frame's y axis (as the Franka hand and RLBench's `Panda_tip`).
//! - [`Env`]: RLBench's action semantics (`[x y z qx qy qz qw gripper_open ignore_collisions]`,
//!   planned motion with collision checks, attach-on-close grasp), observations with RLBench's
//!   fields, five cameras rendered by a CPU rasteriser ([`raster`]).
//! - [`task`]: 25 tasks (the paper's 18 RLBench tasks and 7 more) with variations,
//!   instructions and scripted experts; [`record_expert`] turns an expert run into an RLBench-format episode.
//! - [`Perturbation`]: Colosseum-style robustness factors; [`eval_seed`]: evaluation seeds that
//!   no training demo uses.
//!
//! It does not know the policy: `tvve-eval` drives an [`Env`] with a model's actions.
#![warn(missing_docs)]

mod action;
mod arm_shape;
mod articulation;
mod cameras;
mod compound;
mod convert;
mod demo;
mod env;
mod error;
mod kinematic;
mod object;
mod perturb;
mod planner;
pub mod raster;
pub mod robot;
mod scene_draw;
mod seeds;
pub mod task;
mod world;

pub use action::Action;
pub use arm_shape::{ArmPart, LINK_RADIUS, arm_parts};
pub use cameras::{SIM_CAMERAS, camera_calibrations};
pub use demo::{ExpertRun, record_expert};
pub use env::{Env, EnvOptions, MAX_POLICY_STEPS, SimFrame};
pub use error::{InvalidAction, SimError};
pub use object::{ObjectRole, ObjectShape, ObjectSpec};
pub use perturb::{DISTRACTOR_AREA, Perturbation, SceneLook};
pub use planner::{in_collision, plan_motion};
pub use seeds::{EVAL_SEED_BASE, eval_seed, is_training_seed};
pub use world::{TABLE_TOP_Z, World, WorldObject};
