//! Shared pieces of this crate's fuzz tests: the counting global allocator (the largest single
//! allocation of a thread around one parse), the number of cases and a runner printing outcome
//! counts (seeded and replaying past failures as [`seeds`] says), a scratch folder, and the
//! mutations. `tvve-data/tests/fuzz_support` without its PNG helpers, plus the text mutations
//! [`Mutation::Number`] and [`Mutation::DuplicateLine`]. The fuzz tests of tvve-serve,
//! tvve-model and tvve-train include this one file by `#[path]`, so that no test-only crate is
//! needed.

#![allow(dead_code)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::{Cell, RefCell};
use std::collections::BTreeMap;

use proptest::prelude::*;
use proptest::test_runner::TestCaseError;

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

/// `f`'s result and the largest single allocation it made on this thread.
pub fn largest_allocation<T>(f: impl FnOnce() -> T) -> (T, usize) {
    LARGEST.with(|l| l.set(0));
    let out = f();
    (out, LARGEST.with(Cell::get))
}

// ---- cases and outcomes ----

/// Cases per fuzz test: `default`, or the environment variable `TVVE_FUZZ_CASES`.
pub fn cases(default: u32) -> u32 {
    std::env::var("TVVE_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

/// Runs `check` on `cases` values of `strategy` for each seed of [`seeds::seeds`], after the
/// cases that failed before ([`seeds::run_seeded`]: the fixed seed, the day's seed, the
/// regressions file), and prints the outcome summary with the time taken.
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

/// A fresh folder for the files a case writes: in `/dev/shm` where there is one (a file
/// write there costs microseconds; on a busy disk, milliseconds), else in the temp folder.
pub fn scratch_dir(name: &str) -> std::path::PathBuf {
    let shm = std::path::Path::new("/dev/shm");
    let root = if shm.is_dir() {
        shm.to_path_buf()
    } else {
        std::env::temp_dir()
    };
    let dir = root.join(format!("tvve-fuzz-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

thread_local! {
    /// Outcomes seen, for the summary each fuzz test prints.
    static OUTCOMES: RefCell<BTreeMap<String, usize>> = const { RefCell::new(BTreeMap::new()) };
}

/// Counts an outcome, with numbers replaced by `#` so like errors count together (first 60
/// characters).
pub fn count(outcome: &str) {
    let mut key = String::new();
    for c in outcome.chars().take(60) {
        let c = if c.is_ascii_digit() { '#' } else { c };
        if !(c == '#' && key.ends_with('#')) {
            key.push(c);
        }
    }
    OUTCOMES.with(|o| *o.borrow_mut().entry(key).or_default() += 1);
}

fn summary() -> String {
    OUTCOMES.with(|o| {
        let o = std::mem::take(&mut *o.borrow_mut());
        let mut v: Vec<_> = o.into_iter().collect();
        v.sort_by_key(|e| std::cmp::Reverse(e.1));
        v.iter()
            .take(12)
            .map(|(k, n)| format!("{k}: {n}"))
            .collect::<Vec<_>>()
            .join("; ")
    })
}

// ---- mutations ----

/// Numbers a text mutation writes over a number of the input: edges of the integer types,
/// overflows, negatives, non-finite and malformed values.
pub const NUMBERS: [&str; 16] = [
    "0",
    "-1",
    "1",
    "255",
    "65536",
    "4294967295",
    "4294967296",
    "2147483648",
    "18446744073709551615",
    "18446744073709551616",
    "99999999999999999999999",
    "1e400",
    "-1e400",
    "nan",
    "0x10",
    "1.5",
];

#[derive(Debug, Clone)]
pub enum Mutation {
    FlipBit(prop::sample::Index, u8),
    Overwrite(prop::sample::Index, u8),
    Insert(prop::sample::Index, Vec<u8>),
    Delete(prop::sample::Index, usize),
    Truncate(prop::sample::Index),
    /// Four bytes of a huge value (little- or big-endian all the same: mostly 0xff).
    HugeLength(prop::sample::Index, u32),
    /// The first run of digits at or after the index becomes one of [`NUMBERS`].
    Number(prop::sample::Index, prop::sample::Index),
    /// A copy of the line at the first index inserted at the line of the second.
    DuplicateLine(prop::sample::Index, prop::sample::Index),
}

pub fn mutation() -> impl Strategy<Value = Mutation> {
    let huge = prop_oneof![Just(u32::MAX), Just(0x7fff_ffff), 0x1000_0000u32..];
    let i = any::<prop::sample::Index>;
    prop_oneof![
        3 => (i(), 0u8..8).prop_map(|(i, b)| Mutation::FlipBit(i, b)),
        2 => (i(), any::<u8>()).prop_map(|(i, b)| Mutation::Overwrite(i, b)),
        1 => (i(), prop::collection::vec(any::<u8>(), 1..9))
            .prop_map(|(i, b)| Mutation::Insert(i, b)),
        1 => (i(), 1usize..16).prop_map(|(i, n)| Mutation::Delete(i, n)),
        1 => i().prop_map(Mutation::Truncate),
        2 => (i(), huge).prop_map(|(i, v)| Mutation::HugeLength(i, v)),
        3 => (i(), i()).prop_map(|(i, n)| Mutation::Number(i, n)),
        1 => (i(), i()).prop_map(|(a, b)| Mutation::DuplicateLine(a, b)),
    ]
}

/// One to five mutations.
pub fn mutations() -> impl Strategy<Value = Vec<Mutation>> {
    prop::collection::vec(mutation(), 1..6)
}

/// Applies `m` to `bytes`, with indices drawn from `bytes[..limit]` (the whole input when
/// `limit` is `None`), so that a large file's header can be the target.
pub fn apply_within(bytes: &mut Vec<u8>, m: &Mutation, limit: Option<usize>) {
    if bytes.is_empty() {
        return;
    }
    let span = |extra: usize| limit.unwrap_or(usize::MAX).min(bytes.len()).max(1) + extra;
    match m {
        Mutation::FlipBit(i, b) => {
            let at = i.index(span(0));
            bytes[at] ^= 1 << b;
        }
        Mutation::Overwrite(i, b) => {
            let at = i.index(span(0));
            bytes[at] = *b;
        }
        Mutation::Insert(i, ins) => {
            let at = i.index(span(1));
            bytes.splice(at..at, ins.iter().copied());
        }
        Mutation::Delete(i, n) => {
            let at = i.index(span(0));
            bytes.drain(at..(at + n).min(bytes.len()));
        }
        Mutation::Truncate(i) => {
            let at = i.index(span(0));
            bytes.truncate(at);
        }
        Mutation::HugeLength(i, v) => {
            let at = i.index(span(0));
            for (k, b) in v.to_le_bytes().into_iter().enumerate() {
                if let Some(x) = bytes.get_mut(at + k) {
                    *x = b;
                }
            }
        }
        Mutation::Number(i, n) => {
            let from = i.index(span(0));
            let Some(start) = bytes[from..].iter().position(u8::is_ascii_digit) else {
                return;
            };
            let start = from + start;
            let len = bytes[start..]
                .iter()
                .take_while(|b| b.is_ascii_digit() || **b == b'.')
                .count();
            let with = NUMBERS[n.index(NUMBERS.len())].bytes();
            bytes.splice(start..start + len, with);
        }
        Mutation::DuplicateLine(a, b) => {
            let starts: Vec<usize> = std::iter::once(0)
                .chain(
                    bytes
                        .iter()
                        .enumerate()
                        .filter(|(k, c)| **c == b'\n' && *k < span(0))
                        .map(|(k, _)| k + 1),
                )
                .collect();
            let from = starts[a.index(starts.len())];
            let end = bytes[from..]
                .iter()
                .position(|c| *c == b'\n')
                .map_or(bytes.len(), |e| from + e + 1);
            let line = bytes[from..end].to_vec();
            let to = starts[b.index(starts.len())];
            bytes.splice(to..to, line);
        }
    }
}

/// Applies every mutation of `ms`, anywhere in the input.
pub fn apply_all(bytes: &mut Vec<u8>, ms: &[Mutation]) {
    ms.iter().for_each(|m| apply_within(bytes, m, None));
}
