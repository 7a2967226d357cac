//! What computes a batch step: the burn-free CPU engine ([`crate::cpu`]) on
//! the CPU, burn's autodiff on a GPU (the `gpu` feature). Both start from
//! the same seeded weights, take the same batches and apply the same Keras
//! optimizer formulas; the training loop sees only [`Engine`].

use crate::config::{TrainConfig, TrainDevice};
use crate::cpu::{CpuMlp, CpuOptimizer, DataParallel, loss_gradient};
use crate::error::TrainError;
#[cfg(feature = "gpu")]
use crate::gpu::BurnEngine;
use crate::init::{Init, initial_layers};
use crate::keras::KerasConfig;
use crate::position::PositionLoss;
use crate::rows::Prepared;
#[cfg(not(feature = "gpu"))]
use without_gpu::BurnEngine;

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
        if cfg.device != TrainDevice::Cpu {
            let burn = BurnEngine::new(cfg, threads, sizes, seed, init)?;
            return Ok(Engine::Burn(Box::new(burn)));
        }
        let mlp = CpuMlp::from_dense(&initial_layers(sizes, seed, init));
        Ok(Engine::Cpu(Box::new(CpuEngine {
            dp: DataParallel::new(&mlp, threads, max_batch),
            opt: CpuOptimizer::new(KerasConfig::new(cfg.optimizer), mlp.len()),
            grads: vec![0.0; mlp.len()],
            ema: cfg.ema.map(|_| mlp.params().to_vec()),
            mlp,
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
            Engine::Burn(e) => e.current(),
        }
    }
}

/// The error for a device whose engine this build lacks: every device but
/// the CPU needs burn, built in by the device's Cargo feature.
pub(crate) fn device_not_built(device: TrainDevice) -> TrainError {
    TrainError::DeviceNotBuilt {
        device,
        feature: device.name(),
    }
}

/// A build without the `gpu` feature has no burn engine: this one has no
/// values, and asking for it is [`device_not_built`]'s error, so the
/// training loop reads the same in both builds.
#[cfg(not(feature = "gpu"))]
mod without_gpu {
    use super::*;

    pub(crate) enum BurnEngine {}

    impl BurnEngine {
        pub(crate) fn new(
            cfg: &TrainConfig,
            _threads: usize,
            _sizes: &[usize],
            _seed: u64,
            _init: Init,
        ) -> Result<BurnEngine, TrainError> {
            Err(device_not_built(cfg.device))
        }

        pub(crate) fn step(
            &mut self,
            _pool: &rayon::ThreadPool,
            _prep: &Prepared,
            _cfg: &TrainConfig,
            _batch: &[usize],
            _position: Option<&PositionLoss>,
            _lr: f64,
        ) -> f64 {
            match *self {}
        }

        pub(crate) fn current(&self) -> CpuMlp {
            match *self {}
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

/// The factor that scales a gradient of global L2 norm `norm` down to
/// `max` (Keras's `global_clipnorm`), or `None` when it is within `max`.
/// A non-finite norm is left alone: the step then diverges and the run
/// reports it.
pub(crate) fn clip_factor(norm: f64, max: f64) -> Option<f32> {
    (norm.is_finite() && norm > max).then(|| (max / norm) as f32)
}
