//! The pickle reader: a stack machine over protocols 2-5 that builds values in a flat arena
//! (so shared and self-referencing objects, memo references and deep structures cost no
//! recursion while reading), then turns the result into a [`Value`] tree with a depth limit and a
//! size budget. Every failure is a [`PickleError`] with the offset and opcode; nothing panics and
//! no allocation is sized by a length read from the input beyond the input itself.

use std::collections::HashMap;

use super::error::{PickleError, PickleErrorKind as K};
use super::numpy::DTypeSpec;
use super::value::{NdArray, Value};

mod call;
mod ops;
mod tree;

/// The deepest nesting [`read_pickle`] accepts.
pub const MAX_DEPTH: usize = 1000;

type R<T> = Result<T, PickleError>;

fn fail<T>(kind: K, detail: impl Into<String>) -> R<T> {
    Err(PickleError::new(kind, detail))
}

/// A stack item: scalars inline, everything else an index into the arena.
#[derive(Debug, Clone, Copy)]
enum Node {
    None,
    Bool(bool),
    Int(i64),
    Float(f64),
    Ref(usize),
}

/// Arena entries: the values that can be shared or mutated after creation.
#[derive(Clone)]
enum Heap {
    Str(String),
    Bytes(Vec<u8>),
    Tuple(Vec<Node>),
    List(Vec<Node>),
    Dict(Vec<(Node, Node)>),
    Global {
        module: String,
        name: String,
    },
    Object {
        module: String,
        name: String,
        state: Vec<(String, Node)>,
        /// Where each key of `state` is, once an update had to look keys up.
        index: Option<HashMap<String, usize>>,
    },
    DType(DTypeSpec),
    /// An array made by `_reconstruct` (at this offset) that `BUILD` has not filled yet.
    PendingArray(usize),
    Array(NdArray),
    /// Moved into the result tree.
    Moved,
}

impl Heap {
    fn kind(&self) -> &'static str {
        match self {
            Heap::Str(_) => "str",
            Heap::Bytes(_) => "bytes",
            Heap::Tuple(_) => "tuple",
            Heap::List(_) => "list",
            Heap::Dict(_) => "dict",
            Heap::Global { .. } => "global",
            Heap::Object { .. } => "object",
            Heap::DType(_) => "dtype",
            Heap::PendingArray(_) | Heap::Array(_) => "ndarray",
            Heap::Moved => "moved value",
        }
    }
}

/// Decodes a pickle (protocols 2 to 5; the binary subset of 0 and 1 mostly works too).
///
/// NumPy arrays (`_reconstruct` + `BUILD`, `_frombuffer`, NumPy scalars) become
/// [`Value::Array`] in little-endian C order; instances of other classes become
/// [`Value::Object`] with their `__dict__`. Shared references are copied into the tree; the
/// expanded tree may be at most about eight times the input's size, and [`MAX_DEPTH`] deep.
pub fn read_pickle(bytes: &[u8]) -> Result<Value, PickleError> {
    let mut m = Machine {
        data: bytes,
        pos: 0,
        stack: Vec::new(),
        marks: Vec::new(),
        memo: Memo::default(),
        heap: Vec::new(),
    };
    let (root, stop_at) = m.run()?;
    let budget = bytes.len().saturating_mul(8).saturating_add(1 << 16);
    tree::Tree::new(&mut m.heap, root, budget)
        .build(root)
        .map_err(|e| e.at(stop_at, Some(super::op::STOP)))
}

/// The memo: a dense table for the sequential indices pickles use (never longer than the input
/// read so far), a map for anything else.
#[derive(Default)]
struct Memo {
    /// Slot values; `Node::None` where `filled` is false.
    dense: Vec<Node>,
    filled: Vec<bool>,
    sparse: HashMap<u32, Node>,
    /// Slots written, which `MEMOIZE` uses as its index (like CPython's `len(memo)`).
    count: usize,
}

impl Memo {
    fn get(&self, idx: u32) -> Option<Node> {
        match usize::try_from(idx) {
            Ok(i) if self.filled.get(i) == Some(&true) => Some(self.dense[i]),
            _ => self.sparse.get(&idx).copied(),
        }
    }

    fn put(&mut self, idx: u32, n: Node, pos: usize) {
        let fresh = match usize::try_from(idx) {
            Ok(i) if i <= pos => {
                if i >= self.dense.len() {
                    self.dense.resize(i + 1, Node::None);
                    self.filled.resize(i + 1, false);
                }
                self.dense[i] = n;
                !std::mem::replace(&mut self.filled[i], true)
            }
            _ => self.sparse.insert(idx, n).is_none(),
        };
        self.count += usize::from(fresh);
    }
}

struct Machine<'a> {
    data: &'a [u8],
    pos: usize,
    stack: Vec<Node>,
    marks: Vec<usize>,
    memo: Memo,
    heap: Vec<Heap>,
}

impl<'a> Machine<'a> {
    fn run(&mut self) -> R<(Node, usize)> {
        loop {
            let start = self.pos;
            let Some(&op) = self.data.get(start) else {
                return Err(
                    PickleError::new(K::Truncated, "input ended before STOP").at(start, None)
                );
            };
            self.pos += 1;
            match self.step(op, start) {
                Ok(Some(root)) => return Ok((root, start)),
                Ok(None) => {}
                Err(e) => return Err(e.at(start, Some(op))),
            }
        }
    }

    fn take(&mut self, n: usize) -> R<&'a [u8]> {
        let end = self.pos.checked_add(n).filter(|&e| e <= self.data.len());
        let Some(end) = end else {
            return fail(
                K::Truncated,
                format!("needs {n} bytes, {} left", self.data.len() - self.pos),
            );
        };
        let s = &self.data[self.pos..end];
        self.pos = end;
        Ok(s)
    }

    fn arr<const N: usize>(&mut self) -> R<[u8; N]> {
        let mut b = [0u8; N];
        b.copy_from_slice(self.take(N)?);
        Ok(b)
    }

    /// Reads a little-endian length of `N` bytes (1, 4 or 8) and then that many bytes.
    fn counted<const N: usize>(&mut self) -> R<&'a [u8]> {
        let mut b = [0u8; 8];
        b[..N].copy_from_slice(&self.arr::<N>()?);
        let n = u64::from_le_bytes(b);
        let left = self.data.len() - self.pos;
        match usize::try_from(n) {
            Ok(n) if n <= left => self.take(n),
            _ => fail(K::Truncated, format!("length {n} but {left} bytes left")),
        }
    }

    fn line(&mut self) -> R<&'a str> {
        let rest = &self.data[self.pos..];
        let Some(n) = rest.iter().position(|&b| b == b'\n') else {
            return fail(K::Truncated, "no newline after GLOBAL name");
        };
        self.pos += n + 1;
        std::str::from_utf8(&rest[..n]).or_else(|_| fail(K::Invalid, "GLOBAL name is not UTF-8"))
    }

    fn alloc(&mut self, h: Heap) -> Node {
        self.heap.push(h);
        Node::Ref(self.heap.len() - 1)
    }

    fn push_heap(&mut self, h: Heap) {
        let n = self.alloc(h);
        self.stack.push(n);
    }

    fn floor(&self) -> usize {
        self.marks.last().copied().unwrap_or(0)
    }

    fn pop(&mut self) -> R<Node> {
        if self.stack.len() <= self.floor() {
            return fail(
                K::StackUnderflow,
                "pop from an empty stack (or past a MARK)",
            );
        }
        self.stack
            .pop()
            .ok_or_else(|| PickleError::new(K::StackUnderflow, "empty stack"))
    }

    fn top(&self) -> R<Node> {
        match self.stack.last() {
            Some(&n) if self.stack.len() > self.floor() => Ok(n),
            _ => fail(K::StackUnderflow, "no value on the stack"),
        }
    }

    fn pop_mark(&mut self) -> R<Vec<Node>> {
        let Some(m) = self.marks.pop() else {
            return fail(K::StackUnderflow, "no MARK on the stack");
        };
        Ok(self.stack.split_off(m.min(self.stack.len())))
    }

    fn heap_at(&self, n: Node) -> Option<&Heap> {
        match n {
            Node::Ref(i) => self.heap.get(i),
            _ => None,
        }
    }

    fn heap_mut(&mut self, n: Node, want: &str) -> R<&mut Heap> {
        match n {
            Node::Ref(i) if i < self.heap.len() => Ok(&mut self.heap[i]),
            _ => fail(K::Invalid, format!("expected a {want}, got a scalar")),
        }
    }

    fn str_of(&self, n: Node) -> Option<&str> {
        match self.heap_at(n) {
            Some(Heap::Str(s)) => Some(s),
            _ => None,
        }
    }

    fn tuple_of(&self, n: Node, what: &str) -> R<Vec<Node>> {
        match self.heap_at(n) {
            Some(Heap::Tuple(t)) => Ok(t.clone()),
            other => fail(
                K::Invalid,
                format!("{what} must be a tuple, got {}", kind_of(n, other)),
            ),
        }
    }

    fn memo_get(&mut self, idx: u32) -> R<()> {
        let n = self
            .memo
            .get(idx)
            .ok_or_else(|| PickleError::new(K::MemoMiss, format!("memo slot {idx} is empty")))?;
        self.stack.push(n);
        Ok(())
    }

    fn memo_put(&mut self, idx: u32) -> R<()> {
        let top = self.top()?;
        self.memo.put(idx, top, self.pos);
        Ok(())
    }

    fn extend_list(&mut self, target: Node, items: Vec<Node>) -> R<()> {
        match self.heap_mut(target, "list")? {
            Heap::List(l) => {
                l.extend(items);
                Ok(())
            }
            other => fail(K::Invalid, format!("APPEND(S) to a {}", other.kind())),
        }
    }

    fn set_items(&mut self, target: Node, items: Vec<Node>) -> R<()> {
        if !items.len().is_multiple_of(2) {
            return fail(K::Invalid, "odd number of items for key/value pairs");
        }
        match self.heap_mut(target, "dict")? {
            Heap::Dict(d) => {
                d.extend(items.chunks_exact(2).map(|kv| (kv[0], kv[1])));
                Ok(())
            }
            other => fail(K::Invalid, format!("SETITEM(S) on a {}", other.kind())),
        }
    }

    fn string(&mut self, raw: &[u8]) -> R<()> {
        let s = std::str::from_utf8(raw).or_else(|_| fail(K::Invalid, "string is not UTF-8"))?;
        self.push_heap(Heap::Str(s.to_owned()));
        Ok(())
    }
}

/// A short description of a node for error messages.
fn kind_of(n: Node, heap: Option<&Heap>) -> &'static str {
    match (n, heap) {
        (Node::None, _) => "None",
        (Node::Bool(_), _) => "bool",
        (Node::Int(_), _) => "int",
        (Node::Float(_), _) => "float",
        (Node::Ref(_), Some(h)) => h.kind(),
        (Node::Ref(_), None) => "dangling reference",
    }
}
