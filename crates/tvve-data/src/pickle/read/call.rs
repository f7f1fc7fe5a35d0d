//! The reader's calls and state updates: `REDUCE`, `NEWOBJ`/`NEWOBJ_EX`/`OBJ` and `BUILD`,
//! which is where NumPy arrays, dtypes and class instances are made.

use std::collections::HashMap;

use super::{Heap, Machine, Node, R, fail, kind_of};
use crate::pickle::error::PickleErrorKind as K;
use crate::pickle::numpy::{DTypeSpec, Known, build_array};
use crate::pickle::value::NdArray;

fn object(module: String, name: String) -> Heap {
    Heap::Object {
        module,
        name,
        state: Vec::new(),
        index: None,
    }
}

impl Machine<'_> {
    fn global_of(&self, n: Node, what: &str) -> R<(Known, String, String)> {
        match self.heap_at(n) {
            Some(Heap::Global { module, name }) => {
                Ok((Known::classify(module, name), module.clone(), name.clone()))
            }
            other => fail(
                K::Invalid,
                format!("{what} must be a global, got a {}", kind_of(n, other)),
            ),
        }
    }

    /// `callable(*args)` for the callables pickles of RLBench data use.
    pub(super) fn reduce(&mut self, callable: Node, args: Node, start: usize) -> R<Node> {
        let (known, module, name) = self.global_of(callable, "REDUCE callable")?;
        let args = self.tuple_of(args, "REDUCE arguments")?;
        let heap = match known {
            Known::Reconstruct | Known::NdArray => Heap::PendingArray(start),
            Known::DType => match args.first().and_then(|&a| self.str_of(a)) {
                Some(descr) => Heap::DType(DTypeSpec::new(descr)),
                None => return fail(K::Invalid, "numpy.dtype needs a type string"),
            },
            Known::FromBuffer => Heap::Array(self.frombuffer(&args)?),
            Known::Scalar => Heap::Array(self.scalar(&args)?),
            Known::CodecsEncode | Known::Bytes => Heap::Bytes(self.bytes_arg(&args)?),
            Known::Set => match args.first() {
                None => Heap::List(Vec::new()),
                Some(&items) => match self.heap_at(items) {
                    Some(Heap::List(v) | Heap::Tuple(v)) => Heap::List(v.clone()),
                    other => {
                        let got = kind_of(items, other);
                        return fail(K::Invalid, format!("set() of a {got}"));
                    }
                },
            },
            Known::Reconstructor => {
                let Some(&cls) = args.first() else {
                    return fail(K::Invalid, "copyreg._reconstructor needs a class");
                };
                let (_, module, name) = self.global_of(cls, "_reconstructor class")?;
                object(module, name)
            }
            Known::Other => object(module, name),
        };
        Ok(self.alloc(heap))
    }

    /// `cls.__new__(cls, ...)`: an empty instance (or an empty array for `ndarray`).
    pub(super) fn new_object(&mut self, cls: Node, start: usize) -> R<Node> {
        let (known, module, name) = self.global_of(cls, "NEWOBJ class")?;
        let heap = match known {
            Known::Reconstruct | Known::NdArray => Heap::PendingArray(start),
            Known::Set => Heap::List(Vec::new()),
            Known::Bytes => Heap::Bytes(Vec::new()),
            _ => object(module, name),
        };
        Ok(self.alloc(heap))
    }

    /// `BUILD`: sets an instance's `__dict__`, fills an array, or sets a dtype's byte order.
    pub(super) fn build(&mut self, target: Node, state: Node) -> R<()> {
        let Node::Ref(idx) = target else {
            let got = kind_of(target, None);
            return fail(K::Invalid, format!("BUILD on a {got}"));
        };
        match self.heap.get(idx) {
            Some(Heap::Object { .. }) => {
                let entries = self.state_entries(state)?;
                if let Some(Heap::Object { state, index, .. }) = self.heap.get_mut(idx) {
                    merge_state(state, index, entries);
                }
            }
            Some(Heap::PendingArray(_)) => {
                let array = self.array_state(state)?;
                self.heap[idx] = Heap::Array(array);
            }
            Some(Heap::DType(_)) => {
                let order = self.dtype_state(state)?;
                if let Some(Heap::DType(spec)) = self.heap.get_mut(idx) {
                    spec.byteorder = order;
                }
            }
            other => {
                let got = kind_of(target, other);
                return fail(K::Invalid, format!("BUILD on a {got}"));
            }
        }
        Ok(())
    }

    /// An instance's new attributes: a dict, `None`, or `(dict_or_None, slotstate)`.
    fn state_entries(&self, state: Node) -> R<Vec<(String, Node)>> {
        let mut out = Vec::new();
        match self.heap_at(state) {
            _ if matches!(state, Node::None) => {}
            Some(Heap::Tuple(t)) if t.len() == 2 => {
                for &part in t {
                    if !matches!(part, Node::None) {
                        self.dict_entries(part, &mut out)?;
                    }
                }
            }
            _ => self.dict_entries(state, &mut out)?,
        }
        Ok(out)
    }

    fn dict_entries(&self, d: Node, out: &mut Vec<(String, Node)>) -> R<()> {
        let Some(Heap::Dict(pairs)) = self.heap_at(d) else {
            let got = kind_of(d, self.heap_at(d));
            return fail(
                K::Invalid,
                format!("instance state must be a dict, got a {got}"),
            );
        };
        for &(k, v) in pairs {
            let Some(key) = self.str_of(k) else {
                let got = kind_of(k, self.heap_at(k));
                return fail(
                    K::Invalid,
                    format!("attribute name must be a str, got a {got}"),
                );
            };
            out.push((key.to_owned(), v));
        }
        Ok(())
    }

    /// A dtype's `__setstate__` tuple `(version, byteorder, ...)`: the byte order.
    fn dtype_state(&self, state: Node) -> R<u8> {
        let items = self.tuple_of(state, "dtype state")?;
        match items
            .get(1)
            .and_then(|&n| self.str_of(n))
            .map(str::as_bytes)
        {
            Some(&[b @ (b'<' | b'>' | b'|' | b'=')]) => Ok(b),
            _ => fail(
                K::Invalid,
                "dtype state needs a byte order '<', '>', '|' or '='",
            ),
        }
    }

    fn dtype_of(&self, n: Node) -> R<&DTypeSpec> {
        match self.heap_at(n) {
            Some(Heap::DType(spec)) => Ok(spec),
            other => fail(
                K::Invalid,
                format!("expected a numpy.dtype, got a {}", kind_of(n, other)),
            ),
        }
    }

    fn shape_of(&self, n: Node) -> R<Vec<usize>> {
        let dims = match self.heap_at(n) {
            Some(Heap::Tuple(v) | Heap::List(v)) => v.as_slice(),
            _ => std::slice::from_ref(&n),
        };
        dims.iter()
            .map(|&d| match d {
                Node::Int(i) => usize::try_from(i)
                    .or_else(|_| fail(K::Invalid, format!("negative dimension {i}"))),
                other => fail(
                    K::Invalid,
                    format!("dimension must be an int, got a {}", kind_of(other, None)),
                ),
            })
            .collect()
    }

    /// The raw buffer of an array: bytes (or a latin-1 str, as Python 2 pickles load).
    fn raw_of(&self, n: Node) -> R<std::borrow::Cow<'_, [u8]>> {
        match self.heap_at(n) {
            Some(Heap::Bytes(b)) => Ok(b.as_slice().into()),
            Some(Heap::Str(s)) => Ok(latin1(s)?.into()),
            Some(Heap::List(_)) => fail(K::Unsupported, "object arrays are not supported"),
            other => fail(
                K::Invalid,
                format!("array data must be bytes, got a {}", kind_of(n, other)),
            ),
        }
    }

    /// `ndarray.__setstate__((version, shape, dtype, is_fortran, rawdata))`.
    fn array_state(&self, state: Node) -> R<NdArray> {
        let items = self.tuple_of(state, "array state")?;
        let [shape, dtype, fortran, raw] = match items.as_slice() {
            [_version, rest @ ..] if rest.len() == 4 => [rest[0], rest[1], rest[2], rest[3]],
            [a, b, c, d] => [*a, *b, *c, *d],
            _ => return fail(K::Invalid, format!("array state has {} items", items.len())),
        };
        let fortran = match fortran {
            Node::Bool(b) => b,
            Node::Int(i) => i != 0,
            other => {
                let got = kind_of(other, self.heap_at(other));
                return fail(
                    K::Invalid,
                    format!("is_fortran must be a bool, got a {got}"),
                );
            }
        };
        let spec = self.dtype_of(dtype)?;
        spec.resolve()?;
        build_array(spec, self.shape_of(shape)?, fortran, &self.raw_of(raw)?)
    }

    /// `_frombuffer(buffer, dtype, shape, order)` (NumPy 2 at protocol 5).
    fn frombuffer(&self, args: &[Node]) -> R<NdArray> {
        let &[buf, dtype, shape, order] = args else {
            return fail(K::Invalid, "_frombuffer takes 4 arguments");
        };
        let fortran = match self.str_of(order) {
            Some("C") => false,
            Some("F") => true,
            _ => return fail(K::Invalid, "_frombuffer order must be 'C' or 'F'"),
        };
        let spec = self.dtype_of(dtype)?;
        spec.resolve()?;
        build_array(spec, self.shape_of(shape)?, fortran, &self.raw_of(buf)?)
    }

    /// `scalar(dtype, bytes)`: a NumPy scalar, read as a 0-d array.
    fn scalar(&self, args: &[Node]) -> R<NdArray> {
        let &[dtype, raw] = args else {
            return fail(K::Unsupported, "NumPy object scalars are not supported");
        };
        let spec = self.dtype_of(dtype)?;
        spec.resolve()?;
        build_array(spec, Vec::new(), false, &self.raw_of(raw)?)
    }

    /// The bytes made by `_codecs.encode(str, encoding)` or `bytes(...)`/`bytearray(...)`.
    fn bytes_arg(&self, args: &[Node]) -> R<Vec<u8>> {
        match *args {
            [] => Ok(Vec::new()),
            [b] if matches!(self.heap_at(b), Some(Heap::Bytes(_))) => Ok(self.raw_of(b)?.into()),
            [s, enc] => {
                let (Some(s), Some(enc)) = (self.str_of(s), self.str_of(enc)) else {
                    return fail(K::Invalid, "encode needs (str, encoding)");
                };
                match enc.to_ascii_lowercase().replace('_', "-").as_str() {
                    "latin1" | "latin-1" | "iso-8859-1" | "iso8859-1" => latin1(s),
                    "utf-8" | "utf8" => Ok(s.as_bytes().to_vec()),
                    _ => fail(K::Unsupported, format!("encoding {enc:?}")),
                }
            }
            _ => fail(K::Invalid, "unsupported arguments to bytes()"),
        }
    }
}

/// `__dict__.update(entries)`: new keys are appended, existing keys get the new value.
fn merge_state(
    state: &mut Vec<(String, Node)>,
    index: &mut Option<HashMap<String, usize>>,
    entries: Vec<(String, Node)>,
) {
    if entries.is_empty() {
        return;
    }
    // The usual case, one BUILD from a dict into an empty instance: no lookups needed.
    if state.is_empty() && index.is_none() {
        let mut order: Vec<&str> = entries.iter().map(|(k, _)| k.as_str()).collect();
        order.sort_unstable();
        if order.windows(2).all(|w| w[0] != w[1]) {
            *state = entries;
            return;
        }
    }
    let index = index.get_or_insert_with(|| {
        let keys = state.iter().enumerate().map(|(i, (k, _))| (k.clone(), i));
        keys.collect()
    });
    for (k, v) in entries {
        match index.get(&k) {
            Some(&i) => state[i].1 = v,
            None => {
                index.insert(k.clone(), state.len());
                state.push((k, v));
            }
        }
    }
}

fn latin1(s: &str) -> R<Vec<u8>> {
    s.chars()
        .map(|c| u8::try_from(c).or_else(|_| fail(K::Invalid, "character beyond latin-1")))
        .collect()
}
