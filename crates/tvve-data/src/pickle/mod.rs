//! Python pickles as RLBench writes them (`low_dim_obs.pkl` = `pickle.dump(Demo)`).
//!
//! [`read_pickle`] decodes protocols 2 to 5 into a [`Value`] tree: NumPy arrays (NumPy 1 and 2
//! spellings, `_reconstruct` and protocol-5 `_frombuffer`, any byte order, C or Fortran order)
//! become [`NdArray`]s in little-endian C order, class instances such as
//! `rlbench.demo.Demo` become [`Value::Object`] with their `__dict__`. It never panics on
//! untrusted input: every problem is a [`PickleError`] with the byte offset and opcode.
//!
//! [`write_pickle`] produces protocol 3 that Python loads as real instances and NumPy arrays
//! (with rlbench installed, or stand-in classes of the same module and name).
//!
//! Why our own code and not a crate: `serde-pickle` maps pickles onto serde
//! data, whose value model has no class instance; a `GLOBAL` it does not know (such as
//! `rlbench.demo.Demo` or NumPy's `_reconstruct`, which every RLBench file is made of) is an
//! error or is replaced by `None`, and it cannot write class instances at all. No crate writes
//! Python class pickles, so both directions live here, fuzzed (`tests/fuzz_parsers.rs`) and
//! checked against Python itself (`tests/pickle_python.rs`).

mod error;
mod numpy;
mod op;
mod read;
mod value;
mod write;

pub use error::{PickleError, PickleErrorKind};
pub use read::{MAX_DEPTH, read_pickle};
pub use value::{DType, NdArray, Value};
pub use write::write_pickle;

#[cfg(test)]
mod tests;
