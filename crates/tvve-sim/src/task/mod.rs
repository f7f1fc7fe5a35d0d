//! Tasks: what to build, what counts as success, and how an expert solves it (RLBench's `Task`
//! with its variations, instruction phrasings and waypoint-based demos).

mod angles;
mod close_drawer;
mod meat_off_grill;
mod open_drawer;
mod pick_and_lift;
mod place_block_aligned;
mod place_wine_at_rack_location;
mod push_buttons;
mod put_block_in_bin;
mod put_groceries_in_cupboard;
mod reach_target;
mod slide_block_to_color_target;
mod stack_blocks;
mod take_plug_out;
mod toilet_seat_down;
mod turn_tap;

// More of the paper's 18 tasks (PAPER18), checked by tests/tasks_paper_a.rs.
mod close_jar;
mod insert_onto_square_peg;
mod place_cups;
mod put_item_in_drawer;
mod reach_and_drag;
// More of the paper's 18 tasks (PAPER18), checked by tests/tasks_paper_b.rs.
mod assembly;
mod light_bulb_in;
mod place_shape_in_shape_sorter;
mod put_money_in_safe;
mod stack_cups;
mod sweep_to_dustpan_of_size;
mod wrist;

pub use close_drawer::CloseDrawer;
pub use meat_off_grill::MeatOffGrill;
pub use open_drawer::OpenDrawer;
pub use pick_and_lift::PickAndLift;
pub use place_block_aligned::PlaceBlockAligned;
pub use place_wine_at_rack_location::PlaceWineAtRackLocation;
pub use push_buttons::PushButtons;
pub use put_block_in_bin::PutBlockInBin;
pub use put_groceries_in_cupboard::PutGroceriesInCupboard;
pub use reach_target::ReachTarget;
pub use slide_block_to_color_target::SlideBlockToColorTarget;
pub use stack_blocks::StackBlocks;
pub use take_plug_out::TakePlugOut;
pub use toilet_seat_down::ToiletSeatDown;
pub use turn_tap::TurnTap;

// More of the paper's 18 tasks (PAPER18), checked by tests/tasks_paper_a.rs.
pub use close_jar::CloseJar;
pub use insert_onto_square_peg::InsertOntoSquarePeg;
pub use place_cups::PlaceCups;
pub use put_item_in_drawer::PutItemInDrawer;
pub use reach_and_drag::ReachAndDrag;
// More of the paper's 18 tasks (PAPER18), checked by tests/tasks_paper_b.rs.
pub use light_bulb_in::LightBulbIn;
pub use place_shape_in_shape_sorter::PlaceShapeInShapeSorter;
pub use put_money_in_safe::PutMoneyInSafe;
pub use stack_cups::StackCups;
pub use sweep_to_dustpan_of_size::SweepToDustpanOfSize;

use tvve_geom::{Pose, Quaternion, SeededRng};

use crate::{SimError, World};

/// One keyframe action of an expert, as the policy would output it.
pub type ExpertAction = [f64; 9];

/// A manipulation task.
pub trait Task: Send + Sync {
    /// Task name (RLBench's, where the task exists there).
    fn name(&self) -> &'static str;
    /// Number of variations.
    fn variations(&self) -> usize;
    /// Instruction phrasings of a variation (at least three).
    fn instructions(&self, variation: usize) -> Vec<String>;
    /// Places the task's objects for `variation`, at random inside the task's spawn area.
    fn init(
        &self,
        world: &mut World,
        rng: &mut SeededRng,
        variation: usize,
    ) -> Result<(), SimError>;
    /// Whether the task is solved in the current world state.
    fn success(&self, world: &World) -> bool;
    /// The expert's keyframe actions for the world right after `init`.
    fn expert(&self, world: &World) -> Vec<ExpertAction>;
}

/// Every task, by name.
pub fn all_tasks() -> Vec<Box<dyn Task>> {
    vec![
        Box::new(ReachTarget),
        Box::new(PickAndLift),
        Box::new(OpenDrawer),
        Box::new(CloseDrawer),
        Box::new(PushButtons),
        Box::new(StackBlocks),
        Box::new(PutBlockInBin),
        Box::new(TurnTap),
        Box::new(ToiletSeatDown),
        Box::new(PutGroceriesInCupboard),
        Box::new(SlideBlockToColorTarget),
        Box::new(PlaceBlockAligned),
        Box::new(MeatOffGrill),
        Box::new(PlaceWineAtRackLocation),
        Box::new(TakePlugOut),
        // More of the paper's 18 tasks (PAPER18), checked by tests/tasks_paper_a.rs.
        Box::new(CloseJar),
        Box::new(ReachAndDrag),
        Box::new(InsertOntoSquarePeg),
        Box::new(PlaceCups),
        Box::new(PutItemInDrawer),
        // More of the paper's 18 tasks (PAPER18), checked by tests/tasks_paper_b.rs.
        Box::new(PutMoneyInSafe),
        Box::new(LightBulbIn),
        Box::new(PlaceShapeInShapeSorter),
        Box::new(StackCups),
        Box::new(SweepToDustpanOfSize),
    ]
}

/// The 18 RLBench tasks of the paper's Table 1 (PerAct's multi-task set), in its order.
pub const PAPER18: [&str; 18] = [
    "close_jar",
    "reach_and_drag",
    "insert_onto_square_peg",
    "meat_off_grill",
    "open_drawer",
    "place_cups",
    "place_wine_at_rack_location",
    "push_buttons",
    "put_groceries_in_cupboard",
    "put_item_in_drawer",
    "put_money_in_safe",
    "light_bulb_in",
    "slide_block_to_color_target",
    "place_shape_in_shape_sorter",
    "stack_blocks",
    "stack_cups",
    "sweep_to_dustpan_of_size",
    "turn_tap",
];

/// Which suite a task belongs to: `paper18` (the paper's tables) or `extra`.
pub fn suite(name: &str) -> &'static str {
    if PAPER18.contains(&name) {
        "paper18"
    } else {
        "extra"
    }
}

/// Task names with the suite names expanded: `paper18` to [`PAPER18`], `all` to every task;
/// other names pass through (unknown ones are reported where they are looked up). Repeats are
/// dropped, first occurrence kept.
pub fn expand_task_names<S: AsRef<str>>(names: &[S]) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    let mut push = |n: &str| {
        if !out.iter().any(|o| o == n) {
            out.push(n.to_string());
        }
    };
    for name in names
        .iter()
        .map(|n| n.as_ref().trim())
        .filter(|n| !n.is_empty())
    {
        match name {
            "paper18" => PAPER18.iter().for_each(|n| push(n)),
            "all" => all_tasks().iter().for_each(|t| push(t.name())),
            other => push(other),
        }
    }
    out
}

/// The task called `name`.
pub fn task_by_name(name: &str) -> Option<Box<dyn Task>> {
    all_tasks().into_iter().find(|t| t.name() == name)
}

/// The tool rotation of the gripper pointing straight down with the fingers opening along the
/// world direction at angle `yaw` about world z, `(cos yaw, sin yaw, 0)`: the experts' grasp
/// orientation. `top_down(FRAC_PI_2)` is RLBench's start orientation (fingers along world y).
pub fn top_down(yaw: f64) -> Quaternion {
    let down = Quaternion::from_xyzw([1.0, 0.0, 0.0, 0.0]).expect("constant");
    tool_from_grasp(Quaternion::from_axis_angle(nalgebra::Vector3::z(), yaw) * down)
}

/// The gripper pointing along +x (at furniture in front of the robot) with the fingers opening
/// vertically, in its two rolls (the finger axis up or down): for drawer handles.
pub(super) fn facing_forward_fingers_vertical(up: bool) -> Quaternion {
    use nalgebra::{Matrix3, Vector3};
    // Grasp-frame columns: the finger axis, its cross, the approach ([`tool_from_grasp`]).
    let r = if up {
        Matrix3::from_columns(&[Vector3::z(), -Vector3::y(), Vector3::x()])
    } else {
        Matrix3::from_columns(&[-Vector3::z(), Vector3::y(), Vector3::x()])
    };
    tool_from_grasp(Quaternion::from_matrix(&r))
}

/// The gripper pointing along +x (into a cupboard or a safe) with the fingers opening along world
/// y, in its two rolls.
pub(super) fn facing_forward_fingers_level(up: bool) -> Quaternion {
    use nalgebra::{Matrix3, Vector3};
    // Grasp-frame columns: the finger axis, its cross, the approach ([`tool_from_grasp`]).
    let r = if up {
        Matrix3::from_columns(&[Vector3::y(), Vector3::z(), Vector3::x()])
    } else {
        Matrix3::from_columns(&[-Vector3::y(), -Vector3::z(), Vector3::x()])
    };
    tool_from_grasp(Quaternion::from_matrix(&r))
}

/// The tool (`Panda_tip`) rotation of a grasp frame whose x axis is the direction the fingers
/// open along and whose z axis is the approach direction. The experts describe their grasps by
/// such frames; the Franka hand's fingers slide along the tool frame's y axis (as RLBench's
/// `Panda_tip` and franka_description's `panda_hand_tcp`), so the tool frame is the grasp frame
/// turned by -90 degrees about its z axis (tool y = grasp x, tool z = grasp z).
pub fn tool_from_grasp(grasp: Quaternion) -> Quaternion {
    grasp * Quaternion::from_axis_angle(nalgebra::Vector3::z(), -std::f64::consts::FRAC_PI_2)
}

/// An action vector for a tool pose.
pub fn action(
    position: [f64; 3],
    rotation: Quaternion,
    open: bool,
    ignore_collisions: bool,
) -> ExpertAction {
    let q = rotation.to_xyzw();
    let b = |x: bool| if x { 1.0 } else { 0.0 };
    [
        position[0],
        position[1],
        position[2],
        q[0],
        q[1],
        q[2],
        q[3],
        b(open),
        b(ignore_collisions),
    ]
}

/// A pose from a position and rotation.
pub fn pose(position: [f64; 3], rotation: Quaternion) -> Pose {
    Pose {
        rotation,
        translation: position.into(),
    }
}

/// Colours used for variations: RLBench's colour list, first entries.
pub const COLOURS: [(&str, [f32; 3]); 6] = [
    ("red", [0.9, 0.1, 0.1]),
    ("green", [0.1, 0.8, 0.1]),
    ("blue", [0.1, 0.2, 0.9]),
    ("yellow", [0.95, 0.85, 0.1]),
    ("cyan", [0.1, 0.85, 0.85]),
    ("magenta", [0.85, 0.1, 0.85]),
];

/// An unknown variation is an error naming the task.
pub fn check_variation(task: &dyn Task, variation: usize) -> Result<(), SimError> {
    if variation >= task.variations() {
        return Err(SimError::Task {
            task: task.name().into(),
            problem: format!("variation {variation} of {}", task.variations()),
        });
    }
    Ok(())
}

/// `n` distinct colour indices: the variation's colour first, then seeded distractor colours.
pub fn distinct_colours(rng: &mut SeededRng, variation: usize, n: usize) -> Vec<usize> {
    let mut others: Vec<usize> = (0..COLOURS.len()).filter(|&c| c != variation).collect();
    let mut out = vec![variation];
    while out.len() < n && !others.is_empty() {
        out.push(others.remove(rng.below(others.len())));
    }
    out
}

/// `n` distinct positions in the spawn rectangle, at least `min_gap` apart (seeded rejection).
pub fn spawn_positions(
    rng: &mut SeededRng,
    n: usize,
    x: (f64, f64),
    y: (f64, f64),
    min_gap: f64,
) -> Vec<[f64; 2]> {
    let mut out: Vec<[f64; 2]> = Vec::new();
    let mut tries = 0;
    while out.len() < n && tries < 10_000 {
        tries += 1;
        let p = [rng.uniform(x.0, x.1), rng.uniform(y.0, y.1)];
        if out
            .iter()
            .all(|q| ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2)).sqrt() >= min_gap)
        {
            out.push(p);
        }
    }
    out
}
