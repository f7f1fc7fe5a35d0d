//! Turning the reader's arena into a [`Value`] tree, with a depth limit (which also stops
//! self-referencing values) and a size budget (which stops exponential expansion of shared
//! references). Entries reached exactly once are moved into the tree; shared ones are copied.

use super::{Heap, MAX_DEPTH, Node, R, fail};
use crate::pickle::error::PickleErrorKind as K;
use crate::pickle::value::Value;

pub(super) struct Tree<'h> {
    heap: &'h mut [Heap],
    /// How many references to each entry the value reachable from the root holds.
    refs: Vec<u32>,
    /// What is left to spend: one unit per value plus one per 16 bytes of payload.
    budget: usize,
}

/// Calls `f` on each node an entry refers to.
fn for_children(h: &Heap, mut f: impl FnMut(Node)) {
    match h {
        Heap::Tuple(v) | Heap::List(v) => v.iter().copied().for_each(f),
        Heap::Dict(d) => d.iter().for_each(|&(k, v)| {
            f(k);
            f(v);
        }),
        Heap::Object { state, .. } => state.iter().for_each(|a| f(a.1)),
        _ => {}
    }
}

impl<'h> Tree<'h> {
    /// Counts the references within the value reachable from `root` (without recursion).
    pub(super) fn new(heap: &'h mut [Heap], root: Node, budget: usize) -> Self {
        let mut refs = vec![0u32; heap.len()];
        let mut seen = vec![false; heap.len()];
        let mut todo = Vec::new();
        let mut visit = |n: Node, todo: &mut Vec<usize>| {
            if let Node::Ref(i) = n
                && i < refs.len()
            {
                refs[i] = refs[i].saturating_add(1);
                if !seen[i] {
                    seen[i] = true;
                    todo.push(i);
                }
            }
        };
        visit(root, &mut todo);
        while let Some(i) = todo.pop() {
            let mut found = Vec::new();
            for_children(&heap[i], |c| visit(c, &mut found));
            todo.append(&mut found);
        }
        Self { heap, refs, budget }
    }

    fn charge(&mut self, payload: usize) -> R<()> {
        match self.budget.checked_sub(1 + payload / 16) {
            Some(left) => {
                self.budget = left;
                Ok(())
            }
            None => fail(
                K::TooLarge,
                "the value expands to far more than the pickle's size (shared references)",
            ),
        }
    }

    /// The value of `root`, built without recursion: a stack of half-built containers.
    pub(super) fn build(mut self, root: Node) -> R<Value> {
        let mut frames: Vec<Frame> = Vec::new();
        let mut next = Some((root, true));
        loop {
            if let Some((n, owned)) = next.take() {
                match self.start(n, owned)? {
                    Start::Done(v) => match frames.last_mut() {
                        None => return Ok(v),
                        Some(top) => top.accept(v),
                    },
                    Start::Frame(f) if frames.len() < MAX_DEPTH => frames.push(f),
                    Start::Frame(_) => {
                        return fail(
                            K::TooDeep,
                            format!("nested deeper than {MAX_DEPTH} levels (or contains itself)"),
                        );
                    }
                }
            }
            // The next child of the innermost unfinished container, finishing full ones.
            while next.is_none() {
                let Some(top) = frames.last_mut() else {
                    return fail(K::Invalid, "value tree ended early");
                };
                next = top.next_child();
                if next.is_none() {
                    let done = frames.pop().map(Frame::finish);
                    match (frames.last_mut(), done) {
                        (Some(top), Some(v)) => top.accept(v),
                        (None, Some(v)) => return Ok(v),
                        (_, None) => return fail(K::Invalid, "value tree ended early"),
                    }
                }
            }
        }
    }

    /// Node `n` as a finished value (scalars, strings, arrays...) or an empty container.
    fn start(&mut self, n: Node, owned: bool) -> R<Start> {
        let Node::Ref(i) = n else {
            return self.scalar(n).map(Start::Done);
        };
        let (heap, owned) = self.take(i, owned)?;
        let frame = match heap {
            Heap::Tuple(items) => self.seq(items, true, owned)?,
            Heap::List(items) => self.seq(items, false, owned)?,
            Heap::Dict(items) => {
                self.charge(items.len())?;
                Frame::Dict {
                    out: Vec::with_capacity(items.len()),
                    items: items.into_iter(),
                    value: None,
                    key: None,
                    owned,
                }
            }
            Heap::Object {
                module,
                name,
                state,
                ..
            } => {
                let keys: usize = state.iter().map(|(k, _)| k.len()).sum();
                self.charge(module.len() + name.len() + keys)?;
                Frame::Object {
                    module,
                    name,
                    out: Vec::with_capacity(state.len()),
                    attrs: state.into_iter(),
                    key: String::new(),
                    owned,
                }
            }
            leaf => return self.leaf(leaf).map(Start::Done),
        };
        Ok(Start::Frame(frame))
    }

    fn seq(&mut self, items: Vec<Node>, tuple: bool, owned: bool) -> R<Frame> {
        self.charge(items.len())?;
        Ok(Frame::Seq {
            tuple,
            out: Vec::with_capacity(items.len()),
            items: items.into_iter(),
            owned,
        })
    }

    /// Entry `i`, moved out when `owned` and nothing else refers to it, else copied; and
    /// whether it was moved.
    #[inline(never)]
    fn take(&mut self, i: usize, owned: bool) -> R<(Heap, bool)> {
        let Some(&refs) = self.refs.get(i) else {
            return fail(K::Invalid, "dangling reference");
        };
        let owned = owned && refs == 1;
        let heap = if owned {
            std::mem::replace(&mut self.heap[i], Heap::Moved)
        } else {
            self.heap[i].clone()
        };
        Ok((heap, owned))
    }

    #[inline(never)]
    fn scalar(&mut self, n: Node) -> R<Value> {
        self.charge(0)?;
        Ok(match n {
            Node::None => Value::None,
            Node::Bool(b) => Value::Bool(b),
            Node::Int(i) => Value::Int(i),
            Node::Float(f) => Value::Float(f),
            Node::Ref(_) => return fail(K::Invalid, "reference where a scalar was expected"),
        })
    }

    /// Entries without children.
    #[inline(never)]
    fn leaf(&mut self, heap: Heap) -> R<Value> {
        Ok(match heap {
            Heap::Str(s) => {
                self.charge(s.len())?;
                Value::Str(s)
            }
            Heap::Bytes(b) => {
                self.charge(b.len())?;
                Value::Bytes(b)
            }
            Heap::Global { module, name } => {
                self.charge(module.len() + name.len())?;
                Value::Global { module, name }
            }
            Heap::DType(spec) => {
                self.charge(spec.descr.len())?;
                let order = char::from(spec.byteorder).to_string();
                Value::object(
                    "numpy",
                    "dtype",
                    vec![
                        ("descr".to_owned(), Value::Str(spec.descr)),
                        ("byteorder".to_owned(), Value::Str(order)),
                    ],
                )
            }
            Heap::PendingArray(at) => {
                return fail(
                    K::Invalid,
                    format!("the array made at byte {at} never got its BUILD state"),
                );
            }
            Heap::Array(a) => {
                self.charge(a.bytes().len())?;
                Value::Array(a)
            }
            Heap::Moved => return fail(K::Invalid, "value visited after it was moved"),
            Heap::Tuple(_) | Heap::List(_) | Heap::Dict(_) | Heap::Object { .. } => {
                return fail(K::Invalid, "container where a leaf was expected");
            }
        })
    }
}

/// What [`Tree::start`] made of a node.
enum Start {
    Done(Value),
    Frame(Frame),
}

/// A container whose children are being converted.
enum Frame {
    Seq {
        tuple: bool,
        items: std::vec::IntoIter<Node>,
        out: Vec<Value>,
        owned: bool,
    },
    Dict {
        items: std::vec::IntoIter<(Node, Node)>,
        /// The value of the pair whose key is being converted.
        value: Option<Node>,
        key: Option<Value>,
        out: Vec<(Value, Value)>,
        owned: bool,
    },
    Object {
        module: String,
        name: String,
        attrs: std::vec::IntoIter<(String, Node)>,
        key: String,
        out: Vec<(String, Value)>,
        owned: bool,
    },
}

impl Frame {
    /// The next child to convert (and whether it may be moved), `None` when all are done.
    fn next_child(&mut self) -> Option<(Node, bool)> {
        match self {
            Frame::Seq { items, owned, .. } => items.next().map(|n| (n, *owned)),
            Frame::Dict {
                items,
                value,
                owned,
                ..
            } => match value.take() {
                Some(v) => Some((v, *owned)),
                None => items.next().map(|(k, v)| {
                    *value = Some(v);
                    (k, *owned)
                }),
            },
            Frame::Object {
                attrs, key, owned, ..
            } => attrs.next().map(|(k, v)| {
                *key = k;
                (v, *owned)
            }),
        }
    }

    /// Takes the converted child that [`Frame::next_child`] asked for.
    fn accept(&mut self, v: Value) {
        match self {
            Frame::Seq { out, .. } => out.push(v),
            Frame::Dict { key, out, .. } => match key.take() {
                Some(k) => out.push((k, v)),
                None => *key = Some(v),
            },
            Frame::Object { key, out, .. } => out.push((std::mem::take(key), v)),
        }
    }

    fn finish(self) -> Value {
        match self {
            Frame::Seq {
                tuple: true, out, ..
            } => Value::Tuple(out),
            Frame::Seq { out, .. } => Value::List(out),
            Frame::Dict { out, .. } => Value::Dict(out),
            Frame::Object {
                module, name, out, ..
            } => Value::Object {
                module,
                name,
                state: out,
            },
        }
    }
}
