//! `light_bulb_in` (RLBench): two bulbs stand in holders of different colours; screw the bulb
//! from the holder of the named colour into the lamp. Ours: a holder is a coloured fixed stand,
//! a bulb a compound of a glass sphere on a square screw base, and the lamp a fixed body with a
//! square socket of four walls on top (the base turns freely inside it). RLBench has twenty
//! colours and a round socket; ours the six of [`COLOURS`], and which holder is the named one is
//! drawn per seed. Success as in RLBench: the named bulb's base sits in the socket and nothing is
//! grasped (the screwing is the expert's motion, not a joint). The expert comes down on the
//! glass and grasps it, lifts the bulb, carries it above the lamp, lowers it into the socket
//! turning it a quarter turn clockwise, and lets go: seven keyframes per demo, as PerAct's
//! RLBench demos on average (eight with arm contacts, where the bulb settles longer).

use tvve_geom::SeededRng;

use super::angles::yaw;
use super::assembly::{compound, fixed_box};
use super::{
    COLOURS, ExpertAction, Task, action, check_variation, distinct_colours, pose, spawn_positions,
    top_down,
};
use crate::object::{ObjectRole, ObjectShape, ObjectSpec};
use crate::raster::Material;
use crate::world::TABLE_TOP_Z;
use crate::{SimError, World};

/// Radius of a bulb's glass.
pub const GLASS: f64 = 0.02;
/// Half sides of a bulb's screw base.
const BASE: [f64; 3] = [0.011, 0.011, 0.012];
/// Height of the holders' tops above the table.
const HOLDER_TOP: f64 = 0.05;
/// Height of the lamp's socket floor above the table.
pub const SOCKET_FLOOR: f64 = 0.07;
/// Inner half side of the socket (the base's half diagonal, 0.0156, fits at any turn).
const SOCKET_HALF: f64 = 0.017;
/// Height and thickness of the socket's walls.
const SOCKET_WALL: [f64; 2] = [0.02, 0.006];
/// The glass's centre above the bottom of the base.
const GLASS_ABOVE_BASE: f64 = 2.0 * BASE[2] + GLASS - 0.004;
/// Height the expert carries the bulb at (tool, above the table).
const CARRY: f64 = 0.2;

/// The task.
pub struct LightBulbIn;

/// Adds a bulb whose base stands at `(x, y, z)`; returns the index of its glass (the owner).
fn add_bulb(world: &mut World, name: &str, x: f64, y: f64, z: f64) -> usize {
    let glass = ObjectSpec {
        name: format!("{name}_glass"),
        shape: ObjectShape::Sphere { radius: GLASS },
        material: Material::solid([0.95, 0.95, 0.9]),
        pose: pose([x, y, z + GLASS_ABOVE_BASE + 1e-4], yaw(0.0)),
        role: ObjectRole::Graspable,
    };
    let base_centre = [0.0, 0.0, BASE[2] - GLASS_ABOVE_BASE];
    let parts = vec![(
        format!("{name}_base"),
        ObjectShape::Cuboid { half: BASE },
        base_centre,
        Material::solid([0.75, 0.72, 0.65]),
    )];
    compound(world, glass, parts)
}

impl Task for LightBulbIn {
    fn name(&self) -> &'static str {
        "light_bulb_in"
    }

    fn variations(&self) -> usize {
        COLOURS.len()
    }

    fn instructions(&self, variation: usize) -> Vec<String> {
        let c = COLOURS[variation % COLOURS.len()].0;
        vec![
            format!("screw in the {c} light bulb"),
            format!("screw the light bulb from the {c} holder into the lamp"),
            format!(
                "pick up the light bulb from the {c} stand, lift it up to just above the lamp, \
                 then screw it down into the lamp in a clockwise fashion"
            ),
            format!("put the light bulb from the {c} casing into the lamp"),
        ]
    }

    fn init(
        &self,
        world: &mut World,
        rng: &mut SeededRng,
        variation: usize,
    ) -> Result<(), SimError> {
        check_variation(self, variation)?;
        // The lamp first, then the two holders with their bulbs.
        let spots = spawn_positions(rng, 3, (0.0, 0.35), (-0.25, 0.25), 0.16);
        let [lx, ly] = spots[0];
        let metal = Material::solid([0.55, 0.55, 0.58]);
        fixed_box(
            world,
            "lamp",
            [lx - 0.04, ly - 0.04, TABLE_TOP_Z],
            [lx + 0.04, ly + 0.04, TABLE_TOP_Z + SOCKET_FLOOR],
            &metal,
        );
        let (h, [wh, wt]) = (SOCKET_HALF, SOCKET_WALL);
        let (z0, z1) = (TABLE_TOP_Z + SOCKET_FLOOR, TABLE_TOP_Z + SOCKET_FLOOR + wh);
        // Walls at -x and +x (full width), then -y and +y between them.
        let walls = [
            ([lx - h - wt, ly - h - wt], [lx - h, ly + h + wt]),
            ([lx + h, ly - h - wt], [lx + h + wt, ly + h + wt]),
            ([lx - h, ly - h - wt], [lx + h, ly - h]),
            ([lx - h, ly + h], [lx + h, ly + h + wt]),
        ];
        for (k, (min, max)) in walls.into_iter().enumerate() {
            fixed_box(
                world,
                format!("socket_wall{k}"),
                [min[0], min[1], z0],
                [max[0], max[1], z1],
                &metal,
            );
        }
        // Which holder carries the named colour is drawn per seed.
        let named = rng.below(2);
        let colours = distinct_colours(rng, variation, 2);
        for k in 0..2 {
            let [x, y] = spots[1 + k];
            let colour = if k == named { colours[0] } else { colours[1] };
            fixed_box(
                world,
                format!("holder{k}"),
                [x - 0.03, y - 0.03, TABLE_TOP_Z],
                [x + 0.03, y + 0.03, TABLE_TOP_Z + HOLDER_TOP],
                &Material::solid(COLOURS[colour].1),
            );
            let bulb = add_bulb(world, &format!("bulb{k}"), x, y, TABLE_TOP_Z + HOLDER_TOP);
            if k == named {
                world.target = Some(bulb);
            }
        }
        world.settle(40)
    }

    fn success(&self, world: &World) -> bool {
        let (Some(b), Some(lamp)) = (world.target, world.find("lamp")) else {
            return false;
        };
        let glass = world.object_pose(b).translation;
        let socket = world.object_pose(lamp).translation;
        let bottom = glass.z - GLASS_ABOVE_BASE;
        world.arm.held.is_none()
            && (glass.x - socket.x).abs() < 0.008
            && (glass.y - socket.y).abs() < 0.008
            && (bottom - (TABLE_TOP_Z + SOCKET_FLOOR)).abs() < 0.006
    }

    fn expert(&self, world: &World) -> Vec<ExpertAction> {
        let (Some(b), Some(lamp)) = (world.target, world.find("lamp")) else {
            return Vec::new();
        };
        let g = world.object_pose(b).translation;
        let l = world.object_pose(lamp).translation;
        // The tool 5 mm above the glass's centre; the base's bottom 3 mm above the socket floor
        // at the end.
        let seat = TABLE_TOP_Z + SOCKET_FLOOR + GLASS_ABOVE_BASE + 0.005 + 0.003;
        let over = TABLE_TOP_Z + CARRY;
        let quarter = std::f64::consts::FRAC_PI_2;
        // Clockwise seen from above: the yaw decreases.
        let turn = |k: f64| top_down(quarter - quarter * k);
        vec![
            action([g.x, g.y, g.z + 0.08], turn(0.0), true, false),
            action([g.x, g.y, g.z + 0.005], turn(0.0), false, true),
            action([g.x, g.y, over], turn(0.0), false, true),
            action([l.x, l.y, over], turn(0.0), false, false),
            // Down into the socket turning a quarter clockwise, then let go.
            action([l.x, l.y, seat], turn(1.0), true, true),
        ]
    }
}
