//! Shared pieces of `fuzz_parsers.rs` and `fuzz_cache.rs`: the counting global allocator (the
//! largest single allocation of a thread around one parse), outcome counts, the seeded runner
//! (tvve-geom's `fuzz_support/seeds.rs`: a fixed seed, the day's seed, past failures replayed
//! first), the byte mutations, and PNG chunk helpers (CRC-32 and re-encoding small images).

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::{Cell, RefCell};
use std::collections::BTreeMap;

use proptest::prelude::*;

// One copy of the seeding serves the fuzz tests of every crate.
#[path = "../../../tvve-geom/tests/fuzz_support/seeds.rs"]
pub mod seeds;

// ---- the largest single allocation of this thread, measured around one parse ----

struct Counting;

thread_local! {
    static LARGEST: Cell<usize> = const { Cell::new(0) };
}

fn note(size: usize) {
    let _ = LARGEST.try_with(|l| l.set(l.get().max(size)));
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        note(layout.size());
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        note(layout.size());
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        note(new_size);
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static ALLOC: Counting = Counting;

thread_local! {
    /// Outcomes seen, for the summary each fuzz test prints.
    static OUTCOMES: RefCell<BTreeMap<String, usize>> = const { RefCell::new(BTreeMap::new()) };
}

/// Counts an outcome, with numbers replaced by `#` so like errors count together.
pub fn count(outcome: String) {
    let mut key = String::new();
    for c in outcome.chars() {
        let c = if c.is_ascii_digit() { '#' } else { c };
        if !(c == '#' && key.ends_with('#')) {
            key.push(c);
        }
    }
    OUTCOMES.with(|o| *o.borrow_mut().entry(key).or_default() += 1);
}

pub fn summary() -> String {
    OUTCOMES.with(|o| {
        let o = std::mem::take(&mut *o.borrow_mut());
        o.iter()
            .map(|(k, n)| format!("{k}: {n}"))
            .collect::<Vec<_>>()
            .join(", ")
    })
}

/// Runs `check` on `cases` values of `strategy` for each seed of [`seeds::seeds`], after the
/// cases that failed before ([`seeds::run_seeded`]), and prints the outcome summary with the
/// time taken.
#[track_caller]
pub fn run<S: Strategy>(
    what: &str,
    cases: u32,
    strategy: S,
    check: impl Fn(S::Value) -> Result<(), TestCaseError>,
) {
    let started = std::time::Instant::now();
    seeds::run_seeded(what, cases, &strategy, check);
    eprintln!(
        "{what}: {cases} cases for each of seeds {:?} in {:.1?} ({})",
        seeds::seeds(),
        started.elapsed(),
        summary()
    );
}

/// `f`'s result and the largest single allocation it made.
pub fn largest_allocation<T>(f: impl FnOnce() -> T) -> (T, usize) {
    LARGEST.with(|l| l.set(0));
    let out = f();
    (out, LARGEST.with(Cell::get))
}

// ---- mutations ----

#[derive(Debug, Clone)]
pub enum Mutation {
    FlipBit(prop::sample::Index, u8),
    Overwrite(prop::sample::Index, u8),
    Insert(prop::sample::Index, Vec<u8>),
    Delete(prop::sample::Index, usize),
    Truncate(prop::sample::Index),
    /// Four bytes of a huge value (little- or big-endian all the same: mostly 0xff).
    HugeLength(prop::sample::Index, u32),
}

pub fn mutation() -> impl Strategy<Value = Mutation> {
    let huge = prop_oneof![Just(u32::MAX), Just(0x7fff_ffff), 0x1000_0000u32..];
    prop_oneof![
        3 => (any::<prop::sample::Index>(), 0u8..8).prop_map(|(i, b)| Mutation::FlipBit(i, b)),
        2 => (any::<prop::sample::Index>(), any::<u8>()).prop_map(|(i, b)| Mutation::Overwrite(i, b)),
        1 => (any::<prop::sample::Index>(), prop::collection::vec(any::<u8>(), 1..9))
            .prop_map(|(i, b)| Mutation::Insert(i, b)),
        1 => (any::<prop::sample::Index>(), 1usize..16).prop_map(|(i, n)| Mutation::Delete(i, n)),
        1 => any::<prop::sample::Index>().prop_map(Mutation::Truncate),
        2 => (any::<prop::sample::Index>(), huge).prop_map(|(i, v)| Mutation::HugeLength(i, v)),
    ]
}

pub fn apply(bytes: &mut Vec<u8>, m: &Mutation) {
    if bytes.is_empty() {
        return;
    }
    let len = bytes.len();
    match m {
        Mutation::FlipBit(i, b) => bytes[i.index(len)] ^= 1 << b,
        Mutation::Overwrite(i, b) => bytes[i.index(len)] = *b,
        Mutation::Insert(i, ins) => {
            let at = i.index(bytes.len() + 1);
            bytes.splice(at..at, ins.iter().copied());
        }
        Mutation::Delete(i, n) => {
            let at = i.index(bytes.len());
            bytes.drain(at..(at + n).min(bytes.len()));
        }
        Mutation::Truncate(i) => bytes.truncate(i.index(bytes.len())),
        Mutation::HugeLength(i, v) => {
            let at = i.index(bytes.len());
            for (k, b) in v.to_le_bytes().into_iter().enumerate() {
                if let Some(x) = bytes.get_mut(at + k) {
                    *x = b;
                }
            }
        }
    }
}

// ---- PNG chunks ----

/// CRC-32 (ISO 3309, as PNG uses), bitwise.
pub fn crc32(bytes: &[u8]) -> u32 {
    let mut c = !0u32;
    for &b in bytes {
        c ^= u32::from(b);
        for _ in 0..8 {
            c = if c & 1 != 0 {
                0xedb8_8320 ^ (c >> 1)
            } else {
                c >> 1
            };
        }
    }
    !c
}

/// Recomputes the CRC of every whole chunk after the signature.
pub fn repair_crcs(png: &mut [u8]) {
    let mut at = 8;
    while at + 12 <= png.len() {
        let len = u32::from_be_bytes(png[at..at + 4].try_into().unwrap()) as usize;
        let Some(end) = (at + 8).checked_add(len).filter(|&e| e + 4 <= png.len()) else {
            return;
        };
        let crc = crc32(&png[at + 4..end]);
        png[end..end + 4].copy_from_slice(&crc.to_be_bytes());
        at = end + 4;
    }
}

pub fn encode_png(
    w: u32,
    h: u32,
    color: png::ColorType,
    depth: png::BitDepth,
    data: &[u8],
) -> Vec<u8> {
    encode_png_with(w, h, color, depth, data, |_| {})
}

pub fn encode_png_with(
    w: u32,
    h: u32,
    color: png::ColorType,
    depth: png::BitDepth,
    data: &[u8],
    setup: impl FnOnce(&mut png::Encoder<'_, &mut Vec<u8>>),
) -> Vec<u8> {
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, w, h);
        enc.set_color(color);
        enc.set_depth(depth);
        setup(&mut enc);
        let mut writer = enc.write_header().unwrap();
        writer.write_image_data(data).unwrap();
    }
    out
}
