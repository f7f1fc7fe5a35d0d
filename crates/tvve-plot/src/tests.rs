//! Tests of the SVG plots: the files are well-formed XML with the expected titles, legends and
//! axis descriptions, a known curve lands where it belongs, and empty or non-finite data is
//! skipped or refused by name.

use std::path::{Path, PathBuf};

use super::*;

/// A scratch folder per test, removed on drop.
struct Scratch(PathBuf);

impl Scratch {
    fn new(tag: &str) -> Self {
        let dir = std::env::temp_dir().join(format!("tvve-plots-{tag}-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        Scratch(dir)
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        std::fs::remove_dir_all(&self.0).ok();
    }
}

/// Checks that every element opened in `svg` is closed in order (comments, declarations and
/// self-closing tags aside) and returns the texts of its `<text>` elements.
fn check_xml(svg: &str) -> Vec<String> {
    assert!(svg.trim_start().starts_with("<svg"), "{}", &svg[..80]);
    assert!(svg.trim_end().ends_with("</svg>"));
    let mut stack: Vec<String> = Vec::new();
    let mut texts = Vec::new();
    let mut rest = svg;
    while let Some(start) = rest.find('<') {
        let end = rest[start..].find('>').expect("unclosed tag") + start;
        let tag = &rest[start + 1..end];
        if let Some(name) = tag.strip_prefix('/') {
            assert_eq!(stack.pop().as_deref(), Some(name.trim()), "closing {name}");
        } else if !(tag.starts_with('?') || tag.starts_with('!') || tag.ends_with('/')) {
            let name = tag.split_whitespace().next().unwrap().to_owned();
            if name == "text" {
                let close = rest[end..].find("</text>").unwrap() + end;
                texts.push(rest[end + 1..close].trim().to_owned());
            }
            stack.push(name);
        }
        rest = &rest[end + 1..];
    }
    assert!(stack.is_empty(), "unclosed: {stack:?}");
    texts
}

/// The points of every `<polyline>` in `svg`, in file order.
fn polylines(svg: &str) -> Vec<Vec<(f64, f64)>> {
    svg.match_indices("<polyline")
        .map(|(i, _)| {
            let attrs = &svg[i..i + svg[i..].find('>').unwrap()];
            let p = attrs.find("points=\"").unwrap() + 8;
            let q = attrs[p..].find('"').unwrap() + p;
            attrs[p..q]
                .split_whitespace()
                .map(|xy| {
                    let (x, y) = xy.split_once(',').unwrap();
                    (x.parse().unwrap(), y.parse().unwrap())
                })
                .collect()
        })
        .collect()
}

fn read(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap()
}

#[test]
fn plots_a_small_metrics_file() {
    let run = Scratch::new("run");
    let mut lines = String::new();
    for step in 0..5 {
        lines += &format!(
            "{{\"stage\":1,\"step\":{step},\"loss\":{},\"coarse\":{},\"routing\":[null,{{\"tasks\":{{\"open_drawer\":{{\"experts\":[0.5,0.5,0.0]}}}}}}]}}\n",
            10.0 - step as f64,
            5.0 - 0.5 * step as f64
        );
    }
    lines += "{\"stage\":2,\"step\":0,\"reward\":0.1}\n{\"stage\":2,\"step\":1,\"reward\":0.3}\n";
    for (step, mm) in [(2, 80.0), (4, 40.0)] {
        lines += &format!(
            "{{\"stage\":1,\"step\":{step},\"kind\":\"validation\",\"val_final_mm_median\":{mm}}}\n"
        );
    }
    std::fs::write(run.0.join("metrics.jsonl"), lines).unwrap();
    let written = plot_run(&run.0).unwrap();
    let names: Vec<String> = written
        .iter()
        .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names, RUN_PLOTS);
    let texts = |name: &str| check_xml(&read(&run.0.join(name)));
    let losses = texts("losses.svg");
    for want in [
        "Losses by step (stages 1 and 3)",
        "loss raw",
        "coarse raw",
        "step",
        "nats",
        "nats (weighted sum)",
    ] {
        assert!(losses.iter().any(|t| t == want), "{want} in {losses:?}");
    }
    // Fields absent from the records get no panel.
    assert!(!losses.iter().any(|t| t.starts_with("rotation")));
    let rewards = texts("rewards.svg");
    assert!(rewards.iter().any(|t| t == "PPO round") && rewards.iter().any(|t| t == "reward raw"));
    let validation = texts("validation.svg");
    assert!(validation.iter().any(|t| t == "mm"));
    assert!(
        validation
            .iter()
            .any(|t| t == "val_final_mm_median (last 40)")
    );
    let routing = texts("routing.svg");
    for want in ["open_drawer", "expert", "task", "50%", "0%", "0", "2"] {
        assert!(routing.iter().any(|t| t == want), "{want} in {routing:?}");
    }
}

#[test]
fn a_rising_line_goes_up_and_right() {
    let dir = Scratch::new("line");
    let path = dir.0.join("line.svg");
    // 60 points: the moving mean (window 3) is drawn too.
    let up: Vec<(f64, f64)> = (0..60).map(|i| (i as f64 * 10.0, i as f64 * 0.5)).collect();
    let down: Vec<(f64, f64)> = up.iter().map(|&(x, y)| (x, -y)).collect();
    let series = [
        Series::new("up", "mm", up.clone()),
        Series::new("down", "deg", down),
    ];
    line_panels(&path, "Known curves", "step", &series).unwrap();
    let svg = read(&path);
    let texts = check_xml(&svg);
    for want in [
        "Known curves",
        "up raw",
        "up moving mean of 3",
        "down raw",
        "mm",
        "deg",
        "step",
    ] {
        assert!(texts.iter().any(|t| t == want), "{want} in {texts:?}");
    }
    let curves: Vec<Vec<(f64, f64)>> = polylines(&svg)
        .into_iter()
        .filter(|p| p.len() == 60)
        .collect();
    // Raw and smoothed, for each panel.
    assert_eq!(curves.len(), 4, "{curves:?}");
    for (k, curve) in curves.iter().enumerate() {
        assert!(
            curve.windows(2).all(|w| w[1].0 > w[0].0),
            "x rises: {curve:?}"
        );
        // SVG y grows downwards: the first panel's curve rises, so its y falls.
        let rising = k < 2;
        assert!(
            curve
                .windows(2)
                .all(|w| (w[1].1 < w[0].1) == rising && w[1].1 != w[0].1),
            "panel {k}: {curve:?}"
        );
    }
    // Equal steps in x and y give equal steps on the page (a straight line), and the second
    // panel lies below the first.
    let raw = &curves[0];
    let (dx, dy) = (raw[1].0 - raw[0].0, raw[1].1 - raw[0].1);
    for w in raw.windows(2) {
        assert!((w[1].0 - w[0].0 - dx).abs() <= 1.0 && (w[1].1 - w[0].1 - dy).abs() <= 1.0);
    }
    assert!(
        curves[2]
            .iter()
            .all(|p| p.1 > raw.iter().map(|q| q.1).fold(0.0, f64::max))
    );
}

#[test]
fn non_finite_points_are_skipped_and_empty_data_is_named() {
    let dir = Scratch::new("nan");
    let path = dir.0.join("nan.svg");
    let points = vec![
        (0.0, 1.0),
        (1.0, f64::NAN),
        (2.0, 3.0),
        (f64::INFINITY, 4.0),
    ];
    let series = [
        Series::new("gappy", "nats", points),
        Series::new("all nan", "nats", vec![(0.0, f64::NAN)]),
    ];
    line_panels(&path, "Gaps", "step", &series).unwrap();
    let svg = read(&path);
    let texts = check_xml(&svg);
    assert!(!svg.contains("NaN") && !svg.contains("inf"));
    assert!(texts.iter().any(|t| t == "gappy raw"));
    assert!(!texts.iter().any(|t| t.starts_with("all nan")), "{texts:?}");
    assert!(polylines(&svg).iter().any(|p| p.len() == 2));

    for series in [
        vec![],
        vec![Series::new("x", "nats", vec![(0.0, f64::NAN)])],
    ] {
        let err = line_panels(&dir.0.join("empty.svg"), "Empty plot", "step", &series)
            .unwrap_err()
            .to_string();
        assert_eq!(err, "plot `Empty plot`: no finite data to draw");
    }
    assert!(!dir.0.join("empty.svg").exists());
    let table = |values: Vec<Vec<f64>>| Table {
        rows: vec!["a".into()],
        columns: vec!["0".into(), "1".into()],
        values,
    };
    let err = heatmap(&dir.0.join("h.svg"), "T", "x", "y", &table(vec![vec![0.5]]));
    assert!(matches!(err, Err(PlotError::Shape { .. })), "{err:?}");
    heatmap(
        &dir.0.join("h.svg"),
        "T",
        "x",
        "y",
        &table(vec![vec![0.25, f64::NAN]]),
    )
    .unwrap();
    let texts = check_xml(&read(&dir.0.join("h.svg")));
    assert!(texts.iter().any(|t| t == "25%") && !texts.iter().any(|t| t.contains("NaN")));
}

#[test]
fn moving_mean_is_centred_and_shrinks_at_the_ends() {
    let m = moving_mean(&[0.0, 3.0, 6.0, 9.0, 30.0], 3);
    assert_eq!(m, vec![1.5, 3.0, 6.0, 15.0, 19.5]);
    assert_eq!(moving_mean(&[2.0, 4.0], 1), vec![2.0, 4.0]);
    assert_eq!(smoothing_window(10), 1);
    assert_eq!(smoothing_window(60), 3);
    assert_eq!(smoothing_window(200), 11);
}

#[test]
fn short_labels() {
    assert_eq!(short(3.0), "3");
    assert_eq!(short(0.125), "0.125");
    assert_eq!(short(12345.0), "1.23e4");
    assert_eq!(short(0.001), "1.00e-3");
}
