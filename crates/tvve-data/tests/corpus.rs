//! The committed corpus of hand-made bad inputs (`tests/corpus/`, written by
//! `tests/corpus/make_corpus.py`), each with the error its reader must give
//! (`tests/corpus/expected.tsv`: file, parser, expected substring). Parsers: `pickle`
//! ([`read_pickle`]), `png` (both [`decode_depth_png`] and [`decode_mask_png`]), `depth` (only
//! the depth reader), `cache` ([`SampleCache::open`], then every sample).

use std::path::Path;

use tvve_data::pickle::read_pickle;
use tvve_data::{SampleCache, decode_depth_png, decode_mask_png};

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
        let [file, parser, expected] = line.splitn(3, '\t').collect::<Vec<_>>()[..] else {
            panic!("bad manifest line: {line}");
        };
        let bytes = std::fs::read(root.join(file)).unwrap();
        let path = Path::new(file);
        let errors: Vec<String> = match parser {
            "pickle" => vec![read_pickle(&bytes).map(|_| ()).map_err(|e| e.to_string())],
            "png" => vec![
                decode_depth_png(&bytes, 0.01, 4.5, path)
                    .map(|_| ())
                    .map_err(|e| e.to_string()),
                decode_mask_png(&bytes, path)
                    .map(|_| ())
                    .map_err(|e| e.to_string()),
            ],
            "depth" => vec![
                decode_depth_png(&bytes, 0.01, 4.5, path)
                    .map(|_| ())
                    .map_err(|e| e.to_string()),
            ],
            "cache" => vec![
                SampleCache::open(&root.join(file))
                    .and_then(|c| c.samples())
                    .map(|_| ())
                    .map_err(|e| e.to_string()),
            ],
            other => panic!("unknown parser {other} in {line}"),
        }
        .into_iter()
        .map(|r| {
            r.err()
                .unwrap_or_else(|| "<decoded without an error>".into())
        })
        .collect();
        for e in errors {
            if !e.contains(expected) {
                wrong.push(format!("{file}: expected `{expected}`, got `{e}`"));
            }
        }
        checked.push(file.to_string());
    }
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
    assert!(checked.len() >= 30, "{} corpus entries", checked.len());
    // Every file of the corpus is in the manifest.
    for sub in ["pickle", "png", "cache"] {
        for entry in std::fs::read_dir(root.join(sub)).unwrap() {
            let name = format!("{sub}/{}", entry.unwrap().file_name().to_string_lossy());
            assert!(checked.contains(&name), "{name} is not in expected.tsv");
        }
    }
}
