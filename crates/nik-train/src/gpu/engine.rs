//! burn's autodiff as an engine: the batch steps on a GPU (`cuda`, `wgpu`
//! features) and, on burn's flex CPU backend, the oracle the CPU engine's
//! tests compare against. It starts from [`crate::init`]'s weights, takes
//! the batches of [`crate::train`] and applies [`super::keras`]'s Keras
//! formulas, as the CPU engine does.

use burn::optim::GradientsParams;
use burn::tensor::{Device, Tensor, TensorData};
use nik_infer::Activation;

use super::loss::loss_sum;
use super::net::{LayerTensors, Mlp, forward_layers, to_vec};
use crate::config::{LossKind, TrainConfig, TrainDevice};
use crate::cpu::CpuMlp;
use crate::engine::{clip_factor, device_not_built};
use crate::error::TrainError;
use crate::init::Init;
use crate::keras::KerasConfig;
use crate::position::PositionLoss;
use crate::rows::Prepared;

/// Where burn's tensors live.
struct Hardware {
    /// Autodiff device for training.
    train: Device,
    /// Whether the activations use [`super::fused`] (flex only).
    fused: bool,
    /// Parts each batch is split into (one per thread on the CPU).
    parts: usize,
}

fn hardware(device: TrainDevice, threads: usize) -> Result<Hardware, TrainError> {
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
        other => Err(device_not_built(other)),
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
fn gather(src: &[f32], w: usize, idx: &[usize], out: &mut Vec<f32>) {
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
    /// [`crate::engine::Engine::new`]'s arguments, on `cfg.device`'s burn
    /// backend (flex for [`TrainDevice::Cpu`]).
    pub(crate) fn new(
        cfg: &TrainConfig,
        threads: usize,
        sizes: &[usize],
        seed: u64,
        init: Init,
    ) -> Result<BurnEngine, TrainError> {
        let hw = hardware(cfg.device, threads)?;
        let model = Mlp::init(sizes, seed, init, &hw.train);
        Ok(BurnEngine {
            ema: cfg.ema.map(|_| model.clone()),
            model,
            optim: KerasConfig::new(cfg.optimizer).module_optimizer(),
            hw,
            bx: Vec::new(),
            by: Vec::new(),
        })
    }

    /// The weights validated and kept: the average where there is one.
    pub(crate) fn current(&self) -> CpuMlp {
        CpuMlp::from_dense(&self.ema.as_ref().unwrap_or(&self.model).export())
    }

    pub(crate) fn step(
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
