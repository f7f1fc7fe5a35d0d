//! The seeding of the fuzz tests (`fuzz_support/seeds.rs`, shared by every crate's fuzz
//! tests): the day's seed is the date, a seed draws the same cases on every run, and a failing
//! case is written to the regressions file and replayed from it first, before any new case.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::Mutex;

use proptest::prelude::*;

mod fuzz_support;

use fuzz_support::seeds::{FIXED_SEED, date_number, regressions_file, run_with_seeds, seeds};

#[test]
fn the_day_number_is_the_utc_date() {
    assert_eq!(date_number(0), 19700101);
    assert_eq!(date_number(-1), 19691231);
    assert_eq!(date_number(11_016), 20000229);
    assert_eq!(date_number(19_782), 20240229);
    assert_eq!(date_number(20_811), 20261224);
    assert_eq!(seeds()[0], FIXED_SEED);
}

#[test]
fn regressions_live_beside_the_crate_by_test_and_strategy() {
    let p = regressions_file("crates/tvve-geom/tests/fuzz_ply.rs", "png depth+mask");
    let want = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("proptest-regressions/fuzz_ply/png_depth_mask.txt");
    assert_eq!(p, want);
}

/// The values `check` saw for `seed`, 50 cases of `0..1_000_000`.
fn drawn(seed: u64, dir: &std::path::Path) -> Vec<u32> {
    let seen = Mutex::new(Vec::new());
    run_with_seeds(
        "draw",
        50,
        &(0u32..1_000_000),
        |v| {
            seen.lock().unwrap().push(v);
            Ok(())
        },
        &[seed],
        &dir.join("draw.txt"),
        "replay",
    );
    seen.into_inner().unwrap()
}

#[test]
fn a_seed_draws_the_same_cases_every_run() {
    let dir = fuzz_support::scratch_dir("seeds-draw");
    let a = drawn(FIXED_SEED, &dir);
    assert_eq!(a.len(), 50);
    assert_eq!(a, drawn(FIXED_SEED, &dir));
    assert_ne!(a, drawn(FIXED_SEED + 1, &dir));
    assert!(!dir.join("draw.txt").exists(), "nothing failed");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_failure_is_kept_and_replayed_first() {
    let dir = fuzz_support::scratch_dir("seeds-replay");
    let file = dir.join("sub/fails.txt");
    let fails = |v: u32| {
        prop_assert!(v < 900_000, "{v} is too large");
        Ok(())
    };
    let run = |cases: u32, seed: u64| {
        catch_unwind(AssertUnwindSafe(|| {
            run_with_seeds(
                "fails",
                cases,
                &(0u32..1_000_000),
                fails,
                &[seed],
                &file,
                "cargo test --test x",
            )
        }))
        .map_err(|e| e.downcast::<String>().map(|s| *s).unwrap_or_default())
    };
    // A tenth of the cases fail: the first seed's run finds one, shrinks it to the boundary and
    // names the seed and the replay command.
    let message = run(1000, 7).unwrap_err();
    assert!(message.contains("failed with seed 7"), "{message}");
    assert!(
        message.contains("TVVE_FUZZ_SEED=7 cargo test --test x"),
        "{message}"
    );
    assert!(message.contains("900000"), "{message}");
    let kept = std::fs::read_to_string(&file).unwrap();
    assert_eq!(
        kept.lines().filter(|l| l.starts_with("cc ")).count(),
        1,
        "{kept}"
    );
    // With no new cases at all, the kept one still runs, and fails, from the file.
    let message = run(0, 8).unwrap_err();
    assert!(message.contains("900000"), "{message}");
    // It did not add a line: it was replayed, not found again.
    assert_eq!(std::fs::read_to_string(&file).unwrap(), kept);
    std::fs::remove_dir_all(&dir).unwrap();
}
