//! The closed loop sees what training saw: for one scene, the observation evaluation builds
//! from the live simulator (cameras fused, gripper state) matches the training sample built
//! from the same scene's recorded demo (written in RLBench's format and read back).

use tvve_data::{Episode, SampleOptions, episode_samples, write_episode};
use tvve_eval::observe::{fuse_cameras, gripper_state};
use tvve_geom::SceneBounds;
use tvve_sim::task::task_by_name;
use tvve_sim::{Env, EnvOptions, record_expert};

/// Mean distance from each of (a sample of) `a`'s points to its nearest point of `b`, metres.
fn mean_nearest(a: &[[f32; 3]], b: &[[f32; 3]]) -> f64 {
    let step = (a.len() / 400).max(1);
    let picked: Vec<&[f32; 3]> = a.iter().step_by(step).collect();
    let total: f64 = picked
        .iter()
        .map(|p| {
            b.iter()
                .map(|q| {
                    (0..3)
                        .map(|i| (p[i] - q[i]) as f64)
                        .map(|d| d * d)
                        .sum::<f64>()
                })
                .fold(f64::INFINITY, f64::min)
                .sqrt()
        })
        .sum();
    total / picked.len() as f64
}

#[test]
fn first_observation_of_an_episode_matches_its_recorded_demo() {
    for (name, seed) in [("reach_target", 3u64), ("take_plug_out", 5)] {
        let task = task_by_name(name).unwrap();
        let variation = 1;
        let run = record_expert(task, seed, variation, EnvOptions::default()).unwrap();
        let dir = std::env::temp_dir().join(format!("tvve-parity-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        write_episode(&dir, &run.record).unwrap();
        let episode = Episode::open(&dir).unwrap();
        let samples = episode_samples(&episode, name, &SampleOptions::default()).unwrap();
        let recorded = &samples[0];

        let mut env = Env::new(
            task_by_name(name).unwrap(),
            seed,
            variation,
            EnvOptions::default(),
        )
        .unwrap();
        let frame = env.observe().unwrap();
        let live = fuse_cameras(&frame, &SceneBounds::RLBENCH).unwrap();
        let gripper = gripper_state(&frame);

        let (n_live, n_rec) = (live.len() as f64, recorded.cloud.len() as f64);
        assert!(
            (n_live - n_rec).abs() / n_rec < 0.02,
            "{name}: {n_live} live points vs {n_rec} recorded"
        );
        let there = mean_nearest(live.xyz(), recorded.cloud.xyz());
        let back = mean_nearest(recorded.cloud.xyz(), live.xyz());
        assert!(
            there < 0.003 && back < 0.003,
            "{name}: clouds differ by {there:.4} / {back:.4} m on average"
        );
        let mean = |c: &[[f32; 3]]| {
            let s = c.iter().fold([0.0f64; 3], |a, p| {
                [a[0] + p[0] as f64, a[1] + p[1] as f64, a[2] + p[2] as f64]
            });
            s.map(|v| v / c.len() as f64)
        };
        let (ml, mr) = (mean(live.rgb()), mean(recorded.cloud.rgb()));
        for i in 0..3 {
            assert!(
                (ml[i] - mr[i]).abs() < 0.01,
                "{name}: mean colour {ml:?} vs {mr:?}"
            );
        }
        assert_eq!(
            gripper.open,
            recorded.proprio[0] > 0.5,
            "{name}: gripper open"
        );
        for i in 0..2 {
            assert!(
                (gripper.fingers[i] as f32 - recorded.proprio[1 + i]).abs() < 1e-3,
                "{name}: finger {i}: {:?} vs {:?}",
                gripper.fingers,
                recorded.proprio
            );
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
