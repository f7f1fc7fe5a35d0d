//! Five of the paper's RLBench tasks: close_jar, reach_and_drag,
//! insert_onto_square_peg, place_cups and put_item_in_drawer. Per task: the scripted expert over
//! 50 seeds with the arm's contacts off and on (the default), doing nothing, the variations and
//! phrasings (each naming the variation's choice), and the number of keyframes PerAct's discovery
//! finds in a recorded demo. Blind options throughout: nothing here needs images.

use std::ops::RangeInclusive;

use tvve_data::demo_keyframes;
use tvve_sim::task::{COLOURS, task_by_name};
use tvve_sim::{Env, EnvOptions, ExpertRun, record_expert};

/// Seeds per task and setting; seed `s` plays variation `s % variations`.
const SEEDS: u64 = 50;
/// Least expert successes out of [`SEEDS`].
const MIN_SUCCESS: usize = 48;

/// What a task's demos look like.
struct Expected {
    name: &'static str,
    /// Keyframes per demo of a variation (contacts off).
    keyframes: fn(usize) -> RangeInclusive<usize>,
    /// Words naming a variation's choice; every phrasing holds at least one (as a word).
    choice: fn(usize) -> Vec<String>,
}

fn colour(v: usize) -> Vec<String> {
    vec![COLOURS[v].0.to_string()]
}

/// close_jar: 7 keyframes. Above the lid; on it, closing, and the stop once closed; lifted; over
/// the named jar; down on its neck turning, opening; the last frame.
const CLOSE_JAR: Expected = Expected {
    name: "close_jar",
    keyframes: |_| 7..=7,
    choice: colour,
};

/// reach_and_drag: 7 keyframes. Above the stick's handle; on it, closing, and the stop; lifted;
/// over the far side of the cube; down to the table; the drag's end (the last frame).
const REACH_AND_DRAG: Expected = Expected {
    name: "reach_and_drag",
    keyframes: |_| 7..=7,
    choice: colour,
};

/// insert_onto_square_peg: 7 or 8 keyframes. Above the ring; on its bar, closing, and the stop;
/// (lifted: within the stop's buffer, not found); over the named spoke; down to its top; open; a
/// stop while the dropped ring settles on the spoke, when it takes long enough; the last frame.
const INSERT_ONTO_SQUARE_PEG: Expected = Expected {
    name: "insert_onto_square_peg",
    keyframes: |_| 7..=8,
    choice: colour,
};

/// place_cups: 8 keyframes per mug (8, 16, 24 for 1, 2, 3 mugs). Per mug: above it; on it,
/// closing, and the stop; (lifted: not found); over the spoke; down on the board; open, and a
/// stop; up again.
const PLACE_CUPS: Expected = Expected {
    name: "place_cups",
    keyframes: |v| 8 * (v + 1)..=8 * (v + 1),
    choice: |v| {
        let n = v + 1;
        let word = ["one", "two", "three"][v];
        vec![n.to_string(), word.to_string()]
    },
};

/// put_item_in_drawer: 15 keyframes. In front of the named drawer's handle; on it, closing, and
/// the stop; pulled out, opening, and the stop; backed off the panel; up and turned to point
/// down; above the block; on it, closing, and the stop; lifted; over the open drawer; down,
/// opening, and the stop (the dropped block comes to rest in the drawer's rigid box within it);
/// up (the last frame).
const PUT_ITEM_IN_DRAWER: Expected = Expected {
    name: "put_item_in_drawer",
    keyframes: |_| 15..=15,
    choice: |v| vec![["bottom", "middle", "top"][v].to_string()],
};

/// The keyframes PerAct's discovery finds in a recorded demo.
fn keyframes(run: &ExpertRun) -> usize {
    demo_keyframes(&run.record.demo).len()
}

/// Every check of one task.
fn check(expected: &Expected) {
    let name = expected.name;
    let task = task_by_name(name).unwrap_or_else(|| panic!("{name} is not registered"));
    let variations = task.variations();
    assert!(variations >= 2, "{name}: {variations} variations");
    for v in 0..variations {
        let phrasings = task.instructions(v);
        let mut distinct = phrasings.clone();
        distinct.sort();
        distinct.dedup();
        assert!(distinct.len() >= 3, "{name} variation {v}: {phrasings:?}");
        let choice = (expected.choice)(v);
        for p in &phrasings {
            let mut words = p.split(|c: char| !c.is_alphanumeric());
            assert!(
                words.any(|w| choice.iter().any(|c| c == w)),
                "{name} variation {v}: {p:?} names none of {choice:?}"
            );
        }
    }
    assert!(
        Env::new(task, 0, variations, EnvOptions::blind()).is_err(),
        "{name}: an unknown variation is an error"
    );
    for arm_contacts in [false, true] {
        let options = EnvOptions {
            arm_contacts,
            ..EnvOptions::blind()
        };
        let mut solved = 0;
        for seed in 0..SEEDS {
            let v = seed as usize % variations;
            let idle = Env::new(task_by_name(name).unwrap(), seed, v, options.clone()).unwrap();
            assert!(
                !idle.success(),
                "{name} seed {seed} (contacts {arm_contacts}): solved without acting"
            );
            match record_expert(task_by_name(name).unwrap(), seed, v, options.clone()) {
                Ok(run) if run.success => {
                    solved += 1;
                    let n = keyframes(&run);
                    let want = (expected.keyframes)(v);
                    assert!(
                        arm_contacts || want.contains(&n),
                        "{name} seed {seed}: {n} keyframes, expected {want:?}"
                    );
                }
                Ok(_) => eprintln!("{name} seed {seed} (contacts {arm_contacts}): expert failed"),
                Err(e) => eprintln!("{name} seed {seed} (contacts {arm_contacts}): {e}"),
            }
        }
        eprintln!("{name} (arm contacts {arm_contacts}): {solved}/{SEEDS}");
        assert!(
            solved >= MIN_SUCCESS,
            "{name} (arm contacts {arm_contacts}): expert solved {solved} of {SEEDS}"
        );
    }
}

#[test]
fn close_jar() {
    check(&CLOSE_JAR);
}

#[test]
fn reach_and_drag() {
    check(&REACH_AND_DRAG);
}

#[test]
fn insert_onto_square_peg() {
    check(&INSERT_ONTO_SQUARE_PEG);
}

#[test]
fn place_cups() {
    check(&PLACE_CUPS);
}

#[test]
fn put_item_in_drawer() {
    check(&PUT_ITEM_IN_DRAWER);
}
