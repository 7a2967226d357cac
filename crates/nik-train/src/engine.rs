//! What computes a batch step: the burn-free CPU engine ([`crate::cpu`]) on
//! the CPU, burn's autodiff on a GPU. Both start from the same seeded
//! weights, take the same batches and apply the same Keras optimizer
//! formulas; the training loop sees only [`Engine`].

use burn::optim::GradientsParams;
use burn::tensor::{Device, Tensor, TensorData};
use nik_infer::Activation;

use crate::config::{LossKind, TrainConfig, TrainDevice};
use crate::cpu::{CpuMlp, CpuOptimizer, DataParallel, loss_gradient};
use crate::error::TrainError;
use crate::keras::KerasConfig;
use crate::loss::loss_sum;
use crate::net::{Init, LayerTensors, Mlp, forward_layers, to_vec};
use crate::position::PositionLoss;
use crate::rows::Prepared;

/// The network being trained, its optimizer and (where on) its weight
/// average.
pub(crate) enum Engine {
    Cpu(Box<CpuEngine>),
    Burn(Box<BurnEngine>),
}

impl Engine {
    /// Seeded initial weights `init` for layer widths `sizes`, on
    /// `cfg.device`, for batches of at most `max_batch` rows (the batch
    /// size, or the training rows where there are fewer: the buffers are
    /// sized by it).
    pub(crate) fn new(
        cfg: &TrainConfig,
        threads: usize,
        sizes: &[usize],
        seed: u64,
        init: Init,
        max_batch: usize,
    ) -> Result<Engine, TrainError> {
        let keras = KerasConfig::new(cfg.optimizer);
        if cfg.device == TrainDevice::Cpu {
            let start = Mlp::init(sizes, seed, init, &Device::flex()).export();
            let mlp = CpuMlp::from_dense(&start);
            return Ok(Engine::Cpu(Box::new(CpuEngine {
                dp: DataParallel::new(&mlp, threads, max_batch),
                opt: CpuOptimizer::new(keras, mlp.len()),
                grads: vec![0.0; mlp.len()],
                ema: cfg.ema.map(|_| mlp.params().to_vec()),
                mlp,
            })));
        }
        let hw = hardware(cfg.device, threads)?;
        let model = Mlp::init(sizes, seed, init, &hw.train);
        Ok(Engine::Burn(Box::new(BurnEngine {
            ema: cfg.ema.map(|_| model.clone()),
            model,
            optim: keras.module_optimizer(),
            hw,
            bx: Vec::new(),
            by: Vec::new(),
        })))
    }

    /// One optimizer step on the training rows `batch` of `prep` (the loss
    /// the batch mean of `cfg.loss`, plus `position` where given) at rate
    /// `lr`; returns the batch's loss sum over its elements.
    pub(crate) fn step(
        &mut self,
        pool: &rayon::ThreadPool,
        prep: &Prepared,
        cfg: &TrainConfig,
        batch: &[usize],
        position: Option<&PositionLoss>,
        lr: f64,
    ) -> f64 {
        match self {
            Engine::Cpu(e) => e.step(pool, prep, cfg, batch, position, lr),
            Engine::Burn(e) => e.step(pool, prep, cfg, batch, position, lr),
        }
    }

    /// The weights validated and kept: the average where there is one.
    pub(crate) fn current(&self) -> CpuMlp {
        match self {
            Engine::Cpu(e) => match &e.ema {
                Some(avg) => {
                    let mut m = e.mlp.clone();
                    m.params_mut().copy_from_slice(avg);
                    m
                }
                None => e.mlp.clone(),
            },
            Engine::Burn(e) => CpuMlp::from_dense(&e.ema.as_ref().unwrap_or(&e.model).export()),
        }
    }
}

pub(crate) struct CpuEngine {
    mlp: CpuMlp,
    dp: DataParallel,
    opt: CpuOptimizer,
    grads: Vec<f32>,
    ema: Option<Vec<f32>>,
}

impl CpuEngine {
    fn step(
        &mut self,
        pool: &rayon::ThreadPool,
        prep: &Prepared,
        cfg: &TrainConfig,
        batch: &[usize],
        position: Option<&PositionLoss>,
        lr: f64,
    ) -> f64 {
        let (x, y) = (&prep.train_x, &prep.train_y);
        let (inputs, dof) = (prep.inputs, prep.dof);
        let loss = match position {
            None => self.dp.gradients_indexed(
                pool,
                &self.mlp,
                cfg.activation,
                cfg.loss,
                x,
                y,
                batch,
                &mut self.grads,
            ),
            Some(pos) => {
                let rows = batch.len();
                let scale = 1.0 / (rows * dof) as f32;
                self.dp.gradients_indexed_with(
                    pool,
                    &self.mlp,
                    cfg.activation,
                    x,
                    batch,
                    &mut self.grads,
                    |range, pred, d| {
                        let mut sum = 0.0;
                        let rows_of = pred.chunks_exact(dof).zip(d.chunks_exact_mut(dof));
                        for ((p, d), &i) in rows_of.zip(&batch[range]) {
                            sum += loss_gradient(cfg.loss, p, &y[i * dof..(i + 1) * dof], scale, d);
                            // Reported per element like the joint loss.
                            let xi = &x[i * inputs..(i + 1) * inputs];
                            sum += pos.row(xi, p, d, 1.0 / rows as f64) * dof as f64;
                        }
                        sum
                    },
                )
            }
        };
        if let Some(max) = cfg.clip_norm() {
            let norm = self
                .grads
                .iter()
                .map(|&g| f64::from(g) * f64::from(g))
                .sum::<f64>()
                .sqrt();
            if let Some(f) = clip_factor(norm, max) {
                self.grads.iter_mut().for_each(|g| *g *= f);
            }
        }
        self.opt.step(lr, self.mlp.params_mut(), &self.grads);
        if let (Some(avg), Some(decay)) = (self.ema.as_mut(), cfg.ema) {
            let (a, b) = (decay as f32, (1.0 - decay) as f32);
            for (v, &w) in avg.iter_mut().zip(self.mlp.params()) {
                *v = a * *v + b * w;
            }
        }
        loss
    }
}

/// Where burn's tensors live.
pub(crate) struct Hardware {
    /// Autodiff device for training.
    pub(crate) train: Device,
    /// Whether the activations use [`crate::fused`] (flex only).
    pub(crate) fused: bool,
    /// Parts each batch is split into (one per thread on the CPU).
    pub(crate) parts: usize,
}

pub(crate) fn hardware(device: TrainDevice, threads: usize) -> Result<Hardware, TrainError> {
    match device {
        TrainDevice::Cpu => Ok(Hardware {
            train: Device::flex().autodiff(),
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
        train: device.autodiff(),
        fused: false,
        parts: 1,
    }
}

/// Copies `rows` rows of width `w` selected by `idx` out of `src`.
pub(crate) fn gather(src: &[f32], w: usize, idx: &[usize], out: &mut Vec<f32>) {
    out.clear();
    for &i in idx {
        out.extend_from_slice(&src[i * w..(i + 1) * w]);
    }
}

pub(crate) fn tensor2(v: Vec<f32>, rows: usize, cols: usize, dev: &Device) -> Tensor<2> {
    Tensor::from_data(TensorData::new(v, [rows, cols]), dev)
}

pub(crate) struct BurnEngine {
    model: Mlp,
    ema: Option<Mlp>,
    optim: burn::optim::ModuleOptimizer,
    hw: Hardware,
    bx: Vec<f32>,
    by: Vec<f32>,
}

impl BurnEngine {
    fn step(
        &mut self,
        pool: &rayon::ThreadPool,
        prep: &Prepared,
        cfg: &TrainConfig,
        batch: &[usize],
        position: Option<&PositionLoss>,
        lr: f64,
    ) -> f64 {
        let (inputs, dof) = (prep.inputs, prep.dof);
        let dev = &self.hw.train;
        let rows = batch.len();
        gather(&prep.train_x, inputs, batch, &mut self.bx);
        gather(&prep.train_y, dof, batch, &mut self.by);
        let layers = self.model.tensors();
        let parts = self.hw.parts.min(rows);
        let per = rows.div_ceil(parts);
        let (bx, by) = (&self.bx, &self.by);
        let chunks: Vec<(Tensor<2>, Tensor<2>, &[f32])> = (0..rows)
            .step_by(per)
            .map(|s| {
                let e = (s + per).min(rows);
                (
                    tensor2(bx[s * inputs..e * inputs].to_vec(), e - s, inputs, dev),
                    tensor2(by[s * dof..e * dof].to_vec(), e - s, dof, dev),
                    &bx[s * inputs..e * inputs],
                )
            })
            .collect();
        let elements = rows * dof;
        let fused = self.hw.fused;
        let results: Vec<PartGrads> = pool.install(|| {
            use rayon::prelude::*;
            chunks
                .into_par_iter()
                .map(|(x, y, xh)| {
                    part_gradients(
                        &layers,
                        cfg.activation,
                        fused,
                        cfg.loss,
                        x,
                        y,
                        elements,
                        position.map(|p| (p, xh)),
                    )
                })
                .collect()
        });
        // Sum the parts in a fixed order (rayon's collect keeps it).
        let mut it = results.into_iter();
        let first = it.next().expect("at least one part");
        let mut loss_total = first.loss_sum;
        let mut sums = first.grads;
        for part in it {
            loss_total += part.loss_sum;
            for ((sw, sb), (w, b)) in sums.iter_mut().zip(part.grads) {
                *sw = sw.clone() + w;
                *sb = sb.clone() + b;
            }
        }
        if let Some(max) = cfg.clip_norm() {
            let square = |t: Vec<f32>| t.iter().map(|&g| f64::from(g) * f64::from(g)).sum::<f64>();
            let norm = sums
                .iter()
                .map(|(w, b)| {
                    square(to_vec(w.clone().into_data())) + square(to_vec(b.clone().into_data()))
                })
                .sum::<f64>()
                .sqrt();
            if let Some(f) = clip_factor(norm, max) {
                for (w, b) in &mut sums {
                    *w = w.clone().mul_scalar(f);
                    *b = b.clone().mul_scalar(f);
                }
            }
        }
        let mut grads = GradientsParams::new();
        for (layer, (gw, gb)) in self.model.layers.iter().zip(sums) {
            grads.register(layer.weight.id, gw);
            let bias = layer.bias.as_ref().expect("nik layers have a bias");
            grads.register(bias.id, gb);
        }
        let model = std::mem::replace(&mut self.model, Mlp { layers: Vec::new() });
        self.model = self.optim.step(lr, model, grads);
        if let (Some(avg), Some(decay)) = (self.ema.as_mut(), cfg.ema) {
            *avg = avg.blend(&self.model, decay);
        }
        loss_total
    }
}

/// The factor that scales a gradient of global L2 norm `norm` down to
/// `max` (Keras's `global_clipnorm`), or `None` when it is within `max`.
/// A non-finite norm is left alone: the step then diverges and the run
/// reports it.
pub(crate) fn clip_factor(norm: f64, max: f64) -> Option<f32> {
    (norm.is_finite() && norm > max).then(|| (max / norm) as f32)
}

/// One part of a batch: loss sum and gradients w.r.t. every layer tensor.
pub(crate) struct PartGrads {
    pub(crate) loss_sum: f64,
    pub(crate) grads: Vec<(Tensor<2>, Tensor<1>)>,
}

/// Forward and backward of one part of a batch on fresh leaves that share
/// the parameters' storage, so parts on different threads build separate
/// autodiff graphs. The loss is `sum / batch_elements` so that the part
/// gradients add up to the gradient of the batch mean; the position loss
/// enters as `sum(output * gradient)` with its host-computed gradient.
#[allow(clippy::too_many_arguments)]
pub(crate) fn part_gradients(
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
