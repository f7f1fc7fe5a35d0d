//! The seeds of the fuzz tests, and where their failures are kept. Each fuzz test first replays
//! every case that failed before (its file under `proptest-regressions/`, committed), then runs
//! its cases from [`FIXED_SEED`] (the same cases on every run, so that a red CI means a change
//! broke something) and again from the day's seed (new cases each day, so that the fuzzing
//! still explores; `.ci/run` prints the seed at the top of its log).
//!
//! The day's seed is the environment variable `TVVE_FUZZ_SEED` (a `u64`), else today's UTC date
//! as the number `YYYYMMDD`. To replay a failure, set the seed its message names:
//! `TVVE_FUZZ_SEED=20261224 cargo test --release --all-features -p tvve-geom --test fuzz_ply`.
//! The failing case's own seed is then appended to the test's regressions file (proptest's
//! format, one `cc <hex>` line with the shrunken case as a comment); commit that file and every
//! later run replays the case first. One file per fuzz test and strategy:
//! `<crate>/proptest-regressions/<test file>/<what>.txt`. A line stays a replay of the same case
//! only while the strategy draws the same values; a case worth keeping beyond that goes into the
//! crate's `tests/corpus/` as bytes.
//!
//! Shared by the fuzz tests of every crate: included by `#[path]`, like `fuzz_support`.

use std::panic::Location;
use std::path::{Path, PathBuf};

use proptest::strategy::Strategy;
use proptest::test_runner::{
    Config, FileFailurePersistence, RngAlgorithm, RngSeed, TestCaseError, TestRunner,
};

/// The seed every run starts with (`tvve` in ASCII).
pub const FIXED_SEED: u64 = 0x7476_7665;

/// The environment variable that sets the day's seed.
pub const SEED_VARIABLE: &str = "TVVE_FUZZ_SEED";

/// The date `days` days after 1970-01-01 as `YYYYMMDD` (proleptic Gregorian calendar, Howard
/// Hinnant's `civil_from_days`).
pub fn date_number(days: i64) -> u64 {
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    (year * 10_000 + month * 100 + day) as u64
}

/// The day's seed: `TVVE_FUZZ_SEED`, else today's UTC date as `YYYYMMDD`.
pub fn day_seed() -> u64 {
    match std::env::var(SEED_VARIABLE) {
        Ok(v) => v
            .trim()
            .parse()
            .unwrap_or_else(|_| panic!("{SEED_VARIABLE}={v:?} is not a u64")),
        Err(_) => {
            let now = std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .expect("the clock is after 1970");
            date_number((now.as_secs() / 86_400) as i64)
        }
    }
}

/// The seeds a fuzz test runs, in order.
pub fn seeds() -> [u64; 2] {
    [FIXED_SEED, day_seed()]
}

/// The regressions file of the strategy `what` of the fuzz test in `test_file`:
/// `proptest-regressions/<test file stem>/<what, as a file name>.txt` in the crate that
/// compiles this.
pub fn regressions_file(test_file: &str, what: &str) -> PathBuf {
    let stem = Path::new(test_file)
        .file_stem()
        .map_or("fuzz".into(), |s| s.to_string_lossy());
    let mut name = String::new();
    for c in what.chars() {
        if c.is_ascii_alphanumeric() {
            name.push(c.to_ascii_lowercase());
        } else if !name.ends_with('_') {
            name.push('_');
        }
    }
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("proptest-regressions")
        .join(&*stem)
        .join(format!("{}.txt", name.trim_matches('_')))
}

/// Runs `check` on `cases` values of `strategy` for each of [`seeds`], after the cases of the
/// caller's regressions file (see [`regressions_file`]); a failure panics with the seed, how
/// to replay it and where its case was saved.
#[track_caller]
pub fn run_seeded<S: Strategy>(
    what: &str,
    cases: u32,
    strategy: &S,
    check: impl Fn(S::Value) -> Result<(), TestCaseError>,
) {
    let test_file = Location::caller().file();
    let regressions = regressions_file(test_file, what);
    let replay = format!(
        "cargo test --release --all-features -p {} --test {}",
        env!("CARGO_PKG_NAME"),
        Path::new(test_file)
            .file_stem()
            .map_or("".into(), |s| s.to_string_lossy())
    );
    run_with_seeds(
        what,
        cases,
        strategy,
        check,
        &seeds(),
        &regressions,
        &replay,
    );
}

/// [`run_seeded`] with explicit seeds and regressions file; `replay` is the command a failure
/// message tells to rerun with the seed.
pub fn run_with_seeds<S: Strategy>(
    what: &str,
    cases: u32,
    strategy: &S,
    check: impl Fn(S::Value) -> Result<(), TestCaseError>,
    seeds: &[u64],
    regressions: &Path,
    replay: &str,
) {
    // proptest keeps the path for the whole run, as a `&'static str`: one short string per run.
    let path: &'static str = Box::leak(regressions.display().to_string().into_boxed_str());
    for &seed in seeds {
        let mut runner = TestRunner::new(Config {
            cases,
            rng_algorithm: RngAlgorithm::ChaCha,
            rng_seed: RngSeed::Fixed(seed),
            failure_persistence: Some(Box::new(FileFailurePersistence::Direct(path))),
            // A shrinking budget of its own: proptest's default is four steps per case, so a
            // replay with no new cases would report the failure unshrunk.
            max_shrink_iters: 1 << 16,
            ..Config::default()
        });
        if let Err(e) = runner.run(strategy, &check) {
            panic!(
                "{what}: failed with seed {seed}: {e}\n\
                 replay: {SEED_VARIABLE}={seed} {replay}\n\
                 the failing case is kept in {path} (appended if it was new): commit that \
                 file, so that every later run replays the case first"
            );
        }
    }
}
