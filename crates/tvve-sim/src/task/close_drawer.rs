//! `close_drawer` (RLBench): the named drawer (bottom, middle or top) of the cabinet starts open;
//! the expert grasps its handle and pushes it shut. Success when it is within
//! [`CLOSED_ENOUGH`] of closed.

use tvve_geom::SeededRng;

use super::open_drawer::{DRAWERS, build_cabinet, handle_slide};
use super::{ExpertAction, Task, check_variation};
use crate::{SimError, World};

/// How far the drawer starts open.
const START_OPEN: f64 = 0.16;
/// Opening that counts as closed.
pub const CLOSED_ENOUGH: f64 = 0.02;

/// The task.
pub struct CloseDrawer;

impl Task for CloseDrawer {
    fn name(&self) -> &'static str {
        "close_drawer"
    }

    fn variations(&self) -> usize {
        DRAWERS.len()
    }

    fn instructions(&self, variation: usize) -> Vec<String> {
        let d = DRAWERS[variation % DRAWERS.len()];
        vec![
            format!("close the {d} drawer"),
            format!("push the {d} drawer shut"),
            format!("slide the {d} drawer closed"),
        ]
    }

    fn init(
        &self,
        world: &mut World,
        rng: &mut SeededRng,
        variation: usize,
    ) -> Result<(), SimError> {
        check_variation(self, variation)?;
        build_cabinet(world, rng, variation);
        if let Some(i) = world.target {
            world.set_opening(i, START_OPEN);
        }
        Ok(())
    }

    fn success(&self, world: &World) -> bool {
        world
            .target
            .is_some_and(|i| world.opening(i) <= CLOSED_ENOUGH)
    }

    fn expert(&self, world: &World) -> Vec<ExpertAction> {
        handle_slide(world, START_OPEN + 0.01)
    }
}
