//! The opcode loop body: what each pickle opcode does to the stack, memo and arena.

use super::{Heap, Machine, Node, R, fail};
use crate::pickle::error::PickleErrorKind as K;

impl Machine<'_> {
    /// Executes one opcode; `Some(root)` at `STOP`.
    pub(super) fn step(&mut self, op: u8, start: usize) -> R<Option<Node>> {
        use crate::pickle::op::*;
        match op {
            PROTO => {
                let [v] = self.arr()?;
                if v > 5 {
                    return fail(K::Unsupported, format!("pickle protocol {v}"));
                }
            }
            FRAME => {
                self.arr::<8>()?;
            }
            STOP => return self.pop().map(Some),
            MARK => self.marks.push(self.stack.len()),
            POP => {
                if self.stack.len() > self.floor() {
                    self.stack.pop();
                } else {
                    self.pop_mark()?;
                }
            }
            POP_MARK => {
                self.pop_mark()?;
            }
            DUP => {
                let t = self.top()?;
                self.stack.push(t);
            }
            NONE => self.stack.push(Node::None),
            NEWTRUE => self.stack.push(Node::Bool(true)),
            NEWFALSE => self.stack.push(Node::Bool(false)),
            BININT => {
                let v = i32::from_le_bytes(self.arr()?);
                self.stack.push(Node::Int(v.into()));
            }
            BININT1 => {
                let [v] = self.arr()?;
                self.stack.push(Node::Int(v.into()));
            }
            BININT2 => {
                let v = u16::from_le_bytes(self.arr()?);
                self.stack.push(Node::Int(v.into()));
            }
            LONG1 => {
                let raw = self.counted::<1>()?;
                self.stack.push(Node::Int(long_le(raw)?));
            }
            LONG4 => {
                let raw = self.counted::<4>()?;
                self.stack.push(Node::Int(long_le(raw)?));
            }
            BINFLOAT => {
                let v = f64::from_be_bytes(self.arr()?);
                self.stack.push(Node::Float(v));
            }
            SHORT_BINUNICODE => {
                let raw = self.counted::<1>()?;
                self.string(raw)?;
            }
            BINUNICODE => {
                let raw = self.counted::<4>()?;
                self.string(raw)?;
            }
            BINUNICODE8 => {
                let raw = self.counted::<8>()?;
                self.string(raw)?;
            }
            SHORT_BINBYTES | SHORT_BINSTRING => {
                let raw = self.counted::<1>()?;
                self.push_heap(Heap::Bytes(raw.to_vec()));
            }
            BINBYTES | BINSTRING => {
                let raw = self.counted::<4>()?;
                self.push_heap(Heap::Bytes(raw.to_vec()));
            }
            BINBYTES8 | BYTEARRAY8 => {
                let raw = self.counted::<8>()?;
                self.push_heap(Heap::Bytes(raw.to_vec()));
            }
            EMPTY_TUPLE => self.push_heap(Heap::Tuple(Vec::new())),
            EMPTY_LIST | EMPTY_SET => self.push_heap(Heap::List(Vec::new())),
            EMPTY_DICT => self.push_heap(Heap::Dict(Vec::new())),
            TUPLE1..=TUPLE3 => {
                let n = usize::from(op - TUPLE1) + 1;
                if self.stack.len() < self.floor() + n {
                    return fail(K::StackUnderflow, format!("TUPLE{n} needs {n} items"));
                }
                let items = self.stack.split_off(self.stack.len() - n);
                self.push_heap(Heap::Tuple(items));
            }
            TUPLE => {
                let items = self.pop_mark()?;
                self.push_heap(Heap::Tuple(items));
            }
            LIST | FROZENSET => {
                let items = self.pop_mark()?;
                self.push_heap(Heap::List(items));
            }
            DICT => {
                let items = self.pop_mark()?;
                let d = self.alloc(Heap::Dict(Vec::new()));
                self.set_items(d, items)?;
                self.stack.push(d);
            }
            APPEND => {
                let v = self.pop()?;
                let t = self.top()?;
                self.extend_list(t, vec![v])?;
            }
            APPENDS | ADDITEMS => {
                let items = self.pop_mark()?;
                let t = self.top()?;
                self.extend_list(t, items)?;
            }
            SETITEM => {
                let v = self.pop()?;
                let k = self.pop()?;
                let t = self.top()?;
                self.set_items(t, vec![k, v])?;
            }
            SETITEMS => {
                let items = self.pop_mark()?;
                let t = self.top()?;
                self.set_items(t, items)?;
            }
            GLOBAL => {
                let module = self.line()?.to_owned();
                let name = self.line()?.to_owned();
                self.push_heap(Heap::Global { module, name });
            }
            STACK_GLOBAL => {
                let name = self.pop()?;
                let module = self.pop()?;
                let (Some(m), Some(n)) = (self.str_of(module), self.str_of(name)) else {
                    return fail(K::Invalid, "STACK_GLOBAL needs two strings");
                };
                let g = Heap::Global {
                    module: m.to_owned(),
                    name: n.to_owned(),
                };
                self.push_heap(g);
            }
            BINPUT => {
                let [i] = self.arr()?;
                self.memo_put(i.into())?;
            }
            LONG_BINPUT => {
                let i = u32::from_le_bytes(self.arr()?);
                self.memo_put(i)?;
            }
            MEMOIZE => {
                let i = u32::try_from(self.memo.count)
                    .or_else(|_| fail(K::TooLarge, "memo is full"))?;
                self.memo_put(i)?;
            }
            BINGET => {
                let [i] = self.arr()?;
                self.memo_get(i.into())?;
            }
            LONG_BINGET => {
                let i = u32::from_le_bytes(self.arr()?);
                self.memo_get(i)?;
            }
            REDUCE => {
                let args = self.pop()?;
                let callable = self.pop()?;
                let n = self.reduce(callable, args, start)?;
                self.stack.push(n);
            }
            NEWOBJ => {
                let _args = self.pop()?;
                let cls = self.pop()?;
                let n = self.new_object(cls, start)?;
                self.stack.push(n);
            }
            NEWOBJ_EX => {
                let _kwargs = self.pop()?;
                let _args = self.pop()?;
                let cls = self.pop()?;
                let n = self.new_object(cls, start)?;
                self.stack.push(n);
            }
            OBJ => {
                let items = self.pop_mark()?;
                let Some(&cls) = items.first() else {
                    return fail(K::StackUnderflow, "OBJ needs a class after MARK");
                };
                let n = self.new_object(cls, start)?;
                self.stack.push(n);
            }
            BUILD => {
                let state = self.pop()?;
                let target = self.top()?;
                self.build(target, state)?;
            }
            BINPERSID | PERSID => return fail(K::Unsupported, "persistent ids"),
            NEXT_BUFFER | READONLY_BUFFER => {
                return fail(
                    K::Unsupported,
                    "out-of-band buffers (pickle 5 buffer_callback)",
                );
            }
            EXT1 | EXT2 | EXT4 => return fail(K::Unsupported, "extension registry codes"),
            INT | LONG | FLOAT | STRING | UNICODE | GET | PUT | INST => {
                return fail(K::Unsupported, "text (protocol 0) opcode");
            }
            _ => return fail(K::UnknownOpcode, format!("byte 0x{op:02x}")),
        }
        Ok(None)
    }
}

/// A little-endian two's complement integer of any length, if it fits in `i64`.
fn long_le(raw: &[u8]) -> R<i64> {
    let Some(&last) = raw.last() else {
        return Ok(0);
    };
    let fill = if last & 0x80 != 0 { 0xff } else { 0 };
    let mut b = [fill; 8];
    let (low, high) = raw.split_at(raw.len().min(8));
    b[..low.len()].copy_from_slice(low);
    let v = i64::from_le_bytes(b);
    let sign_ok = (v < 0) == (fill == 0xff);
    if high.iter().all(|&x| x == fill) && sign_ok {
        Ok(v)
    } else {
        fail(K::Unsupported, "integer does not fit in 64 bits")
    }
}
