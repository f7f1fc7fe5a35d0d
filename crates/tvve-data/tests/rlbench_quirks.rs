//! Data we did not write. A stock-RLBench-layout dataset generated here with the
//! crate's own writer (nothing copied from RLBench) that reproduces the quirks of
//! `shared/reference/rlbench-format-colosseum-sim.md` section 1:
//!
//! - stock layout `reach_target/variationV/episodes/episodeN`, descriptions per variation folder
//!   and no `variation_number.pkl` (the variation comes from the folder name);
//! - `variation0/variation_descriptions.pkl` holds a pickled
//!   `rlbench.backend.observation.Observation` instead of a list of str (as in RLBench's own
//!   `tests/unit/assets`), which used to make every command refuse every episode;
//! - five cameras, wrist (60 degree FOV) and overhead included, with mask folders whose colours
//!   are object handles (`R + 256 G + 65536 B`);
//! - stock RLBench 1.2 fields: `Demo.num_reset_attempts`, `misc` keys `variation_index`,
//!   `joint_position_action`, `joint_poses`, no `ignore_collisions`, no `Demo.variation_number`,
//!   and a `random_seed` that is NumPy's `('MT19937', uint32[624], pos, has_gauss, cached)`;
//! - more than ten frames, so `10.png` must sort after `9.png`.
//!
//! Episode 1 adds the other optional-file quirks a user's data can have: a camera with an rgb but
//! no depth folder, a mask folder missing a frame, an image folder of an unknown camera and a
//! `variation_number.pkl` that is not an int. `variation1` has a proper descriptions list and
//! reads without a warning.

use std::path::{Path, PathBuf};

use nalgebra::Vector3;
use tvve_data::pickle::{NdArray, Value, write_pickle};
use tvve_data::synthetic::{pick_and_place, record_episode};
use tvve_data::{
    CameraCalibration, CameraFrame, Episode, EpisodeRecord, INSTRUCTION_FALLBACK_RULE, WarningKind,
    discover_episodes, episode_keyframes, episode_samples, write_episode,
};
use tvve_render::scene::{TABLE_TOP_Z, TabletopScene};

const SIZE: usize = 32;
const BOX: (f64, f64) = (0.21, -0.13);
const HALF: [f64; 3] = [0.04, 0.03, 0.05];
/// Object handles of the masks: table, box (RLBench's fixture has handles such as 31 and 88).
const HANDLES: [u32; 2] = [31, 88];

fn temp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("tvve-quirks-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

/// A stock-RLBench-1.2-like episode record: five cameras with masks, 1.2's extra fields.
fn stock_record() -> EpisodeRecord {
    let scene = TabletopScene::table_and_box(BOX.0, BOX.1, HALF, [0.9, 0.1, 0.1]);
    let script = pick_and_place(BOX.0, BOX.1, TABLE_TOP_Z + 2.0 * HALF[2], 0.3, 0.2);
    let render = |cam: &tvve_geom::Camera| {
        let f = scene.render("quirks", cam);
        (f.rgb, f.depth)
    };
    let mut rec = record_episode(&script, SIZE, render, vec![], 0).unwrap();
    let wrist = CameraCalibration::looking_at(
        Vector3::new(0.3, 0.0, 1.2),
        Vector3::new(0.25, 0.0, 0.752),
        60.0,
        SIZE,
        0.01,
        3.5,
    )
    .unwrap();
    let (rgb, depth) = render(&wrist.camera(SIZE, SIZE).unwrap());
    let frame = CameraFrame {
        rgb: tvve_data::RgbImage {
            width: SIZE,
            height: SIZE,
            data: rgb,
        },
        depth,
        mask: None,
    };
    rec.cameras
        .push(("wrist".into(), vec![frame; rec.demo.observations.len()]));
    for (_, frames) in &mut rec.cameras {
        for f in frames {
            // Red pixels are the box.
            let mask = f
                .rgb
                .data
                .chunks_exact(3)
                .map(|p| {
                    HANDLES[usize::from(u32::from(p[0]) > 2 * u32::from(p[1].max(p[2]).max(20)))]
                })
                .collect();
            f.mask = Some(mask);
        }
    }
    for obs in &mut rec.demo.observations {
        obs.ignore_collisions = None;
        obs.cameras.insert("wrist".into(), wrist);
        obs.misc_extra = vec![
            ("variation_index".into(), Value::Int(0)),
            (
                "joint_position_action".into(),
                Value::Array(NdArray::from_f64(vec![7], &obs.joint_positions).unwrap()),
            ),
            (
                "joint_poses".into(),
                Value::List(vec![
                    Value::Array(
                        NdArray::from_f64(vec![7], &[0.5; 7]).unwrap()
                    );
                    7
                ]),
            ),
        ];
    }
    let state: Vec<u32> = (0..624u32).map(|i| i.wrapping_mul(2_654_435_761)).collect();
    rec.demo.random_seed = Value::Tuple(vec![
        Value::Str("MT19937".into()),
        Value::Array(NdArray::from_u32(vec![624], &state).unwrap()),
        Value::Int(624),
        Value::Int(0),
        Value::Float(0.0),
    ]);
    rec.demo.variation_number = None;
    rec.demo.extra = vec![("num_reset_attempts".into(), Value::Int(0))];
    rec
}

/// Writes a stock-layout dataset; returns the episode folders of variation0 and variation1.
fn write_dataset(root: &Path, rec: &EpisodeRecord) -> (Vec<PathBuf>, PathBuf) {
    let var0 = root.join("reach_target/variation0");
    let eps: Vec<PathBuf> = (0..2)
        .map(|i| var0.join(format!("episodes/episode{i}")))
        .collect();
    for ep in &eps {
        write_episode(ep, rec).unwrap();
        // Stock RLBench keeps descriptions per variation and writes no variation number.
        std::fs::remove_file(ep.join("variation_descriptions.pkl")).unwrap();
        std::fs::remove_file(ep.join("variation_number.pkl")).unwrap();
    }
    // The quirk: an Observation pickled where the list of descriptions belongs.
    let Value::Object { state, .. } = rec.demo.to_value() else {
        unreachable!()
    };
    let observations = &state.iter().find(|(k, _)| k == "_observations").unwrap().1;
    let first = observations.as_list().unwrap()[0].clone();
    assert!(matches!(&first, Value::Object { name, .. } if name == "Observation"));
    std::fs::write(
        var0.join("variation_descriptions.pkl"),
        write_pickle(&first),
    )
    .unwrap();

    let ep1 = &eps[1];
    std::fs::remove_dir_all(ep1.join("wrist_depth")).unwrap();
    let last = rec.demo.observations.len() - 1;
    std::fs::remove_file(ep1.join(format!("front_mask/{last}.png"))).unwrap();
    std::fs::create_dir_all(ep1.join("gripper_cam_rgb")).unwrap();
    std::fs::write(
        ep1.join("variation_number.pkl"),
        write_pickle(&Value::Str("zero".into())),
    )
    .unwrap();

    let var1 = root.join("reach_target/variation1");
    let good = var1.join("episodes/episode0");
    write_episode(&good, rec).unwrap();
    std::fs::remove_file(good.join("variation_descriptions.pkl")).unwrap();
    std::fs::remove_file(good.join("variation_number.pkl")).unwrap();
    let texts = [
        "reach the red target",
        "touch the red ball with the panda gripper",
    ];
    std::fs::write(
        var1.join("variation_descriptions.pkl"),
        write_pickle(&Value::List(
            texts.iter().map(|t| Value::Str(t.to_string())).collect(),
        )),
    )
    .unwrap();
    (eps, good)
}

#[test]
fn rlbench_quirks_load_with_warnings() {
    let root = temp("stock");
    let rec = stock_record();
    assert!(rec.demo.observations.len() > 10, "frames 10.. sort after 9");
    let (eps, good) = write_dataset(&root, &rec);
    let found = discover_episodes(&root).unwrap();
    let got: Vec<_> = found
        .iter()
        .map(|r| (r.task.as_str(), r.variation, r.index))
        .collect();
    assert_eq!(
        got,
        vec![
            ("reach_target", Some(0), 0),
            ("reach_target", Some(0), 1),
            ("reach_target", Some(1), 0)
        ]
    );

    // Episode 0: only the descriptions are unusable; everything else reads exactly.
    let ep = Episode::open(&eps[0]).unwrap();
    assert_eq!(ep.demo, rec.demo, "stock 1.2 fields round trip");
    assert_eq!(
        ep.cameras,
        [
            "left_shoulder",
            "right_shoulder",
            "overhead",
            "wrist",
            "front"
        ]
    );
    assert_eq!(ep.mask_cameras, ep.cameras);
    assert_eq!((ep.task.as_str(), ep.variation), ("reach_target", Some(0)));
    assert_eq!(ep.descriptions, ["reach target"]);
    assert!(ep.descriptions_fallback);
    assert_eq!(ep.warnings.len(), 1, "{:?}", ep.warnings);
    let w = &ep.warnings[0];
    assert_eq!(w.kind, WarningKind::Descriptions);
    assert!(w.path.ends_with("variation_descriptions.pkl"));
    assert_eq!(
        w.found,
        "holds a pickled rlbench.backend.observation.Observation, not a list of str"
    );
    assert_eq!(
        w.action,
        format!("using the instruction \"reach target\" ({INSTRUCTION_FALLBACK_RULE})")
    );
    let last = ep.frames() - 1;
    for cam in &ep.cameras {
        assert_eq!(ep.rgb(cam, last).unwrap(), rec_frame(&rec, cam, last).rgb);
        let (_, _, handles) = ep.mask(cam, last).unwrap();
        assert_eq!(Some(&handles), rec_frame(&rec, cam, last).mask.as_ref());
        assert!(handles.contains(&HANDLES[0]), "{cam} sees the table");
    }
    let cloud = ep.point_cloud(0, &[]).unwrap();
    assert_eq!(cloud.len(), 5 * SIZE * SIZE, "no depth pixel is lost");
    assert_eq!(*episode_keyframes(&ep).last().unwrap(), last);
    // Training gets the fallback instruction; the missing ignore_collisions uses the default.
    let samples = episode_samples(&ep, &ep.task, &Default::default()).unwrap();
    assert!(
        samples
            .iter()
            .all(|s| s.instructions == ["reach target"] && s.variation == 0)
    );

    // Episode 1: the other quirks, each a warning naming the file; the rest still reads.
    let ep = Episode::open(&eps[1]).unwrap();
    assert_eq!(
        ep.cameras,
        ["left_shoulder", "right_shoulder", "overhead", "front"]
    );
    assert_eq!(
        ep.mask_cameras,
        ["left_shoulder", "right_shoulder", "overhead"]
    );
    assert_eq!(ep.variation, Some(0), "from the folder");
    let mut kinds: Vec<_> = ep.warnings.iter().map(|w| w.kind).collect();
    kinds.sort();
    assert_eq!(
        kinds,
        [
            WarningKind::Descriptions,
            WarningKind::VariationNumber,
            WarningKind::Camera,
            WarningKind::Mask,
            WarningKind::UnknownFolder
        ],
        "{:#?}",
        ep.warnings
    );
    let text = |k: WarningKind| {
        ep.warnings
            .iter()
            .find(|w| w.kind == k)
            .unwrap()
            .to_string()
    };
    assert!(text(WarningKind::Camera).contains(
        "wrist_depth: missing (camera wrist has a wrist_rgb folder); camera wrist is not used"
    ));
    assert!(text(WarningKind::Mask).contains(&format!("front_mask/{last}.png: missing")));
    assert!(
        text(WarningKind::UnknownFolder)
            .contains("gripper_cam_rgb: images of a camera `gripper_cam`")
    );
    assert!(
        text(WarningKind::VariationNumber)
            .contains("variation_number.pkl: holds a str, not an int; using variation 0")
    );
    let e = ep.mask("front", 0).unwrap_err().to_string();
    assert!(
        e.contains("front_mask") && e.contains("no complete mask folder"),
        "{e}"
    );
    let e = ep
        .point_cloud(0, &["wrist".into()])
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("camera wrist is not used: its wrist_depth folder is missing"),
        "{e}"
    );
    assert_eq!(ep.point_cloud(0, &[]).unwrap().len(), 4 * SIZE * SIZE);

    // With a proper descriptions file the same episode reads without a warning.
    let ep = Episode::open(&good).unwrap();
    assert!(ep.warnings.is_empty(), "{:?}", ep.warnings);
    assert_eq!(ep.descriptions.len(), 2);
    assert!(!ep.descriptions_fallback);
    assert_eq!(ep.variation, Some(1));
    std::fs::remove_dir_all(&root).unwrap();
}

/// Required data stays an error naming the file: a used camera's missing depth frame, and a
/// `low_dim_obs.pkl` that is not a Demo.
#[test]
fn required_data_is_still_an_error() {
    let root = temp("required");
    let rec = stock_record();
    let (eps, _) = write_dataset(&root, &rec);
    let gone = eps[0].join("overhead_depth/10.png");
    std::fs::remove_file(&gone).unwrap();
    let e = Episode::open(&eps[0]).unwrap_err().to_string();
    assert!(
        e.contains(&gone.display().to_string()) && e.contains("missing"),
        "{e}"
    );
    std::fs::write(
        eps[1].join("low_dim_obs.pkl"),
        write_pickle(&Value::List(vec![])),
    )
    .unwrap();
    let e = Episode::open(&eps[1]).unwrap_err().to_string();
    assert!(e.contains("low_dim_obs.pkl") && e.contains("Demo"), "{e}");
    std::fs::remove_dir_all(&root).unwrap();
}

fn rec_frame<'a>(rec: &'a EpisodeRecord, cam: &str, t: usize) -> &'a CameraFrame {
    &rec.cameras.iter().find(|(c, _)| c == cam).unwrap().1[t]
}
