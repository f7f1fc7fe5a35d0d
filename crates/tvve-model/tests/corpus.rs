//! The committed corpus of hand-made bad model configs (`tests/corpus/toml/`,
//! written by `tests/corpus/make_corpus.py`), each with the error
//! [`ModelConfig::from_toml_file`] must give for it (`tests/corpus/expected.tsv`: file,
//! expected substring of the message, which must also name the file).

use std::path::Path;

use tvve_model::ModelConfig;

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
        let got = match ModelConfig::from_toml_file(&path) {
            Ok(_) => "<loaded without an error>".to_string(),
            Err(e) => e.to_string(),
        };
        let named = got.starts_with(&format!("config {}: ", path.display()));
        if !got.contains(expected) || !named {
            wrong.push(format!("{file}: expected `{expected}`, got `{got}`"));
        }
        checked.push(file.to_string());
    }
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
    assert!(checked.len() >= 20, "{} corpus entries", checked.len());
    for entry in std::fs::read_dir(root.join("toml")).unwrap() {
        let name = format!("toml/{}", entry.unwrap().file_name().to_string_lossy());
        assert!(checked.contains(&name), "{name} is not in expected.tsv");
    }
}
