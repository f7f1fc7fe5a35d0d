//! The pickle writer: protocol 3, as CPython's `pickle.dumps(..., protocol=3)` would write it
//! but without memoization (every value is written in full, which `pickle.loads` accepts).
//! Arrays are written the way NumPy pickles them (`_reconstruct` + `BUILD`), under the
//! `numpy.core` spelling that both NumPy 1 and NumPy 2 load.

use super::op::*;
use super::value::{DType, NdArray, Value};

/// How many items go in one `APPENDS`/`SETITEMS` batch (CPython's `_BATCHSIZE`).
const BATCH: usize = 1000;

/// Encodes `value` as a protocol-3 pickle that Python's `pickle.loads` reads back.
///
/// [`Value::Object`] becomes an instance made by `cls.__new__(cls)` whose `__dict__` is updated
/// from its state; [`Value::Array`] becomes a NumPy array; [`Value::Global`] a reference to the
/// class or function. Module and attribute names must not contain newlines.
///
/// # Panics
///
/// If a string, bytes or array buffer is 4 GiB or larger, which protocol 3 cannot represent.
pub fn write_pickle(value: &Value) -> Vec<u8> {
    let mut w = Writer { out: Vec::new() };
    w.out.extend_from_slice(&[PROTO, 3]);
    w.value(value);
    w.out.push(STOP);
    w.out
}

struct Writer {
    out: Vec<u8>,
}

fn len32(n: usize) -> [u8; 4] {
    u32::try_from(n)
        .expect("protocol 3 cannot store 4 GiB or more in one item")
        .to_le_bytes()
}

impl Writer {
    fn value(&mut self, v: &Value) {
        match v {
            Value::None => self.out.push(NONE),
            Value::Bool(b) => self.out.push(if *b { NEWTRUE } else { NEWFALSE }),
            Value::Int(i) => self.int(*i),
            Value::Float(f) => {
                self.out.push(BINFLOAT);
                self.out.extend_from_slice(&f.to_be_bytes());
            }
            Value::Str(s) => self.str(s),
            Value::Bytes(b) => self.bytes(b),
            Value::List(items) => {
                self.out.push(EMPTY_LIST);
                for chunk in items.chunks(BATCH) {
                    self.out.push(MARK);
                    chunk.iter().for_each(|x| self.value(x));
                    self.out.push(APPENDS);
                }
            }
            Value::Tuple(items) => self.tuple(items.len(), |w| {
                items.iter().for_each(|x| w.value(x));
            }),
            Value::Dict(pairs) => {
                self.out.push(EMPTY_DICT);
                self.set_items(pairs.iter().map(|(k, v)| (k, v)), |w, k| w.value(k));
            }
            Value::Array(a) => self.array(a),
            Value::Object {
                module,
                name,
                state,
            } => {
                self.global(module, name);
                self.out.extend_from_slice(&[EMPTY_TUPLE, NEWOBJ]);
                if !state.is_empty() {
                    self.out.push(EMPTY_DICT);
                    self.set_items(state.iter().map(|(k, v)| (k, v)), |w, k| w.str(k));
                    self.out.push(BUILD);
                }
            }
            Value::Global { module, name } => self.global(module, name),
        }
    }

    fn set_items<'v, K: 'v + ?Sized>(
        &mut self,
        pairs: impl ExactSizeIterator<Item = (&'v K, &'v Value)>,
        key: impl Fn(&mut Self, &K),
    ) {
        let mut in_batch = 0;
        for (k, v) in pairs {
            if in_batch == 0 {
                self.out.push(MARK);
            }
            key(self, k);
            self.value(v);
            in_batch += 1;
            if in_batch == BATCH {
                self.out.push(SETITEMS);
                in_batch = 0;
            }
        }
        if in_batch > 0 {
            self.out.push(SETITEMS);
        }
    }

    fn int(&mut self, i: i64) {
        if let Ok(b) = u8::try_from(i) {
            self.out.extend_from_slice(&[BININT1, b]);
        } else if let Ok(h) = u16::try_from(i) {
            self.out.push(BININT2);
            self.out.extend_from_slice(&h.to_le_bytes());
        } else if let Ok(w) = i32::try_from(i) {
            self.out.push(BININT);
            self.out.extend_from_slice(&w.to_le_bytes());
        } else {
            // Shortest two's complement that keeps the sign (CPython's encode_long).
            let bytes = i.to_le_bytes();
            let mut n = 8;
            while n > 1 {
                let (top, next) = (bytes[n - 1], bytes[n - 2]);
                let redundant = (top == 0 && next & 0x80 == 0) || (top == 0xff && next & 0x80 != 0);
                if !redundant {
                    break;
                }
                n -= 1;
            }
            self.out.extend_from_slice(&[LONG1, n as u8]);
            self.out.extend_from_slice(&bytes[..n]);
        }
    }

    fn str(&mut self, s: &str) {
        self.out.push(BINUNICODE);
        self.out.extend_from_slice(&len32(s.len()));
        self.out.extend_from_slice(s.as_bytes());
    }

    fn bytes(&mut self, b: &[u8]) {
        if let Ok(n) = u8::try_from(b.len()) {
            self.out.extend_from_slice(&[SHORT_BINBYTES, n]);
        } else {
            self.out.push(BINBYTES);
            self.out.extend_from_slice(&len32(b.len()));
        }
        self.out.extend_from_slice(b);
    }

    fn global(&mut self, module: &str, name: &str) {
        self.out.push(GLOBAL);
        for part in [module, name] {
            self.out.extend_from_slice(part.as_bytes());
            self.out.push(b'\n');
        }
    }

    /// A tuple of `n` items, which `items` writes.
    fn tuple(&mut self, n: usize, items: impl FnOnce(&mut Self)) {
        match n {
            0 => {
                items(self);
                self.out.push(EMPTY_TUPLE);
            }
            1..=3 => {
                items(self);
                self.out.push(TUPLE1 + (n as u8 - 1));
            }
            _ => {
                self.out.push(MARK);
                items(self);
                self.out.push(TUPLE);
            }
        }
    }

    /// `dtype('<code>', False, True)` with its `BUILD` state, as NumPy pickles it.
    fn dtype(&mut self, dtype: DType) {
        self.global("numpy", "dtype");
        self.str(dtype.numpy_str());
        self.out
            .extend_from_slice(&[NEWFALSE, NEWTRUE, TUPLE3, REDUCE]);
        self.tuple(8, |w| {
            w.int(3);
            w.str(if dtype.size() == 1 { "|" } else { "<" });
            w.out.extend_from_slice(&[NONE, NONE, NONE]);
            w.int(-1);
            w.int(-1);
            w.int(0);
        });
        self.out.push(BUILD);
    }

    /// `_reconstruct(ndarray, (0,), b'b')` then `BUILD (1, shape, dtype, False, data)`.
    fn array(&mut self, a: &NdArray) {
        self.global("numpy.core.multiarray", "_reconstruct");
        self.global("numpy", "ndarray");
        self.int(0);
        self.out.push(TUPLE1);
        self.bytes(b"b");
        self.out.extend_from_slice(&[TUPLE3, REDUCE]);
        self.tuple(5, |w| {
            w.int(1);
            w.tuple(a.shape().len(), |w| {
                a.shape().iter().for_each(|&d| w.int(d as i64))
            });
            w.dtype(a.dtype());
            w.out.push(NEWFALSE);
            w.bytes(a.bytes());
        });
        self.out.push(BUILD);
    }
}
