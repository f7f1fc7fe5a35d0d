//! The committed corpus of hand-made bad `/act` requests (`tests/corpus/`,
//! written by `tests/corpus/make_corpus.py`): TVV1 binary frames (`binary/*.tvv`) and JSON
//! bodies (`json/*.json`), each with the field its [`ApiError`] must name and a substring of
//! its message (`tests/corpus/expected.tsv`). A request is decoded, then checked by
//! [`prepare`] against a run of two tasks and RLBench's scene bounds.

use std::path::Path;

use tvve_geom::SceneBounds;
use tvve_serve::ApiError;
use tvve_serve::protocol::{decode_binary, decode_json};
use tvve_serve::validate::{RequestRules, prepare};

fn outcome(bytes: &[u8], binary: bool) -> Result<(), ApiError> {
    let rules = RequestRules {
        tasks: vec!["open_drawer".into(), "pick_and_lift".into()],
        bounds: SceneBounds::RLBENCH,
        cameras: None,
    };
    let request = if binary {
        decode_binary(bytes)?
    } else {
        decode_json(bytes)?
    };
    prepare(request, &rules).map(|_| ())
}

#[test]
fn every_corpus_input_gives_its_error() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/corpus");
    let manifest = std::fs::read_to_string(root.join("expected.tsv")).unwrap();
    let mut checked = Vec::new();
    let mut wrong = Vec::new();
    for line in manifest
        .lines()
        .filter(|l| !l.starts_with('#') && !l.is_empty())
    {
        let [file, field, expected] = line.splitn(3, '\t').collect::<Vec<_>>()[..] else {
            panic!("bad manifest line: {line}");
        };
        let bytes = std::fs::read(root.join(file)).unwrap();
        match outcome(&bytes, file.ends_with(".tvv")) {
            Ok(()) => wrong.push(format!("{file}: accepted, expected `{expected}`")),
            Err(e) if e.field.as_deref() != Some(field) || !e.message.contains(expected) => {
                wrong.push(format!(
                    "{file}: expected `{expected}` at {field}, got `{}` at {:?}",
                    e.message, e.field
                ));
            }
            Err(_) => {}
        }
        checked.push(file.to_string());
    }
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
    assert!(checked.len() >= 30, "{} corpus entries", checked.len());
    for sub in ["binary", "json"] {
        for entry in std::fs::read_dir(root.join(sub)).unwrap() {
            let name = format!("{sub}/{}", entry.unwrap().file_name().to_string_lossy());
            assert!(checked.contains(&name), "{name} is not in expected.tsv");
        }
    }
}
