//! Epoch harnesses for `benches/train.rs` (not API): the same shuffled
//! batches and optimizer steps through the burn path's batch loop (as in
//! `train`) and through the CPU engine, without validation or setup.

use burn::module::Module;
use burn::optim::GradientsParams;
use burn::tensor::{Device, Tensor};
use nik_infer::Activation;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::{CpuMlp, CpuOptimizer, DataParallel, MatKernel};
use crate::config::{LossKind, OptimizerKind};
use crate::engine::{PartGrads, gather, part_gradients, tensor2};
use crate::keras::KerasConfig;
use crate::net::{Init, Mlp};
use crate::rows::shuffle;

/// Training rows: `x` is `rows × inputs`, `y` `rows × outputs`.
pub struct EpochData {
    pub x: Vec<f32>,
    pub y: Vec<f32>,
    pub inputs: usize,
    pub outputs: usize,
}

impl EpochData {
    /// Seeded standard-ish inputs and smooth targets of them.
    pub fn synthetic(rows: usize, inputs: usize, outputs: usize, seed: u64) -> EpochData {
        let mut s = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
        let mut u = move || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            ((s >> 40) as f32 / (1u64 << 24) as f32) * 3.4 - 1.7
        };
        let x: Vec<f32> = (0..rows * inputs).map(|_| u()).collect();
        let y = x
            .chunks(inputs)
            .flat_map(|r| {
                (0..outputs).map(move |j| {
                    r.iter()
                        .enumerate()
                        .map(|(i, v)| ((i + j + 1) as f32 * 0.3 * v).sin())
                        .sum::<f32>()
                        / inputs as f32
                })
            })
            .collect();
        EpochData {
            x,
            y,
            inputs,
            outputs,
        }
    }

    pub fn rows(&self) -> usize {
        self.x.len() / self.inputs
    }
}

/// What an epoch trains.
#[derive(Debug, Clone)]
pub struct Setup {
    pub hidden: Vec<usize>,
    pub act: Activation,
    pub loss: LossKind,
    pub optimizer: OptimizerKind,
    pub lr: f64,
    pub batch: usize,
    pub threads: usize,
    pub seed: u64,
}

impl Setup {
    fn sizes(&self, data: &EpochData) -> Vec<usize> {
        let mut sizes = vec![data.inputs];
        sizes.extend(&self.hidden);
        sizes.push(data.outputs);
        sizes
    }

    fn pool(&self) -> rayon::ThreadPool {
        rayon::ThreadPoolBuilder::new()
            .num_threads(self.threads)
            .build()
            .expect("thread pool")
    }
}

/// The burn path: `train`'s batch loop (gather, parts on the pool, sum,
/// Keras optimizer step).
pub struct BurnEpoch {
    setup: Setup,
    pool: rayon::ThreadPool,
    dev: Device,
    model: Mlp,
    optim: burn::optim::ModuleOptimizer,
    order: Vec<usize>,
    rng: ChaCha8Rng,
}

impl BurnEpoch {
    pub fn new(setup: Setup, data: &EpochData) -> BurnEpoch {
        let dev = Device::flex().autodiff();
        let model = Mlp::init(&setup.sizes(data), setup.seed, Init::PyTorch, &dev);
        BurnEpoch {
            pool: setup.pool(),
            optim: KerasConfig::new(setup.optimizer).module_optimizer(),
            order: (0..data.rows()).collect(),
            rng: ChaCha8Rng::seed_from_u64(setup.seed),
            setup,
            dev,
            model,
        }
    }

    /// One epoch; the mean loss over its elements.
    pub fn run(&mut self, data: &EpochData) -> f64 {
        let (inputs, dof) = (data.inputs, data.outputs);
        let s = &self.setup;
        shuffle(&mut self.order, &mut self.rng);
        let (mut bx, mut by) = (Vec::new(), Vec::new());
        let mut loss_total = 0.0;
        for batch in self.order.chunks(s.batch) {
            let rows = batch.len();
            gather(&data.x, inputs, batch, &mut bx);
            gather(&data.y, dof, batch, &mut by);
            let layers = self.model.tensors();
            let parts = s.threads.min(rows);
            let per = rows.div_ceil(parts);
            let dev = &self.dev;
            let chunks: Vec<(Tensor<2>, Tensor<2>)> = (0..rows)
                .step_by(per)
                .map(|st| {
                    let e = (st + per).min(rows);
                    (
                        tensor2(bx[st * inputs..e * inputs].to_vec(), e - st, inputs, dev),
                        tensor2(by[st * dof..e * dof].to_vec(), e - st, dof, dev),
                    )
                })
                .collect();
            let elements = rows * dof;
            let results: Vec<PartGrads> = self.pool.install(|| {
                use rayon::prelude::*;
                chunks
                    .into_par_iter()
                    .map(|(x, y)| {
                        part_gradients(&layers, s.act, true, s.loss, x, y, elements, None)
                    })
                    .collect()
            });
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
            for (layer, (gw, gb)) in self.model.layers.iter().zip(sums) {
                grads.register(layer.weight.id, gw);
                let bias = layer.bias.as_ref().expect("nik layers have a bias");
                grads.register(bias.id, gb);
            }
            let model = std::mem::replace(&mut self.model, Mlp { layers: Vec::new() });
            self.model = self.optim.step(s.lr, model, grads);
        }
        loss_total / data.y.len() as f64
    }

    /// The current weights (nik-infer layout).
    pub fn export(&self) -> Vec<nik_infer::Dense> {
        self.model.valid().export()
    }
}

/// The CPU engine: the same batches through [`DataParallel`] and [`CpuOptimizer`].
pub struct CpuEpoch {
    setup: Setup,
    pool: rayon::ThreadPool,
    mlp: CpuMlp,
    dp: DataParallel,
    opt: CpuOptimizer,
    grads: Vec<f32>,
    order: Vec<usize>,
    rng: ChaCha8Rng,
}

impl CpuEpoch {
    /// Starts from the same weights as [`BurnEpoch::new`] with the same setup.
    pub fn new(setup: Setup, data: &EpochData) -> CpuEpoch {
        CpuEpoch::with_kernel(setup, data, MatKernel::detect())
    }

    /// As [`CpuEpoch::new`], the matrix products by `kernel`.
    pub fn with_kernel(setup: Setup, data: &EpochData, kernel: MatKernel) -> CpuEpoch {
        let init = Mlp::init(
            &setup.sizes(data),
            setup.seed,
            Init::PyTorch,
            &Device::flex(),
        );
        let mlp = CpuMlp::from_dense(&init.export());
        CpuEpoch {
            pool: setup.pool(),
            dp: DataParallel::with_kernel(&mlp, setup.threads, setup.batch, kernel),
            opt: CpuOptimizer::new(KerasConfig::new(setup.optimizer), mlp.len()),
            grads: vec![0.0; mlp.len()],
            order: (0..data.rows()).collect(),
            rng: ChaCha8Rng::seed_from_u64(setup.seed),
            setup,
            mlp,
        }
    }

    /// One epoch; the mean loss over its elements.
    pub fn run(&mut self, data: &EpochData) -> f64 {
        let s = &self.setup;
        shuffle(&mut self.order, &mut self.rng);
        let mut loss_total = 0.0;
        for batch in self.order.chunks(s.batch) {
            loss_total += self.dp.gradients_indexed(
                &self.pool,
                &self.mlp,
                s.act,
                s.loss,
                &data.x,
                &data.y,
                batch,
                &mut self.grads,
            );
            self.opt.step(s.lr, self.mlp.params_mut(), &self.grads);
        }
        loss_total / data.y.len() as f64
    }

    pub fn export(&self) -> Vec<nik_infer::Dense> {
        self.mlp.to_dense()
    }
}
