//! TaskMoE routing follows the task-gate matrix; MVEP samples stay in range and its
//! log-probability is the closed-form Gaussian.

use burn::module::Param;
use burn::tensor::{Device, Int, Tensor, TensorData};
use tvve_geom::SeededRng;
use tvve_model::ModelConfig;
use tvve_model::mvep::{Mvep, VIEW_PARAMS, squash};
use tvve_model::taskmoe::TaskMoe;

#[test]
fn tasks_whose_gate_rows_differ_route_to_different_gates() {
    let config = ModelConfig::small();
    let device = Device::flex();
    device.seed(5);
    let mut moe = TaskMoe::new(&config, &device);
    let gates = config.moe.gates;
    // Task 0 strongly prefers gate 0, task 1 gate 2.
    let mut a = vec![-20.0f32; config.num_tasks * gates];
    a[0] = 20.0;
    a[gates + 2] = 20.0;
    moe.task_gates = Param::from_tensor(Tensor::from_data(
        TensorData::new(a, [config.num_tasks, gates]),
        &device,
    ));
    let (b, s, l, d) = (2, 40, 5, config.width);
    let x = Tensor::<3>::random(
        [b, s, d],
        burn::tensor::Distribution::Normal(0.0, 1.0),
        &device,
    );
    let text = Tensor::<3>::random(
        [b, l, d],
        burn::tensor::Distribution::Normal(0.0, 1.0),
        &device,
    );
    let pad = Tensor::from_data(TensorData::new(vec![false; b * l], [b, l]), &device);
    let task = Tensor::<1, Int>::from_ints([0, 1], &device);
    let (y, aux) = moe.forward(x.clone(), text, pad, task, &[0, 1]);
    assert_eq!(y.dims(), [b, s, d]);
    let st = &aux.stats;
    assert_eq!(
        st.gate_usage(0)[0],
        1.0,
        "task 0 gates {:?}",
        st.gate_usage(0)
    );
    assert_eq!(
        st.gate_usage(1)[2],
        1.0,
        "task 1 gates {:?}",
        st.gate_usage(1)
    );
    // Capacity: with every token on one gate, only ceil(1.25 * 40 / 4) = 13 per sample pass;
    // the rest keep their input unchanged (residual path).
    assert_eq!(st.dropped_at_gate, 2 * (40 - 13));
    let (x, y) = (
        x.try_into_vec_as::<f32>().unwrap(),
        y.try_into_vec_as::<f32>().unwrap(),
    );
    let last_token = (s - 1) * d..s * d;
    assert_eq!(
        x[last_token.clone()],
        y[last_token],
        "overflow token must pass unchanged"
    );
}

#[test]
fn mvep_samples_lie_in_range_and_log_prob_is_the_closed_form_gaussian() {
    let config = ModelConfig::small();
    let device = Device::flex();
    device.seed(9);
    let mvep = Mvep::new(&config, &device);
    let b = 2;
    let points = Tensor::<3>::random(
        [b, 300, 6],
        burn::tensor::Distribution::Normal(0.0, 3.0),
        &device,
    );
    let out = mvep.forward(points);
    let k = config.mvep.views;
    assert_eq!(out.mean.dims(), [b, k, VIEW_PARAMS]);
    let mut rng = SeededRng::new(1);
    let u = out.sample(&mut rng);
    assert_eq!(u.len(), b * k);
    let r = (config.mvep.r_min, config.mvep.r_max);
    // Far tails too: squashing after sampling keeps every camera valid.
    for s in u.iter().chain([[40.0f32; 5], [-40.0f32; 5]].iter()) {
        let p = squash(s, r);
        assert!((0.0..=std::f64::consts::PI).contains(&p.theta));
        assert!((0.0..=std::f64::consts::TAU).contains(&p.phi));
        assert!((r.0..=r.1).contains(&p.r), "{}", p.r);
        assert!((0.0..=std::f64::consts::PI).contains(&p.theta_up));
        assert!((0.0..=std::f64::consts::TAU).contains(&p.phi_up));
    }
    let logp = out.log_prob(&u).try_into_vec_as::<f32>().unwrap();
    let mean = out.mean.clone().try_into_vec_as::<f32>().unwrap();
    let log_std = out.log_std.clone().try_into_vec_as::<f32>().unwrap();
    for (i, &got) in logp.iter().enumerate() {
        let mut expected = 0.0f64;
        for j in 0..k * VIEW_PARAMS {
            let idx = i * k * VIEW_PARAMS + j;
            let (m, ls) = (mean[idx] as f64, log_std[idx] as f64);
            let x = u[idx / VIEW_PARAMS][idx % VIEW_PARAMS] as f64;
            let sd = ls.exp();
            expected += -(x - m).powi(2) / (2.0 * sd * sd)
                - sd.ln()
                - 0.5 * (2.0 * std::f64::consts::PI).ln();
        }
        assert!(
            (got as f64 - expected).abs() < 1e-3 * expected.abs().max(1.0),
            "{got} vs {expected}"
        );
    }
    // Same seed, same samples.
    assert_eq!(out.sample(&mut SeededRng::new(1)), u);
}

/// A new MVEP's mode is (within a few degrees) stage 1's cube views, whatever its input, so
/// stage 2 explores from the views MVT-2 was trained on.
#[test]
fn a_new_mvep_looks_from_the_fixed_cube_views() {
    use nalgebra::Vector3;
    use tvve_geom::{CubeView, look_at};
    let config = ModelConfig::small();
    let device = Device::flex();
    device.seed(4);
    let mvep = Mvep::new(&config, &device);
    let r = (config.mvep.r_min, config.mvep.r_max);
    let points = Tensor::<3>::random(
        [3, 200, 6],
        burn::tensor::Distribution::Normal(0.0, 2.0),
        &device,
    );
    let mode = mvep.forward(points).mode();
    assert_eq!(mode.len(), 3 * config.mvep.views);
    for (i, u) in mode.iter().enumerate() {
        let view = CubeView::ALL[i % config.mvep.views];
        let got = squash(u, r).pose().unwrap();
        let want = look_at(view.eye(), Vector3::zeros(), view.up()).unwrap();
        let deg = got.rotation.angle_to(want.rotation).to_degrees();
        assert!(deg < 8.0, "{view:?}: {deg:.2} deg from the cube view");
        // The eye is where the cube view's is, up to the radius range.
        let dir = (got.translation.normalize() - view.eye().normalize()).norm();
        assert!(dir < 0.15, "{view:?}: eye direction off by {dir:.3}");
    }
    // Past the third view: the same three, turned about z, never a repeat.
    let six = tvve_model::mvep::initial_views(6, r);
    assert_eq!(six.len(), 6);
    for i in 0..3 {
        assert_ne!(six[i], six[i + 3]);
    }
}
