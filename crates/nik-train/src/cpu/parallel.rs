//! Data parallelism: a batch split into contiguous parts whose gradients
//! are computed on a rayon pool and summed in a fixed order.

use std::ops::Range;

use nik_infer::Activation;
use rayon::prelude::*;

use super::kernels::{add_assign, loss_gradient};
use super::{CpuMlp, Input, MatKernel, Workspace};
use crate::config::LossKind;

/// One part's buffers.
#[derive(Debug, Clone)]
struct Part {
    ws: Workspace,
    grads: Vec<f32>,
    loss: f64,
}

/// Per-part workspaces and gradient buffers for batches of up to
/// `max_batch` rows split into `parts` contiguous parts (as burn's engine
/// splits them: `parts.min(rows)` parts of `rows.div_ceil(parts)` rows, the
/// last one shorter). The parts run in parallel on the pool given to each
/// call and are summed in part order, so the same network, batch and part
/// count give bit-identical gradients whatever the scheduling.
#[derive(Debug, Clone)]
pub struct DataParallel {
    parts: Vec<Part>,
    max_batch: usize,
}

impl DataParallel {
    /// For `mlp`'s shape, with the fastest kernel.
    pub fn new(mlp: &CpuMlp, parts: usize, max_batch: usize) -> DataParallel {
        DataParallel::with_kernel(mlp, parts, max_batch, MatKernel::detect())
    }

    /// # Panics
    ///
    /// When `parts` or `max_batch` is 0, or `kernel` is unavailable.
    pub fn with_kernel(
        mlp: &CpuMlp,
        parts: usize,
        max_batch: usize,
        kernel: MatKernel,
    ) -> DataParallel {
        assert!(
            parts >= 1 && max_batch >= 1,
            "need at least one part and one row"
        );
        let per = max_batch.div_ceil(parts);
        let parts = (0..parts)
            .map(|_| Part {
                ws: Workspace::new(mlp, per, kernel),
                grads: vec![0.0; mlp.len()],
                loss: 0.0,
            })
            .collect();
        DataParallel { parts, max_batch }
    }

    pub fn parts(&self) -> usize {
        self.parts.len()
    }

    /// The row ranges a batch of `rows` rows is split into.
    pub fn split(&self, rows: usize) -> impl Iterator<Item = Range<usize>> + use<> {
        let n = self.parts.len().min(rows).max(1);
        let per = rows.div_ceil(n);
        (0..rows)
            .step_by(per.max(1))
            .map(move |s| s..(s + per).min(rows))
    }

    /// [`CpuMlp::gradients`] of a whole batch (`rows` rows of `x` and `y`),
    /// the loss being the batch mean: the gradient into `grads`
    /// (overwritten), the loss sum returned.
    #[allow(clippy::too_many_arguments)]
    pub fn gradients(
        &mut self,
        pool: &rayon::ThreadPool,
        mlp: &CpuMlp,
        act: Activation,
        loss: LossKind,
        x: &[f32],
        y: &[f32],
        rows: usize,
        grads: &mut [f32],
    ) -> f64 {
        let outputs = mlp.outputs();
        assert_eq!(x.len(), rows * mlp.inputs(), "x must be rows × inputs");
        assert_eq!(y.len(), rows * outputs, "y must be rows × outputs");
        let scale = 1.0 / (rows * outputs) as f32;
        self.run(pool, mlp, act, Input::Rows(x), grads, |range, pred, d| {
            let y = &y[range.start * outputs..range.end * outputs];
            loss_gradient(loss, pred, y, scale, d)
        })
    }

    /// [`DataParallel::gradients`] of the batch made of rows `index` of
    /// the training tables `x` (`inputs` wide) and `y` (`outputs` wide),
    /// each part gathering its own rows on its own thread.
    #[allow(clippy::too_many_arguments)]
    pub fn gradients_indexed(
        &mut self,
        pool: &rayon::ThreadPool,
        mlp: &CpuMlp,
        act: Activation,
        loss: LossKind,
        x: &[f32],
        y: &[f32],
        index: &[usize],
        grads: &mut [f32],
    ) -> f64 {
        let outputs = mlp.outputs();
        let scale = 1.0 / (index.len() * outputs) as f32;
        let input = Input::Gather {
            data: x,
            index,
            also: y,
            also_width: outputs,
        };
        self.run(pool, mlp, act, input, grads, |range, pred, d| {
            let rows = pred.chunks_exact(outputs).zip(d.chunks_exact_mut(outputs));
            let mut sum = 0.0;
            for ((p, d), &i) in rows.zip(&index[range]) {
                sum += loss_gradient(loss, p, &y[i * outputs..(i + 1) * outputs], scale, d);
            }
            sum
        })
    }

    /// [`CpuMlp::gradients_with`] over the parts of a batch: `loss` gets
    /// each part's row range (within the batch), its outputs and the
    /// buffer for its dLoss/dOutput, and returns its loss; the parts'
    /// gradients and losses are summed in order. dLoss/dOutput is that of
    /// the batch's loss (divide by the batch's element count for a mean).
    #[allow(clippy::too_many_arguments)]
    pub fn gradients_with<F>(
        &mut self,
        pool: &rayon::ThreadPool,
        mlp: &CpuMlp,
        act: Activation,
        x: &[f32],
        rows: usize,
        grads: &mut [f32],
        loss: F,
    ) -> f64
    where
        F: Fn(Range<usize>, &[f32], &mut [f32]) -> f64 + Sync,
    {
        assert_eq!(x.len(), rows * mlp.inputs(), "x must be rows × inputs");
        self.run(pool, mlp, act, Input::Rows(x), grads, loss)
    }

    /// [`DataParallel::gradients_with`] of the batch made of rows `index`
    /// of the table `x`; the ranges given to `loss` index `index`.
    #[allow(clippy::too_many_arguments)]
    pub fn gradients_indexed_with<F>(
        &mut self,
        pool: &rayon::ThreadPool,
        mlp: &CpuMlp,
        act: Activation,
        x: &[f32],
        index: &[usize],
        grads: &mut [f32],
        loss: F,
    ) -> f64
    where
        F: Fn(Range<usize>, &[f32], &mut [f32]) -> f64 + Sync,
    {
        let input = Input::Gather {
            data: x,
            index,
            also: &[],
            also_width: 0,
        };
        self.run(pool, mlp, act, input, grads, loss)
    }

    fn run<F>(
        &mut self,
        pool: &rayon::ThreadPool,
        mlp: &CpuMlp,
        act: Activation,
        x: Input,
        grads: &mut [f32],
        loss: F,
    ) -> f64
    where
        F: Fn(Range<usize>, &[f32], &mut [f32]) -> f64 + Sync,
    {
        let inputs = mlp.inputs();
        let rows = x.rows(inputs);
        assert!(
            rows >= 1 && rows <= self.max_batch,
            "{rows} rows for batches of at most {}",
            self.max_batch
        );
        assert_eq!(
            grads.len(),
            mlp.len(),
            "grads must have the parameters' length"
        );
        let n = self.parts.len().min(rows);
        let per = rows.div_ceil(n);
        let used = rows.div_ceil(per);
        let run = |(p, part): (usize, &mut Part)| {
            let range = p * per..((p + 1) * per).min(rows);
            let xs = x.part(inputs, range.clone());
            part.loss = mlp.gradients_input(&mut part.ws, act, xs, &mut part.grads, |pred, d| {
                loss(range, pred, d)
            });
        };
        let parts = &mut self.parts[..used];
        if used == 1 {
            run((0, &mut parts[0]));
        } else {
            pool.install(|| {
                parts
                    .par_iter_mut()
                    .with_max_len(1)
                    .enumerate()
                    .for_each(run)
            });
        }
        grads.copy_from_slice(&parts[0].grads);
        let mut total = parts[0].loss;
        for part in &parts[1..] {
            add_assign(grads, &part.grads);
            total += part.loss;
        }
        total
    }
}
