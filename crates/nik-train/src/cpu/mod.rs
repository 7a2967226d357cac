//! A burn-free CPU training engine for nik's MLP: flat f32 parameters in
//! nik-infer's [`Dense`] layout, forward and backward passes over a block
//! of rows with reusable buffers (nothing is allocated per batch), batch
//! splitting over threads ([`DataParallel`]) and the Keras optimizers on
//! the flat parameter vector ([`CpuOptimizer`]).
//!
//! It computes what burn's autodiff computes for the same network (the
//! engine on a GPU, with the `gpu` feature, and the oracle of this
//! engine's tests there: the same activation formulas and polynomial `exp`
//! as its fused activations, the loss formulas of [`crate::loss`], the
//! optimizer steps of [`crate::keras`] operation for operation), without
//! burn's per-op allocations and autodiff graph. [`crate::train`] uses it
//! whenever the device is the CPU.
//!
//! # Layout
//!
//! Parameters are one `Vec<f32>`, layer after layer: the weight
//! `weight[o * inputs + i]` (outputs × inputs, as [`Dense`]), then the
//! bias. Gradients use the same layout. Rows are row-major
//! (`x[r * inputs + i]`).
//!
//! # Usage
//!
//! ```text
//! let mut mlp = CpuMlp::from_dense(&layers);
//! let mut dp = DataParallel::new(&mlp, threads, batch);
//! let mut opt = CpuOptimizer::new(KerasConfig::new(OptimizerKind::Adam), mlp.len());
//! let mut grads = vec![0.0; mlp.len()];
//! for batch in order.chunks(batch) {
//!     // Rows `batch` of the training tables, gathered by each part.
//!     let loss_sum = dp.gradients_indexed(&pool, &mlp, act, loss, &train_x, &train_y, batch, &mut grads);
//!     opt.step(lr, mlp.params_mut(), &grads);
//! }
//! ```
//!
//! A loss defined on something other than the outputs (a position-space
//! loss, say) plugs in through [`CpuMlp::gradients_with`] /
//! [`DataParallel::gradients_with`] / [`DataParallel::gradients_indexed_with`]
//! (a closure that sees the outputs and writes dLoss/dOutput), or
//! [`CpuMlp::forward`] then [`CpuMlp::backward`].
//!
//! # Speed
//!
//! On AVX-512 CPUs the matrix products are [`MatKernel::Avx512`] (a
//! register-tiled microkernel over packed blocks, on par with the `gemm`
//! crate for these shapes and allocation-free), the activations a 16-lane
//! kernel; elsewhere the `gemm` crate and auto-vectorised loops. Nothing
//! is allocated per batch with the AVX-512 kernel (`tests/cpu_no_alloc.rs`;
//! `gemm` allocates its packing buffers).
//!
//! The paths follow nik-infer's [`nik_infer::Kernel::detect`]: the best of
//! this CPU, or the one the `NIK_KERNEL` environment variable names
//! (`avx512`, `avx2`, `scalar`; refused when this CPU lacks it). The bits
//! of a run depend on that kernel (AVX-512: nik's products and 16-lane
//! activations; AVX2 and scalar: the `gemm` crate, whose own dispatch picks
//! its microkernel from the CPU's features, and the portable activations,
//! the same bits on both), not on the CPU's vendor. One epoch of the
//! default problem (135,000 rows, batch 450, 6-128-128-64-3, swish, mse,
//! adam) cost about 0.2 s of CPU in all when measured against burn's flex
//! backend, which took about 0.4 s; `benches/train.rs` (group `epoch`)
//! times this engine's epochs as `nik train` runs them.

#[cfg(target_arch = "x86_64")]
mod avx512;
mod input;
// `pub(crate)`: burn's fused activations (`gpu` feature) use its `sigmoid`.
pub(crate) mod kernels;
mod optim;
mod parallel;

// The checks that take a kernel, for the unit tests and for
// tests/cpu_kernels.rs (which needs them public); not an API.
#[doc(hidden)]
pub mod checks;
// Those against burn's autodiff, where the `gpu` feature brings burn.
#[cfg(feature = "gpu")]
#[doc(hidden)]
pub mod burn_checks;

#[cfg(test)]
pub(crate) mod tests;

use nik_infer::{Activation, Dense};

use input::Input;
pub use kernels::MatKernel;
pub(crate) use kernels::loss_gradient;
use kernels::{Mat, activate, add_bias, column_sums, matmul, transpose};
pub use optim::CpuOptimizer;
pub use parallel::DataParallel;

use crate::config::LossKind;

/// Where one layer's parameters sit in the flat vector.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct LayerSpan {
    inputs: usize,
    outputs: usize,
    /// Start of the weight (`outputs × inputs`); the bias follows it.
    weight: usize,
    bias: usize,
}

fn spans(sizes: &[usize]) -> Vec<LayerSpan> {
    let mut at = 0;
    sizes
        .windows(2)
        .map(|w| {
            let (inputs, outputs) = (w[0], w[1]);
            let s = LayerSpan {
                inputs,
                outputs,
                weight: at,
                bias: at + inputs * outputs,
            };
            at += (inputs + 1) * outputs;
            s
        })
        .collect()
}

/// The MLP as flat parameters: `sizes[0]` inputs, hidden layers activated,
/// the last layer linear.
#[derive(Debug, Clone, PartialEq)]
pub struct CpuMlp {
    sizes: Vec<usize>,
    spans: Vec<LayerSpan>,
    params: Vec<f32>,
}

impl CpuMlp {
    /// Zero parameters for layer widths `sizes` (inputs, hidden..., outputs).
    ///
    /// # Panics
    ///
    /// With fewer than two sizes or a zero width.
    pub fn zeros(sizes: &[usize]) -> CpuMlp {
        assert!(
            sizes.len() >= 2 && !sizes.contains(&0),
            "an MLP needs at least two non-zero widths, got {sizes:?}"
        );
        let spans = spans(sizes);
        let last = spans.last().expect("at least one layer");
        let n = last.bias + last.outputs;
        CpuMlp {
            sizes: sizes.to_vec(),
            spans,
            params: vec![0.0; n],
        }
    }

    /// The parameters of `layers` (nik-infer's layout, e.g. `Mlp::export`).
    ///
    /// # Panics
    ///
    /// When the layers do not chain (`outputs` of one = `inputs` of the
    /// next) or a weight or bias has the wrong length.
    pub fn from_dense(layers: &[Dense]) -> CpuMlp {
        assert!(!layers.is_empty(), "an MLP needs at least one layer");
        let mut sizes = vec![layers[0].inputs];
        for (k, l) in layers.iter().enumerate() {
            assert_eq!(l.inputs, sizes[k], "layer {k} does not chain");
            assert_eq!(l.weight.len(), l.inputs * l.outputs, "layer {k} weight");
            assert_eq!(l.bias.len(), l.outputs, "layer {k} bias");
            sizes.push(l.outputs);
        }
        let mut mlp = CpuMlp::zeros(&sizes);
        for (l, s) in layers.iter().zip(&mlp.spans) {
            mlp.params[s.weight..s.bias].copy_from_slice(&l.weight);
            mlp.params[s.bias..s.bias + s.outputs].copy_from_slice(&l.bias);
        }
        mlp
    }

    /// The layers in nik-infer's layout.
    pub fn to_dense(&self) -> Vec<Dense> {
        self.spans
            .iter()
            .map(|s| Dense {
                inputs: s.inputs,
                outputs: s.outputs,
                weight: self.params[s.weight..s.bias].to_vec(),
                bias: self.params[s.bias..s.bias + s.outputs].to_vec(),
            })
            .collect()
    }

    /// Layer widths: inputs, hidden..., outputs.
    pub fn sizes(&self) -> &[usize] {
        &self.sizes
    }

    pub fn inputs(&self) -> usize {
        self.sizes[0]
    }

    pub fn outputs(&self) -> usize {
        *self.sizes.last().expect("at least two sizes")
    }

    /// Number of parameters (the length of the parameter and gradient vectors).
    pub fn len(&self) -> usize {
        self.params.len()
    }

    pub fn is_empty(&self) -> bool {
        self.params.is_empty()
    }

    pub fn params(&self) -> &[f32] {
        &self.params
    }

    pub fn params_mut(&mut self) -> &mut [f32] {
        &mut self.params
    }

    /// `(weight, bias)` ranges of layer `k` in the flat vector.
    pub fn layer_ranges(&self, k: usize) -> (std::ops::Range<usize>, std::ops::Range<usize>) {
        let s = self.spans[k];
        (s.weight..s.bias, s.bias..s.bias + s.outputs)
    }

    /// A workspace for blocks of up to `max_rows` rows, with the fastest kernel.
    pub fn workspace(&self, max_rows: usize) -> Workspace {
        Workspace::new(self, max_rows, MatKernel::detect())
    }

    fn check_workspace(&self, ws: &Workspace) {
        assert_eq!(ws.sizes, self.sizes, "workspace built for another network");
    }

    /// The outputs for the `rows` rows of `x` (row-major, `inputs` wide),
    /// keeping what [`CpuMlp::backward`] needs in `ws`.
    ///
    /// # Panics
    ///
    /// When `x` is not `rows × inputs`, `rows` is 0 or exceeds the
    /// workspace's, or `ws` belongs to another shape of network.
    pub fn forward<'w>(
        &self,
        ws: &'w mut Workspace,
        act: Activation,
        x: &[f32],
        rows: usize,
    ) -> &'w [f32] {
        assert_eq!(x.len(), rows * self.inputs(), "x must be rows × inputs");
        self.forward_input(ws, act, Input::Rows(x))
    }

    /// [`CpuMlp::forward`] of the rows `index` of the row-major table
    /// `data` (`inputs` wide), gathered straight into the workspace.
    pub fn forward_indexed<'w>(
        &self,
        ws: &'w mut Workspace,
        act: Activation,
        data: &[f32],
        index: &[usize],
    ) -> &'w [f32] {
        self.forward_input(
            ws,
            act,
            Input::Gather {
                data,
                index,
                also: &[],
                also_width: 0,
            },
        )
    }

    fn forward_input<'w>(&self, ws: &'w mut Workspace, act: Activation, x: Input) -> &'w [f32] {
        self.check_workspace(ws);
        let inputs = self.inputs();
        let rows = x.rows(inputs);
        assert!(
            rows >= 1 && rows <= ws.max_rows,
            "{rows} rows for a workspace of at most {}",
            ws.max_rows
        );
        x.copy_into(inputs, &mut ws.input[..rows * inputs]);
        let last = self.spans.len() - 1;
        for (k, s) in self.spans.iter().enumerate() {
            let (inp, out) = (s.inputs, s.outputs);
            // Z = A W^T: the transposed weight has rows of `out` contiguous.
            let wt = &mut ws.wt[s.weight..s.bias];
            transpose(&self.params[s.weight..s.bias], out, inp, wt);
            let (before, rest) = ws.acts.split_at_mut(k);
            let prev: &[f32] = if k == 0 {
                &ws.input[..rows * inp]
            } else {
                &before[k - 1][..rows * inp]
            };
            let z = &mut rest[0][..rows * out];
            matmul(
                ws.kernel,
                rows,
                out,
                inp,
                z,
                out,
                Mat {
                    data: prev,
                    rs: inp,
                    cs: 1,
                },
                Mat {
                    data: wt,
                    rs: out,
                    cs: 1,
                },
                None,
            );
            let bias = &self.params[s.bias..s.bias + out];
            if k < last {
                activate(act, z, bias, &mut ws.derivs[k][..rows * out]);
            } else {
                add_bias(z, bias);
            }
        }
        ws.rows = rows;
        &ws.acts[last][..rows * self.outputs()]
    }

    /// The gradient, into `grads` (overwritten, the parameters' layout), of
    /// a loss whose derivative with respect to the outputs of the last
    /// [`CpuMlp::forward`] on `ws` is `d_out` (`rows × outputs`).
    ///
    /// # Panics
    ///
    /// Without a forward pass on `ws`, or with slices of the wrong length.
    pub fn backward(&self, ws: &mut Workspace, d_out: &[f32], grads: &mut [f32]) {
        self.check_workspace(ws);
        self.backward_parts(
            ws.kernel,
            ws.rows,
            &ws.input,
            &ws.acts,
            &ws.derivs,
            &mut ws.delta,
            &mut ws.wt,
            d_out,
            grads,
        );
    }

    #[allow(clippy::too_many_arguments)]
    fn backward_parts(
        &self,
        kernel: MatKernel,
        rows: usize,
        input: &[f32],
        acts: &[Vec<f32>],
        derivs: &[Vec<f32>],
        delta: &mut [Vec<f32>; 2],
        scratch: &mut [f32],
        d_out: &[f32],
        grads: &mut [f32],
    ) {
        assert!(rows >= 1, "backward needs a forward pass first");
        assert_eq!(
            d_out.len(),
            rows * self.outputs(),
            "d_out must be rows × outputs"
        );
        assert_eq!(
            grads.len(),
            self.len(),
            "grads must have the parameters' length"
        );
        let last = self.spans.len() - 1;
        let [even, odd] = delta;
        for (k, s) in self.spans.iter().enumerate().rev() {
            let (inp, out) = (s.inputs, s.outputs);
            let prev: &[f32] = if k == 0 {
                &input[..rows * inp]
            } else {
                &acts[k - 1][..rows * inp]
            };
            // dLoss/dZ of this layer lives in delta[k % 2]; the next (lower)
            // layer's goes to the other buffer.
            let (cur, next) = if k % 2 == 0 {
                (&even[..], &mut *odd)
            } else {
                (&odd[..], &mut *even)
            };
            let cur = if k == last { d_out } else { &cur[..rows * out] };
            let (gw, gb) = grads[s.weight..s.bias + out].split_at_mut(inp * out);
            // dW = dZ^T A (outputs × inputs), summed over the rows.
            if inp < 16 && out > inp {
                // Few inputs (the first layer): dW^T = A^T dZ has rows as wide
                // as the outputs (whole vectors), then it is transposed.
                let t = &mut scratch[..inp * out];
                matmul(
                    kernel,
                    inp,
                    out,
                    rows,
                    t,
                    out,
                    Mat {
                        data: prev,
                        rs: 1,
                        cs: inp,
                    },
                    Mat {
                        data: cur,
                        rs: out,
                        cs: 1,
                    },
                    None,
                );
                transpose(t, inp, out, gw);
            } else {
                matmul(
                    kernel,
                    out,
                    inp,
                    rows,
                    gw,
                    inp,
                    Mat {
                        data: cur,
                        rs: 1,
                        cs: out,
                    },
                    Mat {
                        data: prev,
                        rs: inp,
                        cs: 1,
                    },
                    None,
                );
            }
            column_sums(cur, gb);
            if k > 0 {
                // dZ of the layer below = (dZ W) * f'(z).
                let next = &mut next[..rows * inp];
                matmul(
                    kernel,
                    rows,
                    inp,
                    out,
                    next,
                    inp,
                    Mat {
                        data: cur,
                        rs: out,
                        cs: 1,
                    },
                    Mat {
                        data: &self.params[s.weight..s.bias],
                        rs: inp,
                        cs: 1,
                    },
                    Some(&derivs[k - 1][..rows * inp]),
                );
            }
        }
    }

    /// Forward and backward of `rows` rows with the loss computed by `loss`:
    /// it receives the outputs (`rows × outputs`) and writes dLoss/dOutput
    /// into its second argument, returning the loss (whatever the caller
    /// wants summed). The gradient goes into `grads` (overwritten).
    pub fn gradients_with<F>(
        &self,
        ws: &mut Workspace,
        act: Activation,
        x: &[f32],
        rows: usize,
        grads: &mut [f32],
        loss: F,
    ) -> f64
    where
        F: FnOnce(&[f32], &mut [f32]) -> f64,
    {
        assert_eq!(x.len(), rows * self.inputs(), "x must be rows × inputs");
        self.gradients_input(ws, act, Input::Rows(x), grads, loss)
    }

    pub(crate) fn gradients_input<F>(
        &self,
        ws: &mut Workspace,
        act: Activation,
        x: Input,
        grads: &mut [f32],
        loss: F,
    ) -> f64
    where
        F: FnOnce(&[f32], &mut [f32]) -> f64,
    {
        self.forward_input(ws, act, x);
        let n = ws.rows * self.outputs();
        let last = self.spans.len() - 1;
        let value = loss(&ws.acts[last][..n], &mut ws.d_out[..n]);
        self.backward_parts(
            ws.kernel,
            ws.rows,
            &ws.input,
            &ws.acts,
            &ws.derivs,
            &mut ws.delta,
            &mut ws.wt,
            &ws.d_out[..n],
            grads,
        );
        value
    }

    /// The gradient of `sum(loss(pred - y)) / batch_elements` over these
    /// `rows` rows into `grads` (overwritten); returns the loss sum (not
    /// divided). With `batch_elements` the whole batch's `rows × outputs`,
    /// the gradients of a batch's parts add up to the batch mean's, as
    /// `part_gradients` in burn's engine (`gpu` feature).
    #[allow(clippy::too_many_arguments)]
    pub fn gradients(
        &self,
        ws: &mut Workspace,
        act: Activation,
        loss: LossKind,
        x: &[f32],
        y: &[f32],
        rows: usize,
        batch_elements: usize,
        grads: &mut [f32],
    ) -> f64 {
        assert_eq!(y.len(), rows * self.outputs(), "y must be rows × outputs");
        let scale = 1.0 / batch_elements as f32;
        self.gradients_with(ws, act, x, rows, grads, |pred, d| {
            loss_gradient(loss, pred, y, scale, d)
        })
    }
}

/// Buffers of one forward and backward pass over up to `max_rows` rows,
/// allocated once: the input copy, each layer's activations (the last
/// layer's are the outputs) and activation derivatives, two dLoss/dZ
/// buffers, dLoss/dOutput and the transposed weights (scratch in the
/// backward pass).
#[derive(Debug, Clone)]
pub struct Workspace {
    kernel: MatKernel,
    sizes: Vec<usize>,
    max_rows: usize,
    /// Rows of the last forward pass (0: none yet).
    rows: usize,
    input: Vec<f32>,
    acts: Vec<Vec<f32>>,
    derivs: Vec<Vec<f32>>,
    delta: [Vec<f32>; 2],
    d_out: Vec<f32>,
    wt: Vec<f32>,
}

impl Workspace {
    /// Buffers for `mlp`'s shape and blocks of up to `max_rows` rows, whose
    /// matrix products use `kernel`.
    ///
    /// # Panics
    ///
    /// When `max_rows` is 0 or `kernel` is not available on this CPU.
    pub fn new(mlp: &CpuMlp, max_rows: usize, kernel: MatKernel) -> Workspace {
        assert!(max_rows >= 1, "a workspace needs at least one row");
        assert!(
            kernel.is_available(),
            "{kernel:?} is not available on this CPU"
        );
        let sizes = mlp.sizes.clone();
        let layers = sizes.len() - 1;
        let hidden = &sizes[1..layers];
        let widest_hidden = hidden.iter().copied().max().unwrap_or(0);
        Workspace {
            kernel,
            max_rows,
            rows: 0,
            input: vec![0.0; max_rows * sizes[0]],
            acts: sizes[1..]
                .iter()
                .map(|&w| vec![0.0; max_rows * w])
                .collect(),
            derivs: hidden.iter().map(|&w| vec![0.0; max_rows * w]).collect(),
            delta: std::array::from_fn(|_| vec![0.0; max_rows * widest_hidden]),
            d_out: vec![0.0; max_rows * sizes[layers]],
            wt: vec![0.0; mlp.len()],
            sizes,
        }
    }

    pub fn kernel(&self) -> MatKernel {
        self.kernel
    }

    pub fn max_rows(&self) -> usize {
        self.max_rows
    }
}
