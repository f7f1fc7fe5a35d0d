//! The physical world: RLBench's table, floor and walls, the task objects as rapier bodies, and
//! the arm's state. The arm itself is kinematic (its joints follow planned paths exactly, as a
//! position-controlled Panda does); with arm contacts on, kinematic bodies follow its links and
//! fingers. A grasped object is switched to a kinematic body carried by the tool, like RLBench's
//! attach-on-close grasp; a grasped drawer or hinge is held by a joint and moves on its own rail
//! or hinge ([`crate::articulation`]).

use rapier3d::prelude::{
    ColliderBuilder, ColliderHandle, PhysicsWorld, RigidBodyBuilder, RigidBodyHandle,
    RigidBodyType, Vector,
};
use tvve_geom::Pose;

use crate::SimError;
use crate::arm_shape::{ArmPart, arm_parts};
use crate::articulation::{self, Grip};
use crate::convert::{from_rapier, to_rapier};
use crate::object::{ObjectRole, ObjectShape, ObjectSpec};
use crate::robot::{HOME, JointVector, PandaKinematics};

/// RLBench's table-top height.
pub const TABLE_TOP_Z: f64 = 0.752;
/// Physics time step (seconds); a control step runs [`SUBSTEPS`] of them.
pub const PHYSICS_DT: f32 = 0.01;
/// Physics steps per control step (RLBench records at 20 Hz: 0.05 s).
pub const SUBSTEPS: usize = 5;
/// How far rapier's predictive contacts reach (metres; rapier's default is 2 cm).
const CONTACT_PREDICTION: f32 = 0.005;
/// Fingers are 0 (closed) to 0.04 m (open) each.
pub const FINGER_OPEN: f64 = 0.04;

/// The table: top at [`TABLE_TOP_Z`], 1.5 x 1.4 m, centred in front of the arm.
pub const TABLE_CENTRE: [f64; 2] = [0.2, 0.0];
/// Half sides of the table top slab.
pub const TABLE_HALF: [f64; 3] = [0.75, 0.7, 0.025];

/// One object in the world.
#[derive(Debug)]
pub struct WorldObject {
    /// How it was made.
    pub spec: ObjectSpec,
    /// Its rapier body.
    pub body: RigidBodyHandle,
    /// Its collider (none for markers).
    pub collider: Option<ColliderHandle>,
    /// Id written into camera masks.
    pub mask_id: u32,
    /// The pose it was created at (sliding parts move relative to it).
    pub origin: Pose,
    /// For a part of a compound object ([`World::add_part`]): the owning object and the part's
    /// pose in the owner's frame. Parts share the owner's rigid body.
    pub part_of: Option<(usize, Pose)>,
}

/// The arm's state.
#[derive(Debug, Clone, PartialEq)]
pub struct ArmState {
    /// Joint positions.
    pub q: JointVector,
    /// Joint velocities of the last control step.
    pub dq: JointVector,
    /// Each finger's opening (0..=0.04 m).
    pub finger: f64,
    /// The object index held, and its pose relative to the tool.
    pub held: Option<(usize, Pose)>,
}

/// The world.
pub struct World {
    /// Rapier's bodies, colliders and pipeline.
    pub physics: PhysicsWorld,
    /// Task objects, in creation order.
    pub objects: Vec<WorldObject>,
    /// Kinematics of the arm, mounted behind the workspace.
    pub kinematics: PandaKinematics,
    /// Arm state.
    pub arm: ArmState,
    /// Collider of the table top (the arm's base link rests on it).
    pub table: ColliderHandle,
    /// The object the instruction names (set by the task at init).
    pub target: Option<usize>,
    /// Buttons in the order they were first pressed.
    pub pressed: Vec<usize>,
    /// The episode's variation (set before the task's `init`).
    pub variation: usize,
    /// Kinematic rapier bodies that follow the arm's parts, when the arm may push objects
    /// ([`World::enable_arm_contacts`]); empty otherwise.
    pub arm_bodies: Vec<(RigidBodyHandle, ColliderHandle)>,
    /// Move the kinematic bodies (held object, arm parts) evenly across a control step's
    /// substeps rather than all in the first, so that they push at the tool's speed (a held
    /// stick pushes a cube instead of kicking it); on by default.
    pub smooth_kinematics: bool,
    /// The fixed body at the world origin that rails and hinges are mounted on.
    pub anchor: RigidBodyHandle,
    /// The grip on a grasped drawer or hinge handle, while one is held.
    pub grip: Option<Grip>,
}

/// Where RLBench's Panda stands: on the table, behind the workspace, facing +x.
pub fn arm_base() -> Pose {
    Pose::from_position_xyzw([-0.3, 0.0, TABLE_TOP_Z], [0.0, 0.0, 0.0, 1.0]).expect("constant pose")
}

impl World {
    /// An empty scene (table, floor) with the arm at home and the gripper open.
    pub fn new() -> World {
        let mut physics = PhysicsWorld::new();
        physics.gravity = Vector::new(0.0, 0.0, -9.81);
        physics.integration_parameters.dt = PHYSICS_DT;
        // Contact settings for an arm that touches what it handles (each fixed a failure of the
        // experts with arm contacts on): predictive contacts reach only CONTACT_PREDICTION (with
        // rapier's default 2 cm, open fingers coming down 1.5 cm beside a mug shove it before
        // they touch), and contact pairs are recomputed every step (rapier reuses a pair's
        // contacts until the two bodies are 5 cm apart, so fingers that opened 1.5 cm still
        // "touch" the mug they let go of and drag it up with them).
        physics
            .integration_parameters
            .normalized_prediction_distance = CONTACT_PREDICTION;
        physics.integration_parameters.contact_recycling = false;
        let table = physics.colliders.insert(
            ColliderBuilder::cuboid(
                TABLE_HALF[0] as f32,
                TABLE_HALF[1] as f32,
                TABLE_HALF[2] as f32,
            )
            .translation(Vector::new(
                TABLE_CENTRE[0] as f32,
                TABLE_CENTRE[1] as f32,
                (TABLE_TOP_Z - TABLE_HALF[2]) as f32,
            ))
            .friction(0.8)
            .collision_groups(articulation::furniture_groups()),
        );
        physics.colliders.insert(
            ColliderBuilder::cuboid(5.0, 5.0, 0.05)
                .translation(Vector::new(0.0, 0.0, -0.05))
                .collision_groups(articulation::furniture_groups()),
        );
        let anchor = physics.bodies.insert(RigidBodyBuilder::fixed());
        World {
            physics,
            objects: Vec::new(),
            kinematics: PandaKinematics::new(arm_base()),
            arm: ArmState {
                q: HOME,
                dq: [0.0; 7],
                finger: FINGER_OPEN,
                held: None,
            },
            table,
            target: None,
            pressed: Vec::new(),
            variation: 0,
            arm_bodies: Vec::new(),
            smooth_kinematics: true,
            anchor,
            grip: None,
        }
    }

    /// Adds an object; returns its index.
    pub fn add(&mut self, spec: ObjectSpec) -> usize {
        let pose = to_rapier(&spec.pose);
        let builder = match spec.role {
            ObjectRole::Graspable => RigidBodyBuilder::dynamic()
                .pose(pose)
                .ccd_enabled(true)
                .can_sleep(false),
            ObjectRole::Fixed | ObjectRole::Marker | ObjectRole::Button => {
                RigidBodyBuilder::fixed().pose(pose)
            }
            ObjectRole::Sliding { .. } | ObjectRole::Revolute { .. } => {
                articulation::part_body(&spec.pose)
            }
        };
        let body = self.physics.bodies.insert(builder);
        let collider = !matches!(spec.role, ObjectRole::Marker | ObjectRole::Button);
        let collider = collider.then(|| {
            let c = match spec.shape {
                ObjectShape::Cuboid { half } => {
                    ColliderBuilder::cuboid(half[0] as f32, half[1] as f32, half[2] as f32)
                }
                ObjectShape::Sphere { radius } => ColliderBuilder::ball(radius as f32),
            };
            let c = match spec.role {
                ObjectRole::Fixed => c.collision_groups(articulation::furniture_groups()),
                ObjectRole::Sliding { .. } | ObjectRole::Revolute { .. } => {
                    c.collision_groups(articulation::part_groups())
                }
                _ => c,
            };
            self.physics.colliders.insert_with_parent(
                c.density(500.0).friction(0.9),
                body,
                &mut self.physics.bodies,
            )
        });
        let mask_id = 10 + self.objects.len() as u32;
        let jointed = matches!(
            spec.role,
            ObjectRole::Sliding { .. } | ObjectRole::Revolute { .. }
        );
        self.objects.push(WorldObject {
            origin: spec.pose,
            spec,
            body,
            collider,
            mask_id,
            part_of: None,
        });
        let index = self.objects.len() - 1;
        if jointed {
            articulation::mount(self, index);
        }
        index
    }

    /// The index of the object called `name`.
    pub fn find(&self, name: &str) -> Option<usize> {
        self.objects.iter().position(|o| o.spec.name == name)
    }

    /// The current world pose of object `i`.
    pub fn object_pose(&self, i: usize) -> Pose {
        let body = from_rapier(self.physics.bodies[self.objects[i].body].position());
        match self.objects[i].part_of {
            Some((_, rel)) => body.compose(&rel),
            None => body,
        }
    }

    /// The tool pose.
    pub fn tcp(&self) -> Pose {
        self.kinematics.tcp(&self.arm.q)
    }

    /// Moves the held object with the tool, then advances physics by one control step, checking
    /// that nothing blew up.
    pub fn control_step(&mut self) -> Result<(), SimError> {
        let mut targets = Vec::new();
        if !self.arm_bodies.is_empty() {
            let parts = arm_parts(&self.kinematics, &self.arm.q, self.arm.finger);
            for ((body, _), part) in self.arm_bodies.iter().zip(&parts) {
                targets.push((*body, part.pose()));
            }
        }
        if let Some(grip) = self.grip {
            // A held drawer or hinge: the grip follows the tool, the joints do the rest.
            targets.push((grip.body, self.tcp()));
        } else if let Some((i, rel)) = self.arm.held {
            targets.push((self.objects[i].body, self.tcp().compose(&rel)));
        }
        crate::kinematic::step_to(
            &mut self.physics,
            &targets,
            SUBSTEPS,
            self.smooth_kinematics,
        );
        self.log_presses();
        self.check_sane()
    }

    /// Steps until loose (graspable) objects rest (or `max_steps` control steps pass).
    pub fn settle(&mut self, max_steps: usize) -> Result<(), SimError> {
        for _ in 0..max_steps {
            self.control_step()?;
            let moving = self.objects.iter().any(|o| {
                let b = &self.physics.bodies[o.body];
                o.spec.role == ObjectRole::Graspable
                    && b.is_dynamic()
                    && (b.linvel().length() > 1e-3 || b.angvel().length() > 1e-2)
            });
            if !moving {
                break;
            }
        }
        Ok(())
    }

    /// Gives the arm physical presence: each of its parts becomes a kinematic rapier body that
    /// follows the joints, so the arm pushes the objects it moves through (RLBench's arm is a
    /// dynamic body). [`crate::EnvOptions`] turns it on by default.
    pub fn enable_arm_contacts(&mut self) {
        if !self.arm_bodies.is_empty() {
            return;
        }
        for part in arm_parts(&self.kinematics, &self.arm.q, self.arm.finger) {
            let body = self
                .physics
                .bodies
                .insert(RigidBodyBuilder::kinematic_position_based().pose(to_rapier(&part.pose())));
            let shape = match part {
                ArmPart::Capsule {
                    half_height,
                    radius,
                    ..
                } => ColliderBuilder::capsule_z(half_height as f32, radius as f32),
                ArmPart::Cuboid { half, .. } => {
                    ColliderBuilder::cuboid(half[0] as f32, half[1] as f32, half[2] as f32)
                }
            };
            let collider = self.physics.colliders.insert_with_parent(
                shape.friction(0.6),
                body,
                &mut self.physics.bodies,
            );
            self.arm_bodies.push((body, collider));
        }
    }

    /// Records buttons the tool centre presses (first press only).
    fn log_presses(&mut self) {
        let tcp = self.tcp().translation;
        for (i, o) in self.objects.iter().enumerate() {
            if o.spec.role != ObjectRole::Button || self.pressed.contains(&i) {
                continue;
            }
            let ObjectShape::Cuboid { half } = o.spec.shape else {
                continue;
            };
            let c = self.physics.bodies[o.body].translation();
            let (dx, dy) = ((tcp.x - c.x as f64).abs(), (tcp.y - c.y as f64).abs());
            let above_top = tcp.z - (c.z as f64 + half[2]);
            if dx < half[0] && dy < half[1] && above_top < 0.01 && above_top > -half[2] - 0.01 {
                self.pressed.push(i);
            }
        }
    }

    /// Opens sliding object `i` by `d` metres along its rail (clamped to its travel), e.g. to
    /// start a task with an open drawer.
    pub fn set_opening(&mut self, i: usize, d: f64) {
        if let ObjectRole::Sliding { axis, travel, .. } = self.objects[i].spec.role {
            let origin = self.objects[i].origin;
            let p = Pose {
                rotation: origin.rotation,
                translation: origin.translation
                    + nalgebra::Vector3::from(axis) * d.clamp(0.0, travel),
            };
            self.physics.bodies[self.objects[i].body].set_position(to_rapier(&p), true);
        }
    }

    /// How far sliding object `i` is open, metres along its axis (0 for other objects).
    pub fn opening(&self, i: usize) -> f64 {
        match self.objects[i].spec.role {
            ObjectRole::Sliding { axis, .. } => (self.object_pose(i).translation
                - self.objects[i].origin.translation)
                .dot(&nalgebra::Vector3::from(axis)),
            _ => 0.0,
        }
    }

    /// How far revolute object `i` has turned, radians about its axis (0 for other objects).
    pub fn angle(&self, i: usize) -> f64 {
        match self.objects[i].spec.role {
            ObjectRole::Revolute { axis, pivot, .. } => signed_angle(
                axis,
                pivot,
                &self.objects[i].origin.translation,
                &self.object_pose(i).translation,
            ),
            _ => 0.0,
        }
    }

    /// Attaches object `i` (the owner, for a part) to the tool at its current relative pose; a
    /// drawer or hinge is gripped at its handle instead ([`articulation::grip`]).
    pub fn attach(&mut self, i: usize) {
        let i = self.objects[i].part_of.map_or(i, |(owner, _)| owner);
        let pose = self.object_pose(i);
        let rel = self.tcp().inverse().compose(&pose);
        let handle = match self.objects[i].spec.role {
            ObjectRole::Sliding { handle, .. } => Some(handle),
            ObjectRole::Revolute { grip, .. } => Some(grip),
            _ => None,
        };
        if let Some(handle) = handle {
            self.grip = Some(articulation::grip(
                self,
                i,
                pose.transform_point(handle.into()),
            ));
        } else {
            let body = &mut self.physics.bodies[self.objects[i].body];
            if body.is_dynamic() {
                body.set_body_type(RigidBodyType::KinematicPositionBased, true);
            }
        }
        self.arm.held = Some((i, rel));
    }

    /// Releases the held object (it falls and settles under physics).
    pub fn release(&mut self) {
        if let (Some(grip), Some((part, _))) = (self.grip.take(), self.arm.held) {
            articulation::let_go(self, grip, part);
        }
        if let Some((i, _)) = self.arm.held.take() {
            if !matches!(self.objects[i].spec.role, ObjectRole::Graspable) {
                return;
            }
            let body = &mut self.physics.bodies[self.objects[i].body];
            body.set_body_type(RigidBodyType::Dynamic, true);
            body.set_linvel(Vector::ZERO, true);
            body.set_angvel(Vector::ZERO, true);
        }
    }

    /// A physics blow-up (non-finite state, or an object far outside the room) is an error.
    fn check_sane(&self) -> Result<(), SimError> {
        for o in &self.objects {
            let t = self.physics.bodies[o.body].translation();
            let ok = t.is_finite() && t.x.abs() < 3.0 && t.y.abs() < 3.0 && t.z > -0.5 && t.z < 3.0;
            if !ok {
                return Err(SimError::PhysicsBlowUp {
                    object: o.spec.name.clone(),
                    position: [t.x as f64, t.y as f64, t.z as f64],
                });
            }
        }
        Ok(())
    }
}

impl Default for World {
    fn default() -> Self {
        World::new()
    }
}

/// The angle (radians, counter-clockwise about `axis`) from `from` to `to` around the axis
/// through `pivot`, in (-pi, pi].
fn signed_angle(
    axis: [f64; 3],
    pivot: [f64; 3],
    from: &nalgebra::Vector3<f64>,
    to: &nalgebra::Vector3<f64>,
) -> f64 {
    let (n, p) = (
        nalgebra::Vector3::from(axis),
        nalgebra::Vector3::from(pivot),
    );
    let flat = |v: &nalgebra::Vector3<f64>| {
        let d = v - p;
        d - n * n.dot(&d)
    };
    let (a, b) = (flat(from), flat(to));
    n.dot(&a.cross(&b)).atan2(a.dot(&b))
}
