//! The `/act` request as it arrives, field for field, for both encodings: a JSON body, or the
//! JSON header of a binary frame in which the large arrays (`rgb`, `depth`) are references
//! `{"offset", "len", "dtype"}` into the payload. One set of serde types serves both, so both
//! encodings mean the same thing by construction; [`super::request`] resolves the references.
//!
//! Unknown fields are rejected with their name (a misspelt `instrinsics` is an error, not a
//! silently missing calibration).

use std::fmt;
use std::marker::PhantomData;

use serde::de::{self, MapAccess, SeqAccess, Visitor};
use serde::{Deserialize, Deserializer};

/// The whole request.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WireRequest {
    /// One entry per RGB-D camera.
    pub cameras: Vec<WireCamera>,
    /// The gripper's state.
    pub gripper: WireGripper,
    /// The language instruction.
    pub instruction: String,
    /// The task's name (one of the run's tasks); inferred from the instruction when absent.
    #[serde(default)]
    pub task: Option<String>,
    /// Where the stage-2 views come from; learned when absent.
    #[serde(default)]
    pub views: Option<Views>,
    /// Seed of the step's random choices (random views, FPS); 0 when absent.
    #[serde(default)]
    pub seed: Option<u64>,
    /// The policy step of the episode (0 for its first action); the time input of runs
    /// trained with `proprio_time`, ignored by others. 0 when absent.
    #[serde(default)]
    pub step: Option<usize>,
}

/// One camera's images and calibration.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WireCamera {
    /// The camera's name (`front`, `wrist`, ...).
    pub name: String,
    /// Image width in pixels.
    pub width: usize,
    /// Image height in pixels.
    pub height: usize,
    /// RGB, u8, row-major HWC, row 0 = top: `height * width * 3` values.
    pub rgb: Array<u8>,
    /// Depth along the optical axis in metres, row-major: `height * width` values; NaN (JSON:
    /// `null`) marks an invalid pixel.
    pub depth: Array<Option<f32>>,
    /// OpenCV intrinsics.
    pub intrinsics: Intrinsics,
    /// Camera-to-world 4x4, OpenCV camera axes, world frame in metres.
    pub extrinsics: Extrinsics,
}

/// The gripper's state.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WireGripper {
    /// `[x y z qx qy qz qw]` in the world frame (checked; not an input of this model).
    #[serde(default)]
    pub pose: Option<[f64; 7]>,
    /// Whether the gripper is open.
    pub open: bool,
    /// The two finger joint positions in metres; 0.04 each when open, 0 when closed if absent.
    #[serde(default)]
    pub fingers: Option<[f64; 2]>,
}

/// The stage-2 view source.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Views {
    /// MVEP's views (its mean: deterministic).
    Learned,
    /// The three fixed cube views.
    Fixed,
    /// Random views in MVEP's ranges (seeded by `seed`).
    Random,
}

/// OpenCV pinhole intrinsics: `K = [[fx, 0, cx], [0, fy, cy], [0, 0, 1]]` in pixels, pixel
/// `(u, v)`'s centre at integer `(u, v)`.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(
    untagged,
    expecting = "intrinsics as 9 numbers (row-major 3x3 K), 3 rows of 3 numbers, or {\"fx\", \"fy\", \"cx\", \"cy\"}"
)]
pub enum Intrinsics {
    /// Row-major 3x3.
    Flat([f64; 9]),
    /// Three rows.
    Rows([[f64; 3]; 3]),
    /// The four parameters.
    Named {
        /// Focal length along u, pixels.
        fx: f64,
        /// Focal length along v, pixels.
        fy: f64,
        /// Principal point u.
        cx: f64,
        /// Principal point v.
        cy: f64,
    },
}

impl Intrinsics {
    /// The 3x3 matrix, rows.
    pub fn matrix(&self) -> [[f64; 3]; 3] {
        match *self {
            Intrinsics::Flat(v) => [[v[0], v[1], v[2]], [v[3], v[4], v[5]], [v[6], v[7], v[8]]],
            Intrinsics::Rows(r) => r,
            Intrinsics::Named { fx, fy, cx, cy } => [[fx, 0.0, cx], [0.0, fy, cy], [0.0, 0.0, 1.0]],
        }
    }
}

/// A 4x4 homogeneous matrix.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(
    untagged,
    expecting = "a 4x4 matrix as 16 numbers (row-major) or 4 rows of 4 numbers"
)]
pub enum Extrinsics {
    /// Row-major.
    Flat([f64; 16]),
    /// Four rows.
    Rows([[f64; 4]; 4]),
}

impl Extrinsics {
    /// The matrix, rows.
    pub fn matrix(&self) -> [[f64; 4]; 4] {
        match *self {
            Extrinsics::Flat(v) => std::array::from_fn(|r| std::array::from_fn(|c| v[4 * r + c])),
            Extrinsics::Rows(r) => r,
        }
    }
}

/// A large array: inline numbers (JSON), or a reference into a binary frame's payload.
#[derive(Debug, Clone, PartialEq)]
pub enum Array<T> {
    /// The values themselves.
    Inline(Vec<T>),
    /// Where they are in the payload.
    Ref(ArrayRef),
}

/// `{"offset": bytes from the payload's start, "len": number of elements, "dtype": "u8"|"f32"}`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ArrayRef {
    /// Byte offset into the payload (no alignment needed).
    pub offset: usize,
    /// Number of elements.
    pub len: usize,
    /// Element type (little-endian).
    pub dtype: Dtype,
}

/// Element type of a payload array.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Dtype {
    /// Unsigned bytes.
    U8,
    /// IEEE-754 single precision, little-endian.
    F32,
}

impl Dtype {
    /// Bytes per element.
    pub fn size(self) -> usize {
        match self {
            Dtype::U8 => 1,
            Dtype::F32 => 4,
        }
    }

    /// The name used on the wire.
    pub fn name(self) -> &'static str {
        match self {
            Dtype::U8 => "u8",
            Dtype::F32 => "f32",
        }
    }
}

// A list is inline values, an object a payload reference. Written by hand (not `untagged`) so
// that a bad element is reported at its index (`cameras[0].rgb[17]`) instead of as "no variant
// matched", and so that a large list is not buffered twice.
impl<'de, T: Deserialize<'de>> Deserialize<'de> for Array<T> {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct ArrayVisitor<T>(PhantomData<T>);
        impl<'de, T: Deserialize<'de>> Visitor<'de> for ArrayVisitor<T> {
            type Value = Array<T>;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a list of numbers or {\"offset\", \"len\", \"dtype\"}")
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Self::Value, A::Error> {
                let mut values = Vec::with_capacity(seq.size_hint().unwrap_or(0).min(1 << 24));
                while let Some(v) = seq.next_element()? {
                    values.push(v);
                }
                Ok(Array::Inline(values))
            }
            fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<Self::Value, A::Error> {
                ArrayRef::deserialize(de::value::MapAccessDeserializer::new(map)).map(Array::Ref)
            }
        }
        deserializer.deserialize_any(ArrayVisitor(PhantomData))
    }
}
