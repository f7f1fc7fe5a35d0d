//! The simulated robot: the Franka Emika Panda's kinematics ([`PandaKinematics`], after Franka
//! Emika's published modified-DH parameters and joint limits) and its inverse kinematics
//! ([`solve_ik`], damped least squares with restarts).

mod ik;
mod panda;

pub use ik::{IkError, IkOptions, solve_ik};
pub use panda::{
    DH_A, DH_ALPHA, DH_D, FLANGE_OFFSET, HAND_ROTATION, HOME, JOINT_LIMITS, JOINTS, JointVector,
    PandaKinematics, TCP_OFFSET,
};
