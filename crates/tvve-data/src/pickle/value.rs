//! The data model: a Python value tree as far as RLBench pickles need it, with NumPy arrays
//! decoded into [`NdArray`] (little-endian, C order).

use super::error::{PickleError, PickleErrorKind};

/// A decoded Python value. The default is `None`.
#[derive(Debug, Clone, PartialEq, Default)]
pub enum Value {
    /// `None`.
    #[default]
    None,
    /// `True` / `False`.
    Bool(bool),
    /// An `int` that fits in 64 bits.
    Int(i64),
    /// A `float`.
    Float(f64),
    /// A `str`.
    Str(String),
    /// `bytes` or `bytearray`.
    Bytes(Vec<u8>),
    /// A `list` (sets and frozensets are read as lists too).
    List(Vec<Value>),
    /// A `tuple`.
    Tuple(Vec<Value>),
    /// A `dict`, as its `(key, value)` pairs in insertion order.
    Dict(Vec<(Value, Value)>),
    /// A NumPy `ndarray` (or NumPy scalar, as a 0-d array).
    Array(NdArray),
    /// An instance of `module.name` with its `__dict__` (string keys, in insertion order).
    Object {
        /// The class's module, e.g. `rlbench.backend.observation`.
        module: String,
        /// The class's name, e.g. `Observation`.
        name: String,
        /// The instance `__dict__`.
        state: Vec<(String, Value)>,
    },
    /// A class or function reference not otherwise understood (e.g. a global used as a value).
    Global {
        /// The module, e.g. `numpy`.
        module: String,
        /// The attribute name, e.g. `float64`.
        name: String,
    },
}

impl Value {
    /// An [`Value::Object`] of class `module.name` with the given `__dict__` entries.
    pub fn object(
        module: impl Into<String>,
        name: impl Into<String>,
        state: Vec<(String, Value)>,
    ) -> Self {
        Value::Object {
            module: module.into(),
            name: name.into(),
            state,
        }
    }

    /// The value as a float: `Int`, `Float`, `Bool`, or an array with exactly one element
    /// (0-d arrays are how NumPy scalars are read).
    pub fn as_f64(&self) -> Option<f64> {
        match self {
            Value::Int(i) => Some(*i as f64),
            Value::Float(f) => Some(*f),
            Value::Bool(b) => Some(f64::from(u8::from(*b))),
            Value::Array(a) if a.len() == 1 => a.to_f64_vec().first().copied(),
            _ => None,
        }
    }

    /// The value as an integer: `Int`, `Bool`, or a one-element integer or bool array (read
    /// through `f64`, so exact up to 2^53).
    pub fn as_i64(&self) -> Option<i64> {
        match self {
            Value::Int(i) => Some(*i),
            Value::Bool(b) => Some(i64::from(*b)),
            Value::Array(a) if a.len() == 1 && !a.dtype.is_float() => {
                a.to_f64_vec().first().map(|&v| v as i64)
            }
            _ => None,
        }
    }

    /// The value as a bool: `Bool`, or `Int` 0/1.
    pub fn as_bool(&self) -> Option<bool> {
        match self {
            Value::Bool(b) => Some(*b),
            Value::Int(0) => Some(false),
            Value::Int(1) => Some(true),
            _ => None,
        }
    }

    /// The string, for `Str`.
    pub fn as_str(&self) -> Option<&str> {
        match self {
            Value::Str(s) => Some(s),
            _ => None,
        }
    }

    /// The bytes, for `Bytes`.
    pub fn as_bytes(&self) -> Option<&[u8]> {
        match self {
            Value::Bytes(b) => Some(b),
            _ => None,
        }
    }

    /// The items, for `List` and `Tuple`.
    pub fn as_list(&self) -> Option<&[Value]> {
        match self {
            Value::List(v) | Value::Tuple(v) => Some(v),
            _ => None,
        }
    }

    /// The pairs, for `Dict`.
    pub fn as_dict(&self) -> Option<&[(Value, Value)]> {
        match self {
            Value::Dict(d) => Some(d),
            _ => None,
        }
    }

    /// The array, for `Array`.
    pub fn as_array(&self) -> Option<&NdArray> {
        match self {
            Value::Array(a) => Some(a),
            _ => None,
        }
    }

    /// Whether this is `None`.
    pub fn is_none(&self) -> bool {
        matches!(self, Value::None)
    }

    /// The entry named `key`: an attribute of an `Object`, or the value of a `Dict` under the
    /// string key `key`. The last matching entry wins, as in a Python dict.
    pub fn get(&self, key: &str) -> Option<&Value> {
        match self {
            Value::Object { state, .. } => state.iter().rev().find(|(k, _)| k == key).map(|e| &e.1),
            Value::Dict(pairs) => pairs
                .iter()
                .rev()
                .find(|(k, _)| k.as_str() == Some(key))
                .map(|e| &e.1),
            _ => None,
        }
    }

    /// A short name of the variant, for error messages (`"None"`, `"int"`, `"ndarray"`...).
    pub fn type_name(&self) -> &'static str {
        match self {
            Value::None => "None",
            Value::Bool(_) => "bool",
            Value::Int(_) => "int",
            Value::Float(_) => "float",
            Value::Str(_) => "str",
            Value::Bytes(_) => "bytes",
            Value::List(_) => "list",
            Value::Tuple(_) => "tuple",
            Value::Dict(_) => "dict",
            Value::Array(_) => "ndarray",
            Value::Object { .. } => "object",
            Value::Global { .. } => "global",
        }
    }
}

/// The NumPy element types this module reads and writes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum DType {
    /// `float64` (`f8`).
    F64,
    /// `float32` (`f4`).
    F32,
    /// `int64` (`i8`).
    I64,
    /// `int32` (`i4`).
    I32,
    /// `int16` (`i2`).
    I16,
    /// `int8` (`i1`).
    I8,
    /// `uint64` (`u8`).
    U64,
    /// `uint32` (`u4`).
    U32,
    /// `uint16` (`u2`).
    U16,
    /// `uint8` (`u1`).
    U8,
    /// `bool` (`b1`), one byte per element.
    Bool,
}

impl DType {
    /// Bytes per element.
    pub fn size(self) -> usize {
        match self {
            DType::F64 | DType::I64 | DType::U64 => 8,
            DType::F32 | DType::I32 | DType::U32 => 4,
            DType::I16 | DType::U16 => 2,
            DType::I8 | DType::U8 | DType::Bool => 1,
        }
    }

    /// NumPy's type string without byte order (`"f8"`, `"u4"`, `"b1"`...), as in pickles.
    pub fn numpy_str(self) -> &'static str {
        match self {
            DType::F64 => "f8",
            DType::F32 => "f4",
            DType::I64 => "i8",
            DType::I32 => "i4",
            DType::I16 => "i2",
            DType::I8 => "i1",
            DType::U64 => "u8",
            DType::U32 => "u4",
            DType::U16 => "u2",
            DType::U8 => "u1",
            DType::Bool => "b1",
        }
    }

    /// The inverse of [`DType::numpy_str`]; `None` for anything else (e.g. `"f2"`, `"O8"`).
    pub fn from_numpy_str(s: &str) -> Option<Self> {
        Some(match s {
            "f8" => DType::F64,
            "f4" => DType::F32,
            "i8" => DType::I64,
            "i4" => DType::I32,
            "i2" => DType::I16,
            "i1" => DType::I8,
            "u8" => DType::U64,
            "u4" => DType::U32,
            "u2" => DType::U16,
            "u1" => DType::U8,
            "b1" => DType::Bool,
            _ => return None,
        })
    }

    /// Whether this is a floating-point type.
    pub fn is_float(self) -> bool {
        matches!(self, DType::F64 | DType::F32)
    }
}

/// A NumPy array: element type, shape and the raw elements, little-endian in C order.
///
/// `dtype` and `shape` are public for convenience; keep `shape`'s product equal to
/// [`NdArray::len`] when changing them, or the written pickle will not load in NumPy.
#[derive(Debug, Clone, PartialEq)]
pub struct NdArray {
    /// Element type.
    pub dtype: DType,
    /// Dimensions; empty for a 0-d array (one element).
    pub shape: Vec<usize>,
    data: Vec<u8>,
}

fn shape_elems(shape: &[usize]) -> Option<usize> {
    shape.iter().try_fold(1usize, |acc, &d| acc.checked_mul(d))
}

macro_rules! from_typed {
    ($(#[$doc:meta] $fn:ident, $t:ty, $dtype:expr;)*) => {$(
        #[$doc]
        ///
        /// Fails when the product of `shape` is not `values.len()`.
        pub fn $fn(shape: Vec<usize>, values: &[$t]) -> Result<Self, PickleError> {
            let data = values.iter().flat_map(|v| v.to_le_bytes()).collect();
            Self::from_bytes($dtype, shape, data)
        }
    )*};
}

impl NdArray {
    /// An array from raw little-endian, C-order element bytes.
    ///
    /// Fails unless `data.len()` is the product of `shape` times `dtype.size()`.
    pub fn from_bytes(dtype: DType, shape: Vec<usize>, data: Vec<u8>) -> Result<Self, PickleError> {
        let expected = shape_elems(&shape).and_then(|n| n.checked_mul(dtype.size()));
        if expected != Some(data.len()) {
            return Err(PickleError::new(
                PickleErrorKind::SizeMismatch,
                format!(
                    "shape {shape:?} of {} needs {} bytes, got {}",
                    dtype.numpy_str(),
                    expected.map_or_else(|| "too many".to_owned(), |n| n.to_string()),
                    data.len()
                ),
            ));
        }
        Ok(Self { dtype, shape, data })
    }

    from_typed! {
        /// A `float64` array.
        from_f64, f64, DType::F64;
        /// A `float32` array.
        from_f32, f32, DType::F32;
        /// An `int64` array.
        from_i64, i64, DType::I64;
        /// An `int32` array.
        from_i32, i32, DType::I32;
        /// A `uint32` array.
        from_u32, u32, DType::U32;
        /// A `uint8` array.
        from_u8, u8, DType::U8;
    }

    /// A 0-d `float64` array (what `np.float64(x)` reads as).
    pub fn scalar_f64(value: f64) -> Self {
        Self {
            dtype: DType::F64,
            shape: Vec::new(),
            data: value.to_le_bytes().to_vec(),
        }
    }

    /// Number of elements.
    pub fn len(&self) -> usize {
        self.data.len() / self.dtype.size()
    }

    /// Whether the array has no elements.
    pub fn is_empty(&self) -> bool {
        self.data.is_empty()
    }

    /// Dimensions (empty for 0-d).
    pub fn shape(&self) -> &[usize] {
        &self.shape
    }

    /// Element type.
    pub fn dtype(&self) -> DType {
        self.dtype
    }

    /// Raw elements: little-endian, C order.
    pub fn bytes(&self) -> &[u8] {
        &self.data
    }

    /// The raw elements, consuming the array.
    pub fn into_bytes(self) -> Vec<u8> {
        self.data
    }

    /// All elements converted to `f64` (exact except for 64-bit integers beyond 2^53).
    pub fn to_f64_vec(&self) -> Vec<f64> {
        fn conv<const N: usize>(data: &[u8], f: impl Fn([u8; N]) -> f64) -> Vec<f64> {
            data.chunks_exact(N)
                .map(|c| {
                    let mut b = [0u8; N];
                    b.copy_from_slice(c);
                    f(b)
                })
                .collect()
        }
        let d = &self.data;
        match self.dtype {
            DType::F64 => conv(d, f64::from_le_bytes),
            DType::F32 => conv(d, |b| f64::from(f32::from_le_bytes(b))),
            DType::I64 => conv(d, |b| i64::from_le_bytes(b) as f64),
            DType::I32 => conv(d, |b| f64::from(i32::from_le_bytes(b))),
            DType::I16 => conv(d, |b| f64::from(i16::from_le_bytes(b))),
            DType::I8 => conv(d, |b| f64::from(i8::from_le_bytes(b))),
            DType::U64 => conv(d, |b| u64::from_le_bytes(b) as f64),
            DType::U32 => conv(d, |b| f64::from(u32::from_le_bytes(b))),
            DType::U16 => conv(d, |b| f64::from(u16::from_le_bytes(b))),
            DType::U8 => conv(d, |b: [u8; 1]| f64::from(b[0])),
            DType::Bool => conv(d, |b: [u8; 1]| f64::from(u8::from(b[0] != 0))),
        }
    }
}
