//! NumPy specifics shared by the reader and writer: which globals mean what, dtype strings
//! with byte order, and turning pickled array buffers into little-endian C-order [`NdArray`]s.

use super::error::{PickleError, PickleErrorKind};
use super::value::{DType, NdArray};

/// What a `GLOBAL`/`STACK_GLOBAL` reference means to the reader.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Known {
    /// `numpy.(_)core.multiarray._reconstruct`: an empty array, filled by `BUILD`.
    Reconstruct,
    /// `numpy.ndarray` (as a `NEWOBJ`/`REDUCE` target: like `_reconstruct`).
    NdArray,
    /// `numpy.dtype`.
    DType,
    /// `numpy.(_)core.numeric._frombuffer(buf, dtype, shape, order)` (NumPy 2, protocol 5).
    FromBuffer,
    /// `numpy.(_)core.multiarray.scalar(dtype, bytes)`: a NumPy scalar.
    Scalar,
    /// `_codecs.encode(str, encoding)`: how protocol 2 spells `bytes`.
    CodecsEncode,
    /// `bytes` / `bytearray` called with arguments.
    Bytes,
    /// `set` / `frozenset` called with an iterable.
    Set,
    /// `copyreg._reconstructor(cls, base, state)` (protocol 0/1 instances).
    Reconstructor,
    /// Any other global: calling it makes an object of that class.
    Other,
}

impl Known {
    pub(super) fn classify(module: &str, name: &str) -> Self {
        let multiarray = matches!(module, "numpy.core.multiarray" | "numpy._core.multiarray");
        let builtins = matches!(module, "builtins" | "__builtin__");
        match name {
            "_reconstruct" if multiarray => Known::Reconstruct,
            "scalar" if multiarray => Known::Scalar,
            "_frombuffer" if matches!(module, "numpy.core.numeric" | "numpy._core.numeric") => {
                Known::FromBuffer
            }
            "ndarray" if module == "numpy" => Known::NdArray,
            "dtype" if module == "numpy" => Known::DType,
            "encode" if module == "_codecs" => Known::CodecsEncode,
            "bytes" | "bytearray" if builtins => Known::Bytes,
            "set" | "frozenset" if builtins => Known::Set,
            "_reconstructor" if matches!(module, "copyreg" | "copy_reg") => Known::Reconstructor,
            _ => Known::Other,
        }
    }
}

/// A `numpy.dtype` object under construction: its type string and byte order.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(super) struct DTypeSpec {
    /// The type string without byte order, e.g. `f8`.
    pub descr: String,
    /// `<`, `>`, `|` or `=`.
    pub byteorder: u8,
}

impl DTypeSpec {
    /// `dtype(descr, ...)`: the byte order comes from a leading `<>|=` if there is one.
    pub(super) fn new(descr: &str) -> Self {
        match descr.as_bytes().first() {
            Some(&b @ (b'<' | b'>' | b'|' | b'=')) => Self {
                descr: descr[1..].to_owned(),
                byteorder: b,
            },
            _ => Self {
                descr: descr.to_owned(),
                byteorder: b'=',
            },
        }
    }

    /// The element type, and whether the stored bytes need swapping to little-endian.
    pub(super) fn resolve(&self) -> Result<(DType, bool), PickleError> {
        let Some(dtype) = DType::from_numpy_str(&self.descr) else {
            let what = match self.descr.as_bytes().first() {
                Some(b'O') => "object arrays (dtype 'O') are not supported".to_owned(),
                _ if self.descr == "f2" => "float16 arrays are not supported".to_owned(),
                _ => format!("unsupported dtype {:?}", self.descr),
            };
            return Err(PickleError::new(PickleErrorKind::Unsupported, what));
        };
        let swap = dtype.size() > 1
            && match self.byteorder {
                b'>' => true,
                b'=' => cfg!(target_endian = "big"),
                _ => false,
            };
        Ok((dtype, swap))
    }
}

/// An array from a pickled buffer: checks sizes, swaps to little-endian, converts Fortran order
/// to C order.
pub(super) fn build_array(
    spec: &DTypeSpec,
    shape: Vec<usize>,
    fortran: bool,
    raw: &[u8],
) -> Result<NdArray, PickleError> {
    let (dtype, swap) = spec.resolve()?;
    let size = dtype.size();
    let elems = shape.iter().try_fold(1usize, |acc, &d| acc.checked_mul(d));
    let nbytes = elems.and_then(|n| n.checked_mul(size));
    let (Some(elems), Some(nbytes)) = (elems, nbytes) else {
        return Err(PickleError::new(
            PickleErrorKind::SizeMismatch,
            format!("shape {shape:?} is too large"),
        ));
    };
    if nbytes != raw.len() {
        return Err(PickleError::new(
            PickleErrorKind::SizeMismatch,
            format!(
                "shape {shape:?} of {} needs {nbytes} bytes, the buffer has {}",
                spec.descr,
                raw.len()
            ),
        ));
    }
    let mut data = if fortran && shape.len() >= 2 && elems > 0 {
        fortran_to_c(&shape, size, raw)?
    } else {
        raw.to_vec()
    };
    if swap {
        data.chunks_exact_mut(size).for_each(<[u8]>::reverse);
    }
    NdArray::from_bytes(dtype, shape, data)
}

/// Reorders elements of `size` bytes from Fortran (first index fastest) to C order.
fn fortran_to_c(shape: &[usize], size: usize, raw: &[u8]) -> Result<Vec<u8>, PickleError> {
    let nd = shape.len();
    let mut fstride = vec![1usize; nd];
    for k in 1..nd {
        fstride[k] = fstride[k - 1] * shape[k - 1];
    }
    let mut idx = vec![0usize; nd];
    let mut f = 0usize;
    let mut out = Vec::with_capacity(raw.len());
    for _ in 0..raw.len() / size {
        let elem = raw.get(f * size..(f + 1) * size).ok_or_else(|| {
            PickleError::new(PickleErrorKind::SizeMismatch, "Fortran index out of range")
        })?;
        out.extend_from_slice(elem);
        // Next C-order index: the last axis runs fastest.
        for k in (0..nd).rev() {
            idx[k] += 1;
            f += fstride[k];
            if idx[k] < shape[k] {
                break;
            }
            f -= fstride[k] * shape[k];
            idx[k] = 0;
        }
    }
    Ok(out)
}
