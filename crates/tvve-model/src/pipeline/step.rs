//! One TVVE step: the teacher-forced training pass ([`Tvve::losses`]) and greedy inference
//! ([`Tvve::act`]). Host geometry (rendering, heatmap search, zoom) runs between the burn
//! modules; nothing of it is differentiated (as in RVT-2 and the official code), which is why
//! MVEP learns from PPO rewards and not from the supervised losses.

use std::time::Instant;

use burn::tensor::activation::softmax;
use burn::tensor::{Bool, Device, Int, Tensor, TensorData};
use rayon::prelude::*;
use tvve_geom::rotation::bins_to_quat;
use tvve_geom::{
    Camera, Cube, CubePoint, LookAtParams, Projection, SeededRng, Similarity, cube_cameras,
};
use tvve_render::{RenderOptions, most_likely_point};

use super::Tvve;
use super::inputs::{
    ActionTarget, Language, Observation, Prepared, mvep_points, prepare_stage1_batch,
    prepare_stage2,
};
use super::teacher::teacher_bins;
use super::types::{
    ActTrace, Action, LossTerms, StageTimings, StepOptions, StepOutput, ViewSource,
    zoomed_cameras_to_world,
};
use crate::head::Teacher;
use crate::layers::{int_tensor, to_vec};
use crate::losses::{
    class_cross_entropy, heatmap_cross_entropy, heatmap_target_entropy, rotation_cross_entropy,
};
use crate::mvep::{MvepOutput, POINT_FEATURES, VIEW_PARAMS, random_views, squash};
use crate::mvt::MvtInput;
use crate::{ModelConfig, ModelError};

struct Batch {
    proprio: Tensor<2>,
    language: Tensor<3>,
    language_pad: Tensor<2, Bool>,
    task: Tensor<1, Int>,
    task_ids: Vec<usize>,
}

impl Tvve {
    /// The device the parameters live on.
    pub fn device(&self) -> Device {
        use burn::module::Module;
        self.devices()
            .into_iter()
            .next()
            .expect("the model has parameters")
    }

    fn batch(&self, config: &ModelConfig, obs: &[Observation]) -> Result<Batch, ModelError> {
        let device = self.device();
        let b = obs.len();
        let l = config.text.max_tokens;
        let mut proprio = Vec::with_capacity(b * config.proprio_dim);
        let mut pad = Vec::with_capacity(b * l);
        let mut ids = Vec::new();
        let mut features = Vec::new();
        for (i, o) in obs.iter().enumerate() {
            if o.proprio.len() != config.proprio_dim {
                return Err(ModelError::input(
                    format!("observation[{i}].proprio"),
                    format!(
                        "length {} != proprio_dim {}",
                        o.proprio.len(),
                        config.proprio_dim
                    ),
                ));
            }
            if o.task >= config.num_tasks {
                return Err(ModelError::input(
                    format!("observation[{i}].task"),
                    format!("{} >= num_tasks {}", o.task, config.num_tasks),
                ));
            }
            proprio.extend_from_slice(&o.proprio);
            let (p, ok) = match (&o.language, &self.words) {
                (Language::Tokens { ids: t, pad: p }, Some(_)) => {
                    ids.extend_from_slice(t);
                    (p, t.len() == l)
                }
                (Language::Features { values, pad: p }, None) => {
                    features.extend_from_slice(values);
                    (p, values.len() == l * config.language_dim())
                }
                _ => {
                    return Err(ModelError::input(
                        format!("observation[{i}].language"),
                        "token ids need the learned text encoder, features need MiniLM",
                    ));
                }
            };
            if !ok || p.len() != l {
                return Err(ModelError::input(
                    format!("observation[{i}].language"),
                    format!("expected {l} tokens (text.max_tokens)"),
                ));
            }
            pad.extend_from_slice(p);
        }
        let language = match &self.words {
            Some(words) => words.forward(int_tensor(ids, [b, l], &device)),
            None => Tensor::from_data(
                TensorData::new(features, [b, l, config.language_dim()]),
                &device,
            ),
        };
        Ok(Batch {
            proprio: Tensor::from_data(TensorData::new(proprio, [b, config.proprio_dim]), &device),
            language,
            language_pad: Tensor::from_data(TensorData::new(pad, [b, l]), &device),
            task: int_tensor(obs.iter().map(|o| o.task as i64).collect(), [b], &device),
            task_ids: obs.iter().map(|o| o.task).collect(),
        })
    }

    fn mvt_input(&self, batch: &Batch, prepared: &[&Prepared]) -> MvtInput {
        MvtInput {
            images: images_tensor(prepared, &self.device()),
            proprio: batch.proprio.clone(),
            language: batch.language.clone(),
            language_pad: batch.language_pad.clone(),
            task: batch.task.clone(),
            task_ids: batch.task_ids.clone(),
        }
    }

    /// The stage-2 cameras of every sample, and MVEP's output for learned views.
    #[allow(clippy::type_complexity)]
    fn stage2_views(
        &self,
        config: &ModelConfig,
        zoomed: &[tvve_geom::PointCloud<Cube>],
        options: &StepOptions,
    ) -> Result<
        (
            Vec<Vec<Camera>>,
            Vec<Option<LookAtParams>>,
            Vec<[f32; VIEW_PARAMS]>,
            Option<MvepOutput>,
            Option<Tensor<3>>,
        ),
        ModelError,
    > {
        let k = config.mvep.views;
        let size = config.image_size;
        let ortho = Projection::Orthographic { half_width: 1.0 };
        let b = zoomed.len();
        let r_range = (config.mvep.r_min, config.mvep.r_max);
        let to_cameras = |params: &[LookAtParams]| -> Result<Vec<Camera>, ModelError> {
            params
                .iter()
                .map(|p| p.camera(ortho, size).map_err(ModelError::from))
                .collect()
        };
        match options.views {
            ViewSource::Fixed => {
                if k > 3 {
                    return Err(ModelError::input(
                        "mvep.views",
                        format!("fixed views exist for K <= 3, not {k}"),
                    ));
                }
                let cams: Vec<Camera> = cube_cameras(size)?.into_iter().take(k).collect();
                Ok((vec![cams; b], vec![None; b * k], Vec::new(), None, None))
            }
            ViewSource::Random => {
                let mut cams = Vec::with_capacity(b);
                let mut all = Vec::with_capacity(b * k);
                for i in 0..b {
                    let mut rng = SeededRng::new(mix(options.seed, 3, i));
                    let params = random_views(k, r_range, &mut rng);
                    cams.push(to_cameras(&params)?);
                    all.extend(params.into_iter().map(Some));
                }
                Ok((cams, all, Vec::new(), None, None))
            }
            ViewSource::Learned => {
                let n = config.mvep.points;
                let points: Vec<[f32; POINT_FEATURES]> = zoomed
                    .par_iter()
                    .enumerate()
                    .flat_map_iter(|(i, c)| mvep_points(c, n, mix(options.seed, 4, i)))
                    .collect();
                let points = Tensor::<3>::from_data(
                    TensorData::new(
                        points.into_iter().flatten().collect::<Vec<f32>>(),
                        [b, n, POINT_FEATURES],
                    ),
                    &self.device(),
                );
                let policy = self.mvep.forward(points.clone());
                let u = if options.sample_views {
                    policy.sample(&mut SeededRng::new(mix(options.seed, 5, 0)))
                } else {
                    policy.mode()
                };
                let params: Vec<LookAtParams> = u.iter().map(|u| squash(u, r_range)).collect();
                let cams = params
                    .chunks(k)
                    .map(to_cameras)
                    .collect::<Result<Vec<_>, _>>()?;
                Ok((
                    cams,
                    params.into_iter().map(Some).collect(),
                    u,
                    Some(policy),
                    Some(points),
                ))
            }
        }
    }

    /// The teacher-forced training pass over a batch: every loss per sample.
    pub fn losses(
        &self,
        config: &ModelConfig,
        observations: &[Observation],
        targets: &[ActionTarget],
        options: &StepOptions,
    ) -> Result<StepOutput, ModelError> {
        let b = observations.len();
        if b == 0 || targets.len() != b {
            return Err(ModelError::input(
                "batch",
                format!("{b} observations and {} targets", targets.len()),
            ));
        }
        let device = self.device();
        let size = config.image_size;
        let render = RenderOptions::rvt2(size);
        let batch = self.batch(config, observations)?;
        let cams1 = cube_cameras(size)?;
        let prep1 =
            prepare_stage1_batch(observations, Some(targets), &options.bounds, &cams1, render)?;
        let refs1: Vec<&Prepared> = prep1.iter().map(|(p, _)| p).collect();
        let out1 = self.mvt1.forward(self.mvt_input(&batch, &refs1));
        let (t1, v1) = target_tensors(&refs1, &device);
        let floor1 = heatmap_target_entropy(t1.clone(), v1.clone());
        let coarse = heatmap_cross_entropy(out1.heatmaps, t1, v1);

        // Zoom around the ground truth (+ noise), as RVT-2 trains stage 2.
        let mut centres = Vec::with_capacity(b);
        for (i, ((_, to_cube), t)) in prep1.iter().zip(targets).enumerate() {
            let mut c = to_cube.apply(t.position).xyz;
            if options.zoom_noise {
                let mut rng = SeededRng::new(mix(options.seed, 1, i));
                for v in &mut c {
                    *v += rng.uniform(-config.zoom_noise, config.zoom_noise);
                }
            }
            centres.push(CubePoint::new(c));
        }
        let zooms = centres
            .iter()
            .map(|c| Similarity::zoom(*c, config.zoom))
            .collect::<Result<Vec<_>, _>>()?;
        let zoomed: Vec<_> = prep1
            .par_iter()
            .zip(&zooms)
            .map(|((p, _), z)| z.apply_cloud(&p.cloud))
            .collect();
        let (cams2, view_params, view_samples, policy, mvep_input) =
            self.stage2_views(config, &zoomed, options)?;
        let prep2 = prep1
            .par_iter()
            .zip(&zooms)
            .zip(&cams2)
            .zip(targets)
            .map(|((((p, to_cube), z), cams), t)| {
                prepare_stage2(&p.cloud, z, Some(to_cube.apply(t.position)), cams, render)
            })
            .collect::<Result<Vec<_>, _>>()?;
        let refs2: Vec<&Prepared> = prep2.iter().collect();
        let (features, moe2) = self.mvt2.encode(self.mvt_input(&batch, &refs2));
        let stage1_point = points_tensor(&centres, &device);
        let fine_heatmaps =
            self.head
                .stage2_heatmaps(&self.mvt2, features.clone(), stage1_point.clone());
        let (t2, v2) = target_tensors(&refs2, &device);
        let floor2 = heatmap_target_entropy(t2.clone(), v2.clone());
        let fine = heatmap_cross_entropy(fine_heatmaps.clone(), t2, v2);
        let centre_px = size as f64 / 2.0;
        let pixels: Vec<(f64, f64)> = prep2
            .iter()
            .flat_map(|p| {
                p.target_pixels
                    .iter()
                    .map(|px| px.unwrap_or((centre_px, centre_px)))
            })
            .collect();
        let bins = int_tensor(
            targets
                .iter()
                .flat_map(|t| t.rotation_bins.map(|v| v as i64))
                .collect(),
            [b, 3],
            &device,
        );
        let grip = int_tensor(
            targets.iter().map(|t| t.gripper_open as i64).collect(),
            [b],
            &device,
        );
        let col = int_tensor(
            targets.iter().map(|t| t.ignore_collisions as i64).collect(),
            [b],
            &device,
        );
        for (i, t) in targets.iter().enumerate() {
            if t.rotation_bins
                .iter()
                .any(|&v| v >= config.head.rotation_bins)
            {
                return Err(ModelError::input(
                    format!("target[{i}].rotation_bins"),
                    format!(
                        "{:?} has a bin >= {}",
                        t.rotation_bins, config.head.rotation_bins
                    ),
                ));
            }
        }
        let fed: Vec<i64> = targets
            .iter()
            .enumerate()
            .flat_map(|(i, t)| {
                let noise = options
                    .teacher_noise
                    .then_some(config.head.teacher_noise_bins);
                teacher_bins(
                    t.rotation_bins,
                    config.head.rotation_bins,
                    noise.unwrap_or(0),
                    mix(options.seed, 6, i),
                )
            })
            .map(|v| v as i64)
            .collect();
        let teacher = Teacher {
            rotation: int_tensor(fed, [b, 3], &device),
            gripper: grip.clone(),
        };
        let logits = self
            .head
            .discrete(features, stage1_point, &pixels, Some(&teacher));
        let routing = [out1.moe.stats.clone(), moe2.stats.clone()];
        let moe = out1.moe.merge(moe2);
        Ok(StepOutput {
            losses: LossTerms {
                coarse,
                fine,
                rotation: rotation_cross_entropy(logits.rotation, bins),
                gripper: class_cross_entropy(logits.gripper, grip),
                collision: class_cross_entropy(logits.collision, col),
                moe: moe.total(),
                heatmap_floor: floor1.clone() + floor2,
                coarse_floor: floor1,
            },
            routing,
            policy,
            view_samples,
            mvep_input,
            view_params,
            fine_heatmaps,
        })
    }

    /// Greedy inference for one observation: the action in the world frame.
    pub fn act(
        &self,
        config: &ModelConfig,
        observation: &Observation,
        options: &StepOptions,
    ) -> Result<Action, ModelError> {
        Ok(self.act_traced(config, observation, options)?.0)
    }

    /// [`Tvve::act`] with what the policy saw: both stages' rendered views and heatmaps (for
    /// figures and debugging; they are computed anyway, so this costs nothing extra).
    pub fn act_traced(
        &self,
        config: &ModelConfig,
        observation: &Observation,
        options: &StepOptions,
    ) -> Result<(Action, ActTrace), ModelError> {
        crate::fused::on_compute_pool(|| self.act_traced_on_pool(config, observation, options))
    }

    fn act_traced_on_pool(
        &self,
        config: &ModelConfig,
        observation: &Observation,
        options: &StepOptions,
    ) -> Result<(Action, ActTrace), ModelError> {
        let mut timings = StageTimings::default();
        let device = self.device();
        let size = config.image_size;
        let render = RenderOptions::rvt2(size);
        let obs = std::slice::from_ref(observation);
        let batch = self.batch(config, obs)?;

        let t = Instant::now();
        let cams1 = cube_cameras(size)?;
        let (prep1, to_cube) = prepare_stage1_batch(obs, None, &options.bounds, &cams1, render)?
            .pop()
            .expect("one observation");
        timings.stage1_render = ms(t);

        let t = Instant::now();
        let out1 = self.mvt1.forward(self.mvt_input(&batch, &[&prep1]));
        let ts = Instant::now();
        let (p1, heatmaps1) = search(out1.heatmaps, &cams1, config.search_grid)?;
        timings.search = ms(ts);
        timings.mvt1 = ms(t);

        let t = Instant::now();
        let zoom = Similarity::zoom(p1, config.zoom)?;
        let zoomed = zoom.apply_cloud(&prep1.cloud);
        let (mut cams2, view_params, _, _, _) =
            self.stage2_views(config, std::slice::from_ref(&zoomed), options)?;
        let cams2 = cams2.pop().expect("one sample");
        timings.mvep = ms(t);

        let t = Instant::now();
        let prep2 = prepare_stage2(&prep1.cloud, &zoom, None, &cams2, render)?;
        timings.stage2_render = ms(t);

        let t = Instant::now();
        let (features, _) = self.mvt2.encode(self.mvt_input(&batch, &[&prep2]));
        let stage1_point = points_tensor(&[p1], &device);
        let hm2 = self
            .head
            .stage2_heatmaps(&self.mvt2, features.clone(), stage1_point.clone());
        let ts = Instant::now();
        let (p2, heatmaps2) = search(hm2, &cams2, config.search_grid)?;
        timings.search += ms(ts);
        let centre_px = size as f64 / 2.0;
        let pixels: Vec<(f64, f64)> = cams2
            .iter()
            .map(|c| {
                c.project(nalgebra::Vector3::from(p2.xyz))
                    .map(|ip| (ip.u, ip.v))
                    .unwrap_or((centre_px, centre_px))
            })
            .collect();
        let logits = self.head.discrete(features, stage1_point, &pixels, None);
        let bins: Vec<i64> =
            crate::head::argmax_rows(logits.rotation.reshape([3, config.head.rotation_bins]));
        let grip = crate::head::argmax_rows(logits.gripper)[0] == 1;
        let col = crate::head::argmax_rows(logits.collision)[0] == 1;
        timings.mvt2_head = ms(t);

        let to_world = to_cube.inverse();
        let position = to_world.apply(zoom.inverse().apply(p2)).xyz;
        let rotation = bins_to_quat([bins[0], bins[1], bins[2]])?;
        let cameras_world = zoomed_cameras_to_world(&cams2, &zoom, &to_world)
            .iter()
            .map(|c| *c.camera_to_world())
            .collect();
        let trace = ActTrace {
            stage1_cameras: cams1,
            stage1_images: prep1.images,
            stage1_heatmaps: heatmaps1,
            stage2_images: prep2.images,
            stage2_heatmaps: heatmaps2,
            cube_to_world: to_world,
            zoom,
        };
        let action = Action {
            position,
            rotation_xyzw: rotation.to_xyzw(),
            gripper_open: grip,
            ignore_collisions: col,
            rotation_bins: [bins[0] as usize, bins[1] as usize, bins[2] as usize],
            stage1_point: to_world.apply(p1).xyz,
            cameras: cams2,
            view_params,
            cameras_world,
            timings,
        };
        Ok((action, trace))
    }
}

/// The most likely point of one sample's heatmap logits `[1, V, H, W]`, and the per-view
/// probabilities it was found in.
fn search(
    logits: Tensor<4>,
    cameras: &[Camera],
    grid: usize,
) -> Result<(CubePoint, Vec<Vec<f32>>), ModelError> {
    let [_, v, h, w] = logits.dims();
    let probs = to_vec(softmax(logits.reshape([v, h * w]), 1));
    let maps: Vec<&[f32]> = probs.chunks(h * w).collect();
    let best = most_likely_point(&maps, cameras, grid)?;
    let point = CubePoint::new([best.point.x, best.point.y, best.point.z]);
    Ok((point, maps.into_iter().map(<[f32]>::to_vec).collect()))
}

fn images_tensor(prepared: &[&Prepared], device: &Device) -> Tensor<5> {
    let first = &prepared[0].images;
    let (v, h, w) = (first.views(), first.height(), first.width());
    let mut data = Vec::with_capacity(prepared.len() * first.data().len());
    for p in prepared {
        data.extend_from_slice(p.images.data());
    }
    Tensor::from_data(
        TensorData::new(data, [prepared.len(), v, super::INPUT_CHANNELS, h, w]),
        device,
    )
}

/// Target distributions `[batch, views, H * W]` and visibility `[batch, views]`.
fn target_tensors(prepared: &[&Prepared], device: &Device) -> (Tensor<3>, Tensor<2>) {
    let first = &prepared[0].images;
    let (v, n) = (first.views(), first.width() * first.height());
    let b = prepared.len();
    let mut maps = vec![0f32; b * v * n];
    let mut visible = vec![0f32; b * v];
    for (i, p) in prepared.iter().enumerate() {
        for (j, t) in p.targets.iter().flatten().enumerate() {
            if let Some(m) = t.map() {
                maps[(i * v + j) * n..(i * v + j + 1) * n].copy_from_slice(m);
                visible[i * v + j] = 1.0;
            }
        }
    }
    (
        Tensor::from_data(TensorData::new(maps, [b, v, n]), device),
        Tensor::from_data(TensorData::new(visible, [b, v]), device),
    )
}

fn points_tensor(points: &[CubePoint], device: &Device) -> Tensor<2> {
    let values: Vec<f32> = points
        .iter()
        .flat_map(|p| p.xyz.map(|v| v as f32))
        .collect();
    Tensor::from_data(TensorData::new(values, [points.len(), 3]), device)
}

/// A per-purpose, per-sample seed.
fn mix(seed: u64, purpose: u64, index: usize) -> u64 {
    SeededRng::derive_seed(seed, purpose, index as u64)
}

fn ms(t: Instant) -> f64 {
    t.elapsed().as_secs_f64() * 1e3
}
