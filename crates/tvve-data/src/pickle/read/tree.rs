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

    /// The value of `n`. `owned`: the parent was moved, so an entry it alone refers to is
    /// visited only this once and can be moved too.
    ///
    /// This is the recursion (through [`Tree::items`], [`Tree::dict`] and [`Tree::object`]), so
    /// it keeps its frames small; leaves are converted out of line.
    pub(super) fn value(&mut self, n: Node, depth: usize, owned: bool) -> R<Value> {
        if depth > MAX_DEPTH {
            return too_deep();
        }
        let Node::Ref(i) = n else {
            return self.scalar(n);
        };
        let (heap, owned) = self.take(i, owned)?;
        match heap {
            Heap::Tuple(t) => self.items(&t, depth, owned).map(Value::Tuple),
            Heap::List(l) => self.items(&l, depth, owned).map(Value::List),
            Heap::Dict(d) => self.dict(&d, depth, owned),
            Heap::Object {
                module,
                name,
                state,
                ..
            } => self.object(module, name, state, depth, owned),
            leaf => self.leaf(leaf),
        }
    }

    fn items(&mut self, items: &[Node], depth: usize, owned: bool) -> R<Vec<Value>> {
        self.charge(items.len())?;
        let mut out = Vec::with_capacity(items.len());
        for &n in items {
            out.push(self.value(n, depth + 1, owned)?);
        }
        Ok(out)
    }

    fn dict(&mut self, d: &[(Node, Node)], depth: usize, owned: bool) -> R<Value> {
        self.charge(d.len())?;
        let mut pairs = Vec::with_capacity(d.len());
        for &(k, v) in d {
            let k = self.value(k, depth + 1, owned)?;
            pairs.push((k, self.value(v, depth + 1, owned)?));
        }
        Ok(Value::Dict(pairs))
    }

    fn object(
        &mut self,
        module: String,
        name: String,
        state: Vec<(String, Node)>,
        depth: usize,
        owned: bool,
    ) -> R<Value> {
        self.charge(module.len() + name.len())?;
        let mut attrs = Vec::with_capacity(state.len());
        for (k, v) in state {
            self.charge(k.len())?;
            attrs.push((k, self.value(v, depth + 1, owned)?));
        }
        Ok(Value::Object {
            module,
            name,
            state: attrs,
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

#[cold]
#[inline(never)]
fn too_deep() -> R<Value> {
    fail(
        K::TooDeep,
        format!("nested deeper than {MAX_DEPTH} levels (or contains itself)"),
    )
}
