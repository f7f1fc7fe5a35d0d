//! Frame markers, so that a world-frame cloud cannot be rendered by mistake as if it were already
//! normalised into the unit cube (and a cube-frame action cannot be sent to the robot).

use std::fmt::Debug;
use std::marker::PhantomData;

/// A coordinate frame marker.
pub trait Frame: Copy + Clone + Debug + Default + PartialEq + Send + Sync + 'static {
    /// Human-readable name for messages.
    const NAME: &'static str;
}

/// The world frame of RLBench: metres, z up, table top at z = 0.752.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct World;
impl Frame for World {
    const NAME: &'static str = "world";
}

/// A normalised render frame: the scene bounds mapped into `[-1, 1]^3` (stage 1), or that cube
/// zoomed around a point (stage 2). Views look at its origin.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Cube;
impl Frame for Cube {
    const NAME: &'static str = "cube";
}

/// A point tagged with its frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Point<F: Frame> {
    /// Coordinates in frame `F`.
    pub xyz: [f64; 3],
    frame: PhantomData<F>,
}

impl<F: Frame> Point<F> {
    /// A point in frame `F`.
    pub fn new(xyz: [f64; 3]) -> Self {
        Point {
            xyz,
            frame: PhantomData,
        }
    }
}

/// A point in the world frame (metres).
pub type WorldPoint = Point<World>;
/// A point in the normalised cube frame.
pub type CubePoint = Point<Cube>;
