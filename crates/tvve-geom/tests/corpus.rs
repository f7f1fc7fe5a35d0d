//! The committed corpus of hand-made bad PLY files (`tests/corpus/ply/`,
//! written by `tests/corpus/make_corpus.py`), each with the error [`read_ply`] must give for it
//! (`tests/corpus/expected.tsv`: file, expected substring of the message).

use std::path::Path;

use tvve_geom::read_ply;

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
        let [file, expected] = line.splitn(2, '\t').collect::<Vec<_>>()[..] else {
            panic!("bad manifest line: {line}");
        };
        let path = root.join(file);
        let got = match read_ply(&path) {
            Ok(c) => format!("<read {} points without an error>", c.len()),
            Err(e) => e.to_string(),
        };
        if !got.contains(expected) || !got.starts_with(&path.display().to_string()) {
            wrong.push(format!("{file}: expected `{expected}`, got `{got}`"));
        }
        checked.push(file.to_string());
    }
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
    assert!(checked.len() >= 20, "{} corpus entries", checked.len());
    for entry in std::fs::read_dir(root.join("ply")).unwrap() {
        let name = format!("ply/{}", entry.unwrap().file_name().to_string_lossy());
        assert!(checked.contains(&name), "{name} is not in expected.tsv");
    }
}
