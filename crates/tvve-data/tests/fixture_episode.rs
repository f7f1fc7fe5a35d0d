//! An episode written by the writer from a scene of known geometry (a table and one box seen by
//! RLBench's four cameras with RLBench's intrinsics), read back bit-exact, with its point cloud,
//! keyframes, samples and cache checked against the known truth.

use std::path::{Path, PathBuf};

use tvve_data::synthetic::{arrival_frames, pick_and_place, record_episode};
use tvve_data::{
    CollisionLabelFrame, DataError, Episode, EpisodeRecord, ImageKind, SampleCache, SampleOptions,
    discover_episodes, episode_keyframes, episode_samples, write_cache, write_episode,
};
use tvve_render::scene::{TABLE_TOP_Z, TabletopScene};

const BOX: (f64, f64) = (0.21, -0.13);
const HALF: [f64; 3] = [0.04, 0.03, 0.05];

fn temp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("tvve-data-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn record(size: usize) -> EpisodeRecord {
    let scene = TabletopScene::table_and_box(BOX.0, BOX.1, HALF, [0.9, 0.1, 0.1]);
    let script = pick_and_place(BOX.0, BOX.1, TABLE_TOP_Z + 2.0 * HALF[2], 0.3, 0.2);
    record_episode(
        &script,
        size,
        |cam| {
            let f = scene.render("fixture", cam);
            (f.rgb, f.depth)
        },
        vec!["pick up the red box".into(), "move the red box".into()],
        3,
    )
    .unwrap()
}

fn write(dir: &Path, rec: &EpisodeRecord) -> PathBuf {
    let ep = dir.join("pick_box/all_variations/episodes/episode0");
    write_episode(&ep, rec).unwrap();
    ep
}

#[test]
fn written_episode_reads_back_exactly() {
    let dir = temp("roundtrip");
    let rec = record(64);
    let ep_dir = write(&dir, &rec);
    let refs = discover_episodes(&dir).unwrap();
    assert_eq!(refs.len(), 1);
    assert_eq!(refs[0].task, "pick_box");
    let ep = Episode::open(&ep_dir).unwrap();
    assert_eq!(ep.demo, rec.demo, "low_dim_obs.pkl round trip");
    assert_eq!(ep.descriptions, rec.descriptions);
    assert_eq!(ep.variation, Some(3));
    assert_eq!(
        ep.cameras,
        vec!["left_shoulder", "right_shoulder", "overhead", "front"]
    );
    for (cam, frames) in &rec.cameras {
        for t in [0, ep.frames() - 1] {
            assert_eq!(
                ep.rgb(cam, t).unwrap(),
                frames[t].rgb,
                "{cam} rgb {t} bit-exact"
            );
            let (_, _, depth) = ep.depth(cam, t).unwrap();
            let c = ep.calibration(cam, t).unwrap();
            let quantum = ((c.far - c.near) / 16_777_215.0) as f32;
            for (a, b) in depth.iter().zip(&frames[t].depth) {
                assert!(
                    (a - b).abs() <= quantum + 1e-6 * b.abs(),
                    "{cam}: {a} vs {b}"
                );
            }
        }
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn point_cloud_puts_the_table_and_the_box_where_they_are() {
    let dir = temp("geometry");
    let ep = Episode::open(&write(&dir, &record(128))).unwrap();
    let cloud = ep.point_cloud(0, &[]).unwrap();
    let top = TABLE_TOP_Z + 2.0 * HALF[2];
    let near_box = |p: &[f32; 3], margin: f64| {
        (p[0] as f64 - BOX.0).abs() < HALF[0] + margin
            && (p[1] as f64 - BOX.1).abs() < HALF[1] + margin
    };
    // Table top: points near the table height away from the box (and its side walls).
    let table: Vec<f64> = cloud
        .xyz()
        .iter()
        .filter(|p| {
            (p[2] as f64 - TABLE_TOP_Z).abs() < 0.01
                && !near_box(p, 0.005)
                && p[0] > -0.2
                && p[0] < 0.6
        })
        .map(|p| p[2] as f64)
        .collect();
    assert!(table.len() > 10_000, "{} table points", table.len());
    assert!(
        table.iter().all(|z| (z - TABLE_TOP_Z).abs() < 0.002),
        "table plane within 2 mm"
    );
    // Box top face: its points lie at the top height, and their centre is the box position.
    let lid: Vec<&[f32; 3]> = cloud
        .xyz()
        .iter()
        .filter(|p| (p[2] as f64 - top).abs() < 0.01 && near_box(p, -0.003))
        .collect();
    assert!(lid.len() > 100, "{} box-top points", lid.len());
    assert!(lid.iter().all(|p| (p[2] as f64 - top).abs() < 0.002));
    let n = lid.len() as f64;
    let cx = lid.iter().map(|p| p[0] as f64).sum::<f64>() / n;
    let cy = lid.iter().map(|p| p[1] as f64).sum::<f64>() / n;
    assert!(
        (cx - BOX.0).abs() < 0.002 && (cy - BOX.1).abs() < 0.002,
        "box centre ({cx}, {cy})"
    );
    let xmax = lid.iter().map(|p| p[0] as f64).fold(f64::MIN, f64::max);
    assert!(
        (xmax - (BOX.0 + HALF[0])).abs() < 0.006,
        "box edge at {xmax}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn keyframes_samples_and_cache() {
    let dir = temp("samples");
    let rec = record(48);
    let ep = Episode::open(&write(&dir, &rec)).unwrap();
    let keyframes = episode_keyframes(&ep);
    // Every scripted arrival (velocity 0, then a pause) is a keyframe; so is each gripper change.
    let arrivals = arrival_frames(8);
    assert!(
        arrivals.iter().all(|a| keyframes.contains(a)),
        "{keyframes:?} vs arrivals {arrivals:?}"
    );
    assert_eq!(*keyframes.last().unwrap(), ep.frames() - 1);

    let samples = episode_samples(&ep, "pick_box", &SampleOptions::default()).unwrap();
    assert_eq!(samples.len(), keyframes.len());
    assert_eq!(samples[0].frame, 0);
    assert_eq!(samples[1].frame, keyframes[0]);
    for s in &samples {
        let target = &ep.demo.observations[s.keyframe];
        assert_eq!(
            s.action.position,
            [
                target.gripper_pose[0],
                target.gripper_pose[1],
                target.gripper_pose[2]
            ]
        );
        assert_eq!(s.action.gripper_open, target.gripper_open > 0.5);
        // Default label: the frame before the keyframe, i.e. the motion into it.
        assert_eq!(
            Some(s.action.ignore_collisions),
            ep.demo.observations[s.keyframe - 1].ignore_collisions
        );
        assert!(
            !s.cloud.is_empty() && s.cloud.xyz().iter().all(|p| p[2] >= 0.6 && p[2] <= 1.6),
            "cropped to RLBench bounds"
        );
        assert_eq!(s.instructions, rec.descriptions);
        assert_eq!(s.variation, 3);
    }
    let at_obs = episode_samples(
        &ep,
        "pick_box",
        &SampleOptions {
            collision_frame: CollisionLabelFrame::AtObservation,
            ..SampleOptions::default()
        },
    )
    .unwrap();
    assert!(
        samples
            .iter()
            .zip(&at_obs)
            .any(|(a, b)| a.action.ignore_collisions != b.action.ignore_collisions),
        "the label frame matters on this script"
    );

    let path = dir.join("pick_box.tvvecache");
    write_cache(&path, &samples).unwrap();
    let cache = SampleCache::open(&path).unwrap();
    assert_eq!(cache.len(), samples.len());
    for (i, s) in samples.iter().enumerate() {
        let c = cache.get(i).unwrap();
        assert_eq!(
            (c.frame, c.keyframe, &c.task, c.action, c.proprio),
            (s.frame, s.keyframe, &s.task, s.action, s.proprio)
        );
        assert_eq!(c.cloud.len(), s.cloud.len());
        assert!(
            c.cloud
                .xyz()
                .iter()
                .zip(s.cloud.xyz())
                .all(|(a, b)| (0..3).all(|k| (a[k] - b[k]).abs() < 2e-5))
        );
        assert_eq!(c.cloud.rgb(), s.cloud.rgb());
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Each kind of broken input is an error naming the file.
#[test]
fn broken_episodes_are_clear_errors() {
    let dir = temp("broken");
    let rec = record(32);
    let ep_dir = write(&dir, &rec);
    let open_err = |what: &str| -> String {
        let e = Episode::open(&ep_dir).and_then(|ep| ep.point_cloud(0, &[]).map(|_| ()));
        let msg = e.expect_err(what).to_string();
        eprintln!("{what}: {msg}");
        msg
    };
    let front_rgb0 = ep_dir.join("front_rgb/0.png");
    let original = std::fs::read(&front_rgb0).unwrap();

    std::fs::write(&front_rgb0, &original[..original.len() / 2]).unwrap();
    assert!(open_err("truncated png").contains("front_rgb/0.png"));

    let small = tvve_data::RgbImage {
        width: 16,
        height: 16,
        data: vec![0; 3 * 256],
    };
    tvve_data::write_rgb_png(&front_rgb0, &small).unwrap();
    let msg = open_err("different sizes");
    assert!(
        msg.contains("front_rgb/0.png") && msg.contains("16x16"),
        "{msg}"
    );
    std::fs::write(&front_rgb0, &original).unwrap();

    let depth0 = ep_dir.join("overhead_depth/0.png");
    let depth_bytes = std::fs::read(&depth0).unwrap();
    tvve_data::write_rgb_png(
        &depth0,
        &tvve_data::RgbImage {
            width: 32,
            height: 32,
            data: vec![0; 3 * 1024],
        },
    )
    .unwrap();
    assert!(open_err("all-zero depth").contains("overhead_depth/0.png"));
    std::fs::write(&depth0, &depth_bytes).unwrap();

    let last = ep_dir.join(format!(
        "left_shoulder_rgb/{}.png",
        rec.demo.observations.len() - 1
    ));
    std::fs::remove_file(&last).unwrap();
    assert!(open_err("missing frame").contains(&last.display().to_string()));
    std::fs::write(&last, &original).unwrap();

    // A whole missing folder is not an error (real datasets lack cameras): the camera is left
    // out with a warning naming the folder, and asking for it by name says why.
    std::fs::rename(ep_dir.join("right_shoulder_depth"), dir.join("moved")).unwrap();
    let ep = Episode::open(&ep_dir).unwrap();
    assert!(!ep.cameras.contains(&"right_shoulder".to_string()));
    assert_eq!(ep.warnings.len(), 1, "{:?}", ep.warnings);
    assert!(
        ep.warnings[0]
            .to_string()
            .contains("right_shoulder_depth: missing"),
        "{}",
        ep.warnings[0]
    );
    let msg = ep
        .point_cloud(0, &["right_shoulder".to_string()])
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("right_shoulder_depth folder is missing"),
        "{msg}"
    );
    assert!(
        ep.point_cloud(0, &[]).is_ok(),
        "the other cameras still work"
    );
    std::fs::rename(dir.join("moved"), ep_dir.join("right_shoulder_depth")).unwrap();

    let pkl = ep_dir.join("low_dim_obs.pkl");
    let demo_bytes = std::fs::read(&pkl).unwrap();
    std::fs::copy(ep_dir.join("variation_descriptions.pkl"), &pkl).unwrap();
    let msg = open_err("not a demo");
    assert!(
        msg.contains("low_dim_obs.pkl") && msg.contains("Demo"),
        "{msg}"
    );
    std::fs::write(&pkl, &demo_bytes[..demo_bytes.len() / 3]).unwrap();
    assert!(matches!(
        Episode::open(&ep_dir),
        Err(DataError::Pickle { .. })
    ));
    std::fs::write(&pkl, &demo_bytes).unwrap();

    assert!(Episode::open(&ep_dir).is_ok(), "restored");
    let _ = ImageKind::Mask;
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The writer's own `low_dim_obs.pkl` loads in Python as a Demo of Observations (with stand-in
/// `rlbench` classes), and the description pickles as a list of str and an int.
#[test]
fn python_loads_the_written_episode() {
    let have_numpy = std::process::Command::new("python3")
        .args(["-c", "import numpy"])
        .output()
        .is_ok_and(|o| o.status.success());
    if !have_numpy {
        assert!(
            std::env::var("CI").is_err(),
            "CI must install python3 + numpy (see .ci/run)"
        );
        eprintln!("skipped: python3 with numpy not found");
        return;
    }
    let dir = temp("python");
    let rec = record(16);
    let ep = write(&dir, &rec);
    let scripts = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/python");
    let out = std::process::Command::new("python3")
        .arg(format!("{scripts}/check_demo_pickle.py"))
        .arg(ep.join("low_dim_obs.pkl"))
        .arg(rec.demo.observations.len().to_string())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    let check = "import pickle, sys; d = pickle.load(open(sys.argv[1], 'rb')); v = pickle.load(open(sys.argv[2], 'rb')); \
                 assert d == ['pick up the red box', 'move the red box'], d; assert v == 3 and type(v) is int, v";
    let out = std::process::Command::new("python3")
        .args(["-c", check])
        .arg(ep.join("variation_descriptions.pkl"))
        .arg(ep.join("variation_number.pkl"))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
