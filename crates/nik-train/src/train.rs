//! The training loop (SPEC 3): split, normalisation, seeded shuffles,
//! data-parallel gradients, schedules, early stopping and export.

use std::time::Instant;

use burn::module::Module;
use burn::optim::GradientsParams;
use burn::tensor::{Device, Tensor, TensorData};
use nik_data::Dataset;
use nik_infer::{Activation, FORMAT_VERSION, Model, ModelMeta, OutputMode};
use nik_kinematics::Robot;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::Serialize;
use serde_json::json;

use crate::config::{LossKind, Protocol, TrainConfig, TrainDevice, TrainRows};
use crate::error::TrainError;
use crate::keras::KerasConfig;
use crate::loss::{elementwise, loss_sum};
use crate::net::{Init, LayerTensors, Mlp, forward_layers, to_vec};
use crate::rows::{Prepared, STREAM_INIT, STREAM_SHUFFLE, derive_seed, prepare, shuffle};
use crate::schedule::LrSchedule;

/// One epoch of training, as reported to the callback and in the history.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EpochRecord {
    /// 1-based.
    pub epoch: usize,
    /// Mean training loss over the epoch's batches (in the units of the
    /// network's outputs: standardised under `nik`, radians under `seed`).
    pub train_loss: f64,
    /// Loss on the validation rows after the epoch (units as `train_loss`).
    pub val_loss: f64,
    /// Validation mean absolute joint error, radians (de-normalised): what
    /// early stopping watches.
    pub val_mae_rad: f64,
    /// Learning rate of the epoch's last batch.
    pub lr: f64,
    /// Wall-clock seconds of the epoch (training and validation).
    pub seconds: f64,
}

/// The result of [`train`].
#[derive(Debug, Clone)]
pub struct TrainOutcome {
    /// The weights of the epoch with the lowest validation joint error.
    pub model: Model,
    pub history: Vec<EpochRecord>,
    /// 1-based epoch whose weights `model` holds.
    pub best_epoch: usize,
    /// Whether early stopping ended the run before `epochs`.
    pub stopped_early: bool,
    /// Wall-clock seconds of the whole run.
    pub seconds: f64,
}

/// Rows of the validation set in which errors are computed at once.
const EVAL_CHUNK: usize = 4096;

fn check_config(robot: &Robot, data: &Dataset, cfg: &TrainConfig) -> Result<(), TrainError> {
    cfg.validate()?;
    if data.dof() != robot.dof() {
        return Err(TrainError::DofMismatch {
            dataset: data.dof(),
            robot: robot.dof(),
            robot_name: robot.name().to_string(),
        });
    }
    let width = data.width();
    if let Some(i) = data.values().iter().position(|v| !v.is_finite()) {
        return Err(TrainError::NonFinite {
            row: i / width,
            column: data.column_names()[i % width].clone(),
            value: data.values()[i],
        });
    }
    Ok(())
}

/// SPEC 3 early stopping on the validation joint MAE: an epoch counts as
/// an improvement only if it beats the last counted value by at least
/// `min_delta` (as Keras does); `patience` epochs in a row without one stop
/// the run. (Which weights are kept — those of the lowest value — is the
/// caller's business, unlike Keras's `restore_best_weights`.)
#[derive(Debug, Clone)]
pub(crate) struct EarlyStopping {
    patience: usize,
    min_delta: f64,
    reference: f64,
    wait: usize,
}

impl EarlyStopping {
    pub(crate) fn new(patience: usize, min_delta: f64) -> EarlyStopping {
        EarlyStopping {
            patience,
            min_delta,
            reference: f64::INFINITY,
            wait: 0,
        }
    }

    /// Feeds one epoch's value; true when training should stop.
    pub(crate) fn update(&mut self, value: f64) -> bool {
        if value < self.reference - self.min_delta {
            self.reference = value;
            self.wait = 0;
            false
        } else {
            self.wait += 1;
            self.wait >= self.patience
        }
    }

    /// Epochs since the last counted improvement.
    pub(crate) fn wait(&self) -> usize {
        self.wait
    }
}

/// Where the tensors live.
struct Hardware {
    /// Autodiff device for training.
    train: Device,
    /// Plain device for validation.
    inner: Device,
    /// Whether the activations use [`crate::fused`] (flex only).
    fused: bool,
    /// Parts each batch is split into (one per thread on the CPU).
    parts: usize,
}

fn hardware(device: TrainDevice, threads: usize) -> Result<Hardware, TrainError> {
    match device {
        TrainDevice::Cpu => Ok(Hardware {
            train: Device::flex().autodiff(),
            inner: Device::flex(),
            fused: true,
            parts: threads,
        }),
        #[cfg(feature = "cuda")]
        TrainDevice::Cuda => Ok(gpu(Device::cuda(0))),
        #[cfg(feature = "wgpu")]
        TrainDevice::Wgpu => Ok(gpu(Device::wgpu(burn::tensor::DeviceKind::DefaultDevice))),
        #[allow(unreachable_patterns)] // all GPU kinds compiled in
        other => Err(TrainError::Config {
            field: "device",
            value: other.name().into(),
            reason: format!("needs nik-train built with the `{}` feature", other.name()),
        }),
    }
}

/// A GPU: burn's own activations, one part per batch (the GPU parallelises).
#[cfg(any(feature = "cuda", feature = "wgpu"))]
fn gpu(device: Device) -> Hardware {
    Hardware {
        train: device.clone().autodiff(),
        inner: device,
        fused: false,
        parts: 1,
    }
}

/// The threads a config asks for (0 = all available cores).
pub(crate) fn resolve_threads(threads: usize) -> usize {
    if threads == 0 {
        std::thread::available_parallelism().map_or(1, |n| n.get())
    } else {
        threads
    }
}

/// Copies `rows` rows of width `w` selected by `idx` out of `src`.
fn gather(src: &[f32], w: usize, idx: &[usize], out: &mut Vec<f32>) {
    out.clear();
    for &i in idx {
        out.extend_from_slice(&src[i * w..(i + 1) * w]);
    }
}

fn tensor2(v: Vec<f32>, rows: usize, cols: usize, dev: &Device) -> Tensor<2> {
    Tensor::from_data(TensorData::new(v, [rows, cols]), dev)
}

/// One part of a batch: loss sum and gradients w.r.t. every layer tensor.
struct PartGrads {
    loss_sum: f64,
    grads: Vec<(Tensor<2>, Tensor<1>)>,
}

/// Forward and backward of one part of a batch on fresh leaves that share
/// the parameters' storage, so parts on different threads build separate
/// autodiff graphs. The loss is `sum / batch_elements` so that the part
/// gradients add up to the gradient of the batch mean.
/// A loss on the tool position the predicted joints reach:
/// `weight * |FK(q) - p|² / scale²` per row, averaged like the joint loss.
/// Its gradient with respect to the network output is computed on the host
/// from the Jacobian (`2 weight J^T e / scale²`, chained through the output
/// standardisation) and enters burn's graph as `sum(output * gradient)`.
pub(crate) struct PositionLoss<'a> {
    pub(crate) robot: &'a Robot,
    pub(crate) norm: &'a nik_infer::Normalisation,
    pub(crate) mode: OutputMode,
    pub(crate) weight: f64,
    /// Length that makes the position error comparable to a standardised
    /// joint error: the arm's reach times the mean output std.
    pub(crate) scale: f64,
}

impl PositionLoss<'_> {
    /// Loss sum and `d loss_sum / d output` of `rows` rows with normalised
    /// inputs `x` and network outputs `out` (both row-major, f32).
    pub(crate) fn loss_and_gradient(&self, x: &[f32], out: &[f32], grad: &mut Vec<f32>) -> f64 {
        let n = self.norm.output_mean.len();
        let inputs = 3 + n;
        let rows = out.len() / n;
        let mut q = [0.0f64; nik_kinematics::MAX_JOINTS];
        let mut jac = [0.0f64; 3 * nik_kinematics::MAX_JOINTS];
        let input = |r: usize, c: usize| {
            x[r * inputs + c] as f64 * self.norm.input_std[c] as f64
                + self.norm.input_mean[c] as f64
        };
        grad.clear();
        let k = self.weight / (self.scale * self.scale);
        let mut total = 0.0;
        for r in 0..rows {
            for j in 0..n {
                q[j] = out[r * n + j] as f64 * self.norm.output_std[j] as f64
                    + self.norm.output_mean[j] as f64;
                if self.mode == OutputMode::Residual {
                    q[j] += input(r, 3 + j);
                }
            }
            let Ok(p) = self.robot.fk_jacobian(&q[..n], &mut jac[..3 * n]) else {
                grad.extend(std::iter::repeat_n(0.0, n));
                continue;
            };
            let e = [p[0] - input(r, 0), p[1] - input(r, 1), p[2] - input(r, 2)];
            total += k * (e[0] * e[0] + e[1] * e[1] + e[2] * e[2]);
            for j in 0..n {
                let dq = 2.0 * k * (0..3).map(|i| jac[i * n + j] * e[i]).sum::<f64>();
                grad.push((dq * self.norm.output_std[j] as f64) as f32);
            }
        }
        total
    }
}

#[allow(clippy::too_many_arguments)]
fn part_gradients(
    layers: &[LayerTensors],
    act: Activation,
    fused: bool,
    loss: LossKind,
    x: Tensor<2>,
    y: Tensor<2>,
    batch_elements: usize,
    position: Option<(&PositionLoss, &[f32])>,
) -> PartGrads {
    let leaves: Vec<LayerTensors> = layers
        .iter()
        .map(|(w, b)| {
            (
                w.clone().detach().require_grad(),
                b.clone().detach().require_grad(),
            )
        })
        .collect();
    let pred = forward_layers(&leaves, act, fused, x);
    let joint = loss_sum(loss, pred.clone(), y).div_scalar(batch_elements as f64);
    // The position term's value per batch element, so that the reported
    // loss is the joint loss plus the position loss (both batch means).
    let mut position_sum = 0.0;
    let l = match position {
        Some((pos, x_host)) => {
            let out = to_vec(pred.clone().into_data());
            let mut g = Vec::with_capacity(out.len());
            let dof = pos.norm.output_mean.len();
            let rows = batch_elements / dof;
            position_sum = pos.loss_and_gradient(x_host, &out, &mut g) * dof as f64;
            let [r, c] = pred.dims();
            let g = Tensor::<2>::from_data(TensorData::new(g, [r, c]), &pred.device())
                .div_scalar(rows as f64);
            joint.clone() + (pred * g).sum()
        }
        None => joint.clone(),
    };
    let grads = l.backward();
    let loss_sum = f64::from(to_vec(joint.into_data())[0]) * batch_elements as f64 + position_sum;
    let grads = leaves
        .iter()
        .map(|(w, b)| {
            (
                w.grad(&grads).expect("every weight takes part in the loss"),
                b.grad(&grads).expect("every bias takes part in the loss"),
            )
        })
        .collect();
    PartGrads { loss_sum, grads }
}

/// Validation: loss (standardised), joint MAE (rad) and, for the final
/// model, the predicted joints (de-normalised, f64, row-major).
struct Evaluation {
    loss: f64,
    mae_rad: f64,
    joints: Option<Vec<f64>>,
}

fn evaluate(
    model: &Mlp,
    prep: &Prepared,
    data: &Dataset,
    cfg: &TrainConfig,
    hw: &Hardware,
    keep_joints: bool,
) -> Evaluation {
    let dev = &hw.inner;
    let (inputs, dof) = (prep.inputs, prep.dof);
    let n = prep.val_rows.len();
    let valid = model.valid();
    let layers = valid.tensors();
    let mut loss_total = 0.0;
    let mut abs_total = 0.0;
    let mut joints = keep_joints.then(|| Vec::with_capacity(n * dof));
    let norm = &prep.norm;
    let mut start = 0;
    while start < n {
        let end = (start + EVAL_CHUNK).min(n);
        let rows = end - start;
        let x = tensor2(
            prep.val_x[start * inputs..end * inputs].to_vec(),
            rows,
            inputs,
            dev,
        );
        let y = tensor2(prep.val_y[start * dof..end * dof].to_vec(), rows, dof, dev);
        let pred = forward_layers(&layers, cfg.activation, hw.fused, x);
        let l = elementwise(cfg.loss, pred.clone() - y).sum();
        loss_total += f64::from(to_vec(l.into_data())[0]);
        let pred = to_vec(pred.into_data());
        for (k, &row) in prep.val_rows[start..end].iter().enumerate() {
            let r = data.row(row);
            for j in 0..dof {
                let mut q = pred[k * dof + j] as f64 * norm.output_std[j] as f64
                    + norm.output_mean[j] as f64;
                if cfg.output_mode == OutputMode::Residual {
                    q += r[3 + j];
                }
                abs_total += (q - r[3 + dof + j]).abs();
                if let Some(js) = joints.as_mut() {
                    js.push(q);
                }
            }
        }
        start = end;
    }
    let elements = (n * dof) as f64;
    Evaluation {
        loss: loss_total / elements,
        mae_rad: abs_total / elements,
        joints,
    }
}

/// Trains the network of `cfg` on `data` for `robot` (SPEC 3) and returns
/// the model of the epoch with the lowest validation joint error.
///
/// `on_epoch` is called after every epoch (for progress output).
///
/// Errors: a config value out of range, a dataset whose joint count is not
/// the robot's, a non-finite value, too few rows for a non-empty training
/// and validation split, or a run whose loss is non-finite from the first
/// epoch on.
pub fn train(
    robot: &Robot,
    data: &Dataset,
    cfg: &TrainConfig,
    on_epoch: &mut dyn FnMut(&EpochRecord),
) -> Result<TrainOutcome, TrainError> {
    check_config(robot, data, cfg)?;
    let threads = resolve_threads(cfg.threads);
    // A private pool: the part gradients and flex's own matmul threading run
    // on exactly `threads` threads (everything numeric runs inside
    // `pool.install`), which is what makes runs reproducible.
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| TrainError::ThreadPool(e.to_string()))?;
    train_in_pool(robot, data, cfg, threads, &pool, on_epoch)
}

fn train_in_pool(
    robot: &Robot,
    data: &Dataset,
    cfg: &TrainConfig,
    threads: usize,
    pool: &rayon::ThreadPool,
    on_epoch: &mut dyn FnMut(&EpochRecord),
) -> Result<TrainOutcome, TrainError> {
    let started = Instant::now();
    let mut prep = prepare(data, cfg)?;
    let (inputs, dof) = (prep.inputs, prep.dof);
    let fresh_rows = match cfg.rows {
        TrainRows::Dataset => None,
        TrainRows::Fresh => Some(cfg.fresh_rows.unwrap_or(prep.train_x.len() / inputs)),
    };
    if let Some(rows) = fresh_rows {
        pool.install(|| prep.draw_fresh(robot, rows, &cfg.fresh_eps, cfg.seed, 0))?;
    }
    let hw = hardware(cfg.device, threads)?;
    let dev = hw.train.clone();
    let mut sizes = vec![inputs];
    sizes.extend(&cfg.hidden);
    sizes.push(dof);
    let init = match cfg.protocol {
        Protocol::Seed => Init::Glorot,
        Protocol::Nik => Init::PyTorch,
    };
    let mut model = Mlp::init(&sizes, derive_seed(cfg.seed, STREAM_INIT), init, &dev);
    let mut optim = KerasConfig::new(cfg.optimizer).module_optimizer();
    let lr = cfg.resolved_lr();
    let n_train = prep.train_x.len() / inputs;
    let steps_per_epoch = n_train.div_ceil(cfg.batch);
    let mut schedule = LrSchedule::new(cfg.schedule, lr, cfg.epochs, steps_per_epoch);
    let mut order: Vec<usize> = (0..n_train).collect();
    let mut ema = cfg.ema.map(|_| model.clone());
    let norm = prep.norm.clone();
    let position = (cfg.position_loss > 0.0).then(|| PositionLoss {
        robot,
        norm: &norm,
        mode: cfg.output_mode,
        weight: cfg.position_loss,
        scale: robot.summed_reach() * norm.output_std.iter().map(|&s| s as f64).sum::<f64>()
            / dof as f64,
    });
    let mut shuffle_rng = ChaCha8Rng::seed_from_u64(derive_seed(cfg.seed, STREAM_SHUFFLE));
    let (mut bx, mut by) = (Vec::new(), Vec::new());

    let mut history = Vec::new();
    let mut best: Option<(usize, f64, Mlp)> = None;
    let mut stopper = EarlyStopping::new(cfg.patience, cfg.min_delta);
    let mut stopped_early = false;
    let mut step = 0usize;

    for epoch in 1..=cfg.epochs {
        let t0 = Instant::now();
        if let Some(rows) = fresh_rows
            && epoch > 1
        {
            pool.install(|| prep.draw_fresh(robot, rows, &cfg.fresh_eps, cfg.seed, epoch - 1))?;
        }
        shuffle(&mut order, &mut shuffle_rng);
        let mut loss_total = 0.0;
        let mut batch_lr = lr;
        for batch in order.chunks(cfg.batch) {
            let rows = batch.len();
            batch_lr = schedule.lr(step);
            step += 1;
            gather(&prep.train_x, inputs, batch, &mut bx);
            gather(&prep.train_y, dof, batch, &mut by);
            let layers = model.tensors();
            let parts = hw.parts.min(rows);
            let per = rows.div_ceil(parts);
            let chunks: Vec<(Tensor<2>, Tensor<2>, &[f32])> = (0..rows)
                .step_by(per)
                .map(|s| {
                    let e = (s + per).min(rows);
                    (
                        tensor2(bx[s * inputs..e * inputs].to_vec(), e - s, inputs, &dev),
                        tensor2(by[s * dof..e * dof].to_vec(), e - s, dof, &dev),
                        &bx[s * inputs..e * inputs],
                    )
                })
                .collect();
            let elements = rows * dof;
            let results: Vec<PartGrads> = pool.install(|| {
                use rayon::prelude::*;
                chunks
                    .into_par_iter()
                    .map(|(x, y, xh)| {
                        part_gradients(
                            &layers,
                            cfg.activation,
                            hw.fused,
                            cfg.loss,
                            x,
                            y,
                            elements,
                            position.as_ref().map(|p| (p, xh)),
                        )
                    })
                    .collect()
            });
            // Sum the parts in a fixed order (rayon's collect keeps it).
            let mut it = results.into_iter();
            let first = it.next().expect("at least one part");
            loss_total += first.loss_sum;
            let mut sums = first.grads;
            for part in it {
                loss_total += part.loss_sum;
                for ((sw, sb), (w, b)) in sums.iter_mut().zip(part.grads) {
                    *sw = sw.clone() + w;
                    *sb = sb.clone() + b;
                }
            }
            let mut grads = GradientsParams::new();
            for (layer, (gw, gb)) in model.layers.iter().zip(sums) {
                grads.register(layer.weight.id, gw);
                let bias = layer.bias.as_ref().expect("nik layers have a bias");
                grads.register(bias.id, gb);
            }
            model = optim.step(batch_lr, model, grads);
            if let (Some(avg), Some(decay)) = (ema.as_mut(), cfg.ema) {
                *avg = avg.blend(&model, decay);
            }
        }
        let train_loss = loss_total / (n_train * dof) as f64;
        // The model validated and kept: the weight average where there is one.
        let current = ema.as_ref().unwrap_or(&model);
        let eval = pool.install(|| evaluate(current, &prep, data, cfg, &hw, false));
        let record = EpochRecord {
            epoch,
            train_loss,
            val_loss: eval.loss,
            val_mae_rad: eval.mae_rad,
            lr: batch_lr,
            seconds: t0.elapsed().as_secs_f64(),
        };
        on_epoch(&record);
        history.push(record);
        if !(train_loss.is_finite() && eval.mae_rad.is_finite()) {
            // A run that diverged is a failed run (a learning rate too high
            // for the optimizer), never a model to hand back.
            return Err(TrainError::Diverged { epoch });
        }
        if best.as_ref().is_none_or(|(_, v, _)| eval.mae_rad < *v) {
            best = Some((epoch, eval.mae_rad, current.clone()));
        }
        let stop = stopper.update(eval.mae_rad);
        schedule.end_epoch(stopper.wait(), step);
        if stop && cfg.early_stopping && epoch < cfg.epochs {
            stopped_early = true;
            break;
        }
    }

    let (best_epoch, best_mae, best_model) = best.expect("at least one finite epoch");
    let eval = pool.install(|| evaluate(&best_model, &prep, data, cfg, &hw, true));
    let joints = eval.joints.expect("joints requested");
    let (mut pos_sum, mut pos_max) = (0.0f64, 0.0f64);
    for (k, &row) in prep.val_rows.iter().enumerate() {
        let r = data.row(row);
        let q = &joints[k * dof..(k + 1) * dof];
        let p = robot
            .fk(q)
            .map_err(|e| TrainError::Kinematics(e.to_string()))?;
        let err = nik_kinematics::distance(p, [r[0], r[1], r[2]]) * 1000.0;
        pos_sum += err;
        pos_max = pos_max.max(err);
    }
    let n_val = prep.val_rows.len();
    let seconds = started.elapsed().as_secs_f64();
    let last = history.last().expect("at least one epoch");
    let mut training = serde_json::to_value(TrainConfig {
        lr: Some(lr),
        threads,
        ..cfg.clone()
    })
    .expect("config serialises");
    if let Some(obj) = training.as_object_mut() {
        obj.insert("train_rows".into(), json!(n_train));
        obj.insert("val_rows".into(), json!(n_val));
    }
    let metrics = json!({
        "epochs_run": history.len(),
        "best_epoch": best_epoch,
        "best_val_mae_rad": best_mae,
        "stopped_early": stopped_early,
        "final_train_loss": last.train_loss,
        "final_val_loss": last.val_loss,
        "best_val_loss": eval.loss,
        "seconds": seconds,
        "val_position_error_mm_mean": pos_sum / n_val as f64,
        "val_position_error_mm_max": pos_max,
    });
    let model = Model {
        meta: ModelMeta {
            format_version: FORMAT_VERSION,
            nik_version: env!("CARGO_PKG_VERSION").to_string(),
            robot: robot.clone(),
            layer_sizes: sizes,
            activation: cfg.activation,
            output_mode: cfg.output_mode,
            normalisation: prep.norm.clone(),
            seed: cfg.seed,
            training,
            metrics,
        },
        layers: best_model.export(),
    };
    model.validate()?;
    Ok(TrainOutcome {
        model,
        history,
        best_epoch,
        stopped_early,
        seconds,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use nik_data::{DatasetConfig, Sampling, generate};
    use rand::Rng;

    #[test]
    fn early_stopping_follows_spec_3() {
        // Improvements smaller than min_delta do not reset the count, even
        // though each is a new lowest value.
        let mut s = EarlyStopping::new(3, 0.01);
        assert!(!s.update(1.0)); // first value always counts
        assert!(!s.update(0.995));
        assert!(!s.update(0.991));
        assert_eq!(s.wait(), 2);
        assert!(s.update(0.9905)); // third epoch without a 0.01 improvement
        let mut s = EarlyStopping::new(3, 0.01);
        for v in [1.0, 0.995, 0.989, 0.985, 0.984] {
            assert!(!s.update(v), "{v}"); // 0.989 < 1.0 - 0.01 resets the count
        }
        assert!(s.update(0.980)); // 0.980 is not below 0.989 - 0.01
        let mut s = EarlyStopping::new(2, 0.0);
        assert!(
            !s.update(f64::NAN) && s.update(f64::NAN),
            "NaN never improves"
        );
    }

    #[test]
    fn split_is_seeded_random_and_disjoint() {
        let robot = nik_kinematics::preset("sim").unwrap();
        let data = generate(
            &robot,
            &DatasetConfig {
                sampling: Sampling::Grid {
                    points_per_joint: 5,
                    samples: 4,
                },
                eps: 0.2,
                seed: 0,
            },
        )
        .unwrap();
        let cfg = TrainConfig::default();
        let a = prepare(&data, &cfg).unwrap();
        let b = prepare(&data, &cfg).unwrap();
        let c = prepare(
            &data,
            &TrainConfig {
                seed: 9,
                ..cfg.clone()
            },
        )
        .unwrap();
        assert_eq!(a.val_rows, b.val_rows);
        assert_ne!(a.val_rows, c.val_rows);
        assert_eq!(a.val_rows.len(), 50);
        // Not the last rows: spread over the whole table.
        assert!(a.val_rows[0] < 100 && *a.val_rows.last().unwrap() >= 400);
        assert_eq!(a.train_x.len() / 6 + a.val_rows.len(), 500);
        // Training inputs are standardised with their own statistics.
        for c in 0..6 {
            let col: Vec<f64> = a
                .train_x
                .iter()
                .skip(c)
                .step_by(6)
                .map(|&v| v as f64)
                .collect();
            let mean = col.iter().sum::<f64>() / col.len() as f64;
            let var = col.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / col.len() as f64;
            assert!(
                mean.abs() < 1e-5 && (var - 1.0).abs() < 1e-4,
                "column {c}: {mean} {var}"
            );
        }
    }

    #[test]
    fn seed_protocol_trains_on_raw_radians() {
        // SPEC 3.1 `seed`: inputs standardised (Keras Normalization),
        // outputs the raw target joints, so the loss and Huber's delta of
        // 1.0 are in radians.
        let robot = nik_kinematics::preset("real").unwrap();
        let data = generate(
            &robot,
            &DatasetConfig {
                sampling: Sampling::Grid {
                    points_per_joint: 4,
                    samples: 3,
                },
                eps: 0.2,
                seed: 1,
            },
        )
        .unwrap();
        let prep = prepare(&data, &TrainConfig::seed()).unwrap();
        assert_eq!(prep.norm.output_mean, vec![0.0; 3]);
        assert_eq!(prep.norm.output_std, vec![1.0; 3]);
        let train_rows: Vec<usize> = (0..data.rows())
            .filter(|r| prep.val_rows.binary_search(r).is_err())
            .collect();
        for (k, &row) in train_rows.iter().enumerate() {
            for j in 0..3 {
                assert_eq!(prep.train_y[k * 3 + j], data.row(row)[6 + j] as f32);
            }
        }
        // Under `nik` the same rows are standardised residuals instead.
        let nik = prepare(&data, &TrainConfig::nik()).unwrap();
        assert_ne!(nik.train_y, prep.train_y);
        // Huber with delta 1 rad on errors of 0.5 rad and 2 rad:
        // 0.5 * 0.5² = 0.125 and 1 * 2 - 0.5 = 1.5 (Keras's formula).
        let dev = Device::flex();
        let e = Tensor::<1>::from_data(TensorData::new(vec![0.5f32, -2.0], [2]), &dev);
        let h = to_vec(elementwise(LossKind::Huber, e).into_data());
        assert_eq!(h, vec![0.125, 1.5]);
    }

    #[test]
    fn position_loss_gradient_matches_finite_differences() {
        // d/d(output) of sum_rows weight |FK(q(output)) - p|² / scale², with
        // q de-standardised (and q_in added for residual outputs).
        let robot = nik_kinematics::preset("real").unwrap();
        let norm = nik_infer::Normalisation {
            input_mean: vec![0.05, -0.02, 0.2, -0.3, 0.1, 0.4],
            input_std: vec![0.1, 0.12, 0.08, 0.9, 0.8, 0.7],
            output_mean: vec![0.01, -0.2, 0.3],
            output_std: vec![0.06, 0.5, 0.4],
        };
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        let mut u = || ((rng.next_u64() >> 40) as f32 / (1u64 << 24) as f32) * 2.0 - 1.0;
        let rows = 5;
        let x: Vec<f32> = (0..rows * 6).map(|_| u()).collect();
        let out: Vec<f32> = (0..rows * 3).map(|_| u()).collect();
        for mode in [OutputMode::Residual, OutputMode::Absolute] {
            let pos = PositionLoss {
                robot: &robot,
                norm: &norm,
                mode,
                weight: 2.0,
                scale: 0.01,
            };
            let mut g = Vec::new();
            let l0 = pos.loss_and_gradient(&x, &out, &mut g);
            assert!(l0 > 0.0);
            assert_eq!(g.len(), out.len());
            let h = 1e-3f32;
            let mut scratch = Vec::new();
            for i in 0..out.len() {
                let (mut plus, mut minus) = (out.clone(), out.clone());
                plus[i] += h;
                minus[i] -= h;
                let fd = (pos.loss_and_gradient(&x, &plus, &mut scratch)
                    - pos.loss_and_gradient(&x, &minus, &mut scratch))
                    / (plus[i] - minus[i]) as f64;
                assert!(
                    (g[i] as f64 - fd).abs() <= 1e-3 * fd.abs().max(1.0),
                    "{mode} output {i}: analytic {} vs finite difference {fd}",
                    g[i]
                );
            }
        }
    }

    #[test]
    fn exported_model_reproduces_burns_forward_pass() {
        // burn -> Model -> f64 reference, through the training code's own
        // normalisation and de-normalisation, for both output modes.
        let robot = nik_kinematics::preset("real").unwrap();
        let data = generate(
            &robot,
            &DatasetConfig {
                sampling: Sampling::Grid {
                    points_per_joint: 6,
                    samples: 2,
                },
                eps: 0.2,
                seed: 3,
            },
        )
        .unwrap();
        for (mode, act) in [
            (OutputMode::Residual, Activation::Swish),
            (OutputMode::Absolute, Activation::Tanh),
        ] {
            let cfg = TrainConfig {
                output_mode: mode,
                activation: act,
                ..TrainConfig::default()
            };
            let prep = prepare(&data, &cfg).unwrap();
            let hw = hardware(TrainDevice::Cpu, 1).unwrap();
            let mlp = Mlp::init(&[6, 128, 128, 64, 3], 5, Init::PyTorch, &hw.train);
            let eval = evaluate(&mlp, &prep, &data, &cfg, &hw, true);
            let joints = eval.joints.unwrap();
            let model = Model {
                meta: ModelMeta {
                    format_version: FORMAT_VERSION,
                    nik_version: "test".into(),
                    robot: robot.clone(),
                    layer_sizes: vec![6, 128, 128, 64, 3],
                    activation: act,
                    output_mode: mode,
                    normalisation: prep.norm.clone(),
                    seed: 5,
                    training: json!({}),
                    metrics: json!({}),
                },
                layers: mlp.export(),
            };
            // Through the file: save, load, then the f64 reference.
            let dir = tempfile::tempdir().unwrap();
            let path = dir.path().join("m.nikm");
            model.save(&path).unwrap();
            let model = Model::load(&path).unwrap();
            let mut worst = 0.0f64;
            for (k, &row) in prep.val_rows.iter().enumerate() {
                let reference = model.forward_reference(&data.row(row)[..6]);
                for j in 0..3 {
                    worst = worst.max((reference[j] - joints[k * 3 + j]).abs());
                }
            }
            assert!(
                worst <= 1e-5,
                "{mode}: burn and reference differ by {worst}"
            );
            // And the inference engine that evaluation, the CLI and ROS use.
            let net = nik_infer::Network::new(&model);
            let inputs: Vec<f32> = prep
                .val_rows
                .iter()
                .flat_map(|&row| data.row(row)[..6].iter().map(|&v| v as f32))
                .collect();
            let mut out = vec![0f32; prep.val_rows.len() * 3];
            net.forward_batch(&inputs, &mut out);
            let engine_worst = out
                .iter()
                .zip(&joints)
                .map(|(&e, &b)| (e as f64 - b).abs())
                .fold(0.0, f64::max);
            assert!(
                engine_worst <= 1e-5,
                "{mode}: burn and the inference engine differ by {engine_worst}"
            );
        }
    }

    /// f64 loss of a batch through `layers` (nik-infer layout), for finite differences.
    fn loss_f64(
        layers: &[nik_infer::Dense],
        act: Activation,
        loss: LossKind,
        x: &[f32],
        y: &[f32],
    ) -> f64 {
        let (inputs, outputs) = (layers[0].inputs, layers.last().unwrap().outputs);
        let rows = x.len() / inputs;
        let mut total = 0.0;
        for r in 0..rows {
            let mut h: Vec<f64> = x[r * inputs..(r + 1) * inputs]
                .iter()
                .map(|&v| v as f64)
                .collect();
            for (k, l) in layers.iter().enumerate() {
                h = (0..l.outputs)
                    .map(|o| {
                        let s = (0..l.inputs)
                            .map(|i| l.weight[o * l.inputs + i] as f64 * h[i])
                            .sum::<f64>()
                            + l.bias[o] as f64;
                        if k + 1 < layers.len() {
                            act.apply(s)
                        } else {
                            s
                        }
                    })
                    .collect();
            }
            for j in 0..outputs {
                total += crate::loss::loss_reference(loss, h[j] - y[r * outputs + j] as f64);
            }
        }
        total / (rows * outputs) as f64
    }

    #[test]
    fn network_gradients_match_finite_differences_and_split_exactly() {
        let dev = Device::flex().autodiff();
        let sizes = [6, 8, 5, 3];
        let mlp = Mlp::init(&sizes, 11, Init::PyTorch, &dev);
        let dense = mlp.export();
        let rows = 10;
        let mut rng = ChaCha8Rng::seed_from_u64(4);
        let mut u = || ((rng.next_u64() >> 40) as f32 / (1u64 << 24) as f32) * 4.0 - 2.0;
        let x: Vec<f32> = (0..rows * 6).map(|_| u()).collect();
        let y: Vec<f32> = (0..rows * 3).map(|_| u()).collect();
        for (act, loss) in [
            (Activation::Swish, LossKind::Mse),
            (Activation::Tanh, LossKind::LogCosh),
        ] {
            let whole = part_gradients(
                &mlp.tensors(),
                act,
                true,
                loss,
                tensor2(x.clone(), rows, 6, &dev),
                tensor2(y.clone(), rows, 3, &dev),
                rows * 3,
                None,
            );
            let halves: Vec<PartGrads> = [(0, 4), (4, 10)]
                .iter()
                .map(|&(a, b)| {
                    part_gradients(
                        &mlp.tensors(),
                        act,
                        true,
                        loss,
                        tensor2(x[a * 6..b * 6].to_vec(), b - a, 6, &dev),
                        tensor2(y[a * 3..b * 3].to_vec(), b - a, 3, &dev),
                        rows * 3,
                        None,
                    )
                })
                .collect();
            let l0 = loss_f64(&dense, act, loss, &x, &y);
            assert!((whole.loss_sum / 30.0 - l0).abs() < 1e-5 * (1.0 + l0));
            assert!((halves[0].loss_sum + halves[1].loss_sum - whole.loss_sum).abs() < 1e-4);
            for (k, layer) in dense.iter().enumerate() {
                let gw = to_vec(whole.grads[k].0.clone().into_data());
                let gb = to_vec(whole.grads[k].1.clone().into_data());
                let hw: Vec<f32> = to_vec(halves[0].grads[k].0.clone().into_data())
                    .iter()
                    .zip(to_vec(halves[1].grads[k].0.clone().into_data()))
                    .map(|(a, b)| a + b)
                    .collect();
                for (a, b) in gw.iter().zip(&hw) {
                    assert!(
                        (a - b).abs() <= 1e-6 * (1.0 + a.abs()),
                        "split gradient {a} vs {b}"
                    );
                }
                // Central differences in f64 on a few weights and every bias.
                let h = 1e-3;
                let fd = |weight: Option<usize>, bias: Option<usize>| {
                    let mut plus = dense.clone();
                    let mut minus = dense.clone();
                    if let Some(i) = weight {
                        plus[k].weight[i] += h as f32;
                        minus[k].weight[i] -= h as f32;
                    }
                    if let Some(o) = bias {
                        plus[k].bias[o] += h as f32;
                        minus[k].bias[o] -= h as f32;
                    }
                    (loss_f64(&plus, act, loss, &x, &y) - loss_f64(&minus, act, loss, &x, &y))
                        / (2.0 * h)
                };
                for idx in [0, layer.inputs + 1, layer.weight.len() - 1] {
                    let (o, i) = (idx / layer.inputs, idx % layer.inputs);
                    let got = gw[i * layer.outputs + o] as f64; // burn stores [in, out]
                    let want = fd(Some(idx), None);
                    assert!(
                        (got - want).abs() < 2e-4 * (1.0 + want.abs()),
                        "layer {k} w[{o}][{i}]: {got} vs {want}"
                    );
                }
                for (o, &g) in gb.iter().enumerate() {
                    let (got, want) = (g as f64, fd(None, Some(o)));
                    assert!(
                        (got - want).abs() < 2e-4 * (1.0 + want.abs()),
                        "layer {k} b[{o}]: {got} vs {want}"
                    );
                }
            }
        }
    }
}
