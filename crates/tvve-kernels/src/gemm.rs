//! What the fused kernels share for their matrix products: `gemm` (the crate burn-flex calls) on
//! strided operands, writing into buffers that were never zeroed. burn-flex allocates each
//! product's output zeroed and then copies it into a re-aligned buffer (`FlexTensor::empty`
//! through `Bytes::from_bytes_vec`); `perf` put those two passes at ~10 % of a `small`
//! inference step.

/// A strided matrix operand: element `(r, c)` is at `ptr + r * rs + c * cs`.
#[derive(Debug, Clone, Copy)]
pub struct Strided {
    /// Element `(0, 0)`.
    pub ptr: *const f32,
    /// Row stride, in elements.
    pub rs: isize,
    /// Column stride, in elements.
    pub cs: isize,
}

impl Strided {
    /// A row-major `[rows, cols]` matrix starting at `data[offset]` with row stride `rs`.
    pub fn rows(data: &[f32], offset: usize, rs: usize) -> Self {
        Strided {
            ptr: data[offset..].as_ptr(),
            rs: rs as isize,
            cs: 1,
        }
    }

    /// The transpose of [`Strided::rows`]: element `(r, c)` is `data[offset + c * rs + r]`.
    pub fn transposed(data: &[f32], offset: usize, rs: usize) -> Self {
        Strided {
            ptr: data[offset..].as_ptr(),
            rs: 1,
            cs: rs as isize,
        }
    }
}

/// How a product writes its destination.
#[derive(Debug, Clone, Copy)]
pub struct Product {
    /// Multiplies `a b`.
    pub scale: f32,
    /// Adds to the destination's values (which must then be initialised) instead of
    /// overwriting them.
    pub accumulate: bool,
    /// Lets `gemm` split the product over rayon's threads (for one large product; the
    /// attention kernel runs one single-threaded product per task instead).
    pub parallel: bool,
}

impl Product {
    /// `dst = scale a b` on the calling thread.
    pub fn scaled(scale: f32) -> Self {
        Product {
            scale,
            accumulate: false,
            parallel: false,
        }
    }
}

/// `dst[m x n] (row stride dst_rs) (+)= scale a[m x k] b[k x n]`.
///
/// # Safety
/// The operands must be valid for reads and `dst` for writes (and reads when accumulating) over
/// the given sizes and strides; nothing else may write `dst`'s elements meanwhile.
pub unsafe fn product(
    (m, n, k): (usize, usize, usize),
    dst: *mut f32,
    dst_rs: usize,
    a: Strided,
    b: Strided,
    how: Product,
) {
    let parallelism = if how.parallel {
        gemm::Parallelism::Rayon(0)
    } else {
        gemm::Parallelism::None
    };
    // SAFETY: forwarded from the caller. Without `accumulate`, `read_dst` is false and `dst`
    // may be uninitialised.
    unsafe {
        gemm::gemm(
            m,
            n,
            k,
            dst,
            1,
            dst_rs as isize,
            how.accumulate,
            a.ptr,
            a.cs,
            a.rs,
            b.ptr,
            b.cs,
            b.rs,
            1.0,
            how.scale,
            false,
            false,
            false,
            parallelism,
        );
    }
}

/// A pointer that rayon tasks share, each writing its own disjoint block of the buffer.
#[derive(Debug, Clone, Copy)]
pub struct SharedOut(pub *mut f32);
// SAFETY: the users' tasks each write a block no other task touches, and the buffer outlives the
// parallel loop (see the call sites).
unsafe impl Send for SharedOut {}
unsafe impl Sync for SharedOut {}

impl SharedOut {
    /// The pointer `offset` elements on (a method, so that closures capture the `Sync`
    /// wrapper, not its field).
    pub fn at(self, offset: usize) -> *mut f32 {
        self.0.wrapping_add(offset)
    }
}

/// A `len`-element buffer that the caller fills completely before reading it.
pub fn uninit(len: usize) -> Vec<f32> {
    Vec::with_capacity(len)
}

/// Marks an [`uninit`] buffer as filled.
///
/// # Safety
/// Every one of its `len` elements must have been written.
pub unsafe fn filled(mut v: Vec<f32>, len: usize) -> Vec<f32> {
    assert!(v.capacity() >= len, "buffer smaller than its contents");
    // SAFETY: the capacity holds `len` and the caller wrote every element.
    unsafe { v.set_len(len) };
    v
}
