//! The prepared inference engine.

use std::ffi::OsStr;
use std::fmt;
use std::sync::OnceLock;

use rayon::prelude::*;

use crate::kernels::{Act, AlignedBuf, Packed, scalar};
#[cfg(target_arch = "x86_64")]
use crate::kernels::{avx2, avx512};
use crate::model::{Dense, Model, OutputMode, Target};

/// An instruction-set path of the engine, chosen at run time.
///
/// Within one kernel the results are the same bits on every CPU that runs
/// it (every operation is exactly rounded IEEE arithmetic: no reciprocal
/// estimates, whose bits differ between CPU vendors); the kernels differ
/// from each other by an ulp here and there (the SIMD kernels fuse their
/// multiply-adds, the portable one does not).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Kernel {
    /// AVX-512F, 16 lanes (x86-64).
    Avx512,
    /// AVX2 + FMA, 8 lanes (x86-64).
    Avx2,
    /// Portable code for any CPU.
    Scalar,
}

// Declared best first: `ALL` is the order `best` tries them in.
nik_names::named!(Kernel, "kernel" {
    Avx512 => "avx512",
    Avx2 => "avx2",
    Scalar => "scalar",
});

/// The environment variable that forces the kernel of a process: `auto`
/// (or unset, or empty: the best this CPU runs), `avx512`, `avx2` or
/// `scalar`. [`Kernel::detect`] reads it, and nik-train's CPU engine
/// follows `detect`, so one variable picks every vector path of a run (to
/// test each path on one machine, or to reproduce another machine's bits).
pub const KERNEL_ENV: &str = "NIK_KERNEL";

/// Why [`KERNEL_ENV`] names no kernel this process can run.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum KernelChoiceError {
    /// Neither `auto` nor a kernel's name.
    #[error(
        "{}={value:?} is not a kernel; expected auto, {}",
        KERNEL_ENV,
        <Kernel as nik_names::Named>::names()
    )]
    Unknown {
        /// The variable's value, as given (lossily decoded).
        value: String,
    },
    /// A kernel whose instructions this CPU lacks: refused, since running
    /// it would kill the process with an illegal instruction.
    #[error(
        "{}={kernel}: this CPU lacks {}; unset it or choose auto, or a kernel this CPU has",
        KERNEL_ENV,
        kernel.features()
    )]
    Unavailable { kernel: Kernel },
}

impl Kernel {
    /// The kernel of this process: the one [`KERNEL_ENV`] names, else the
    /// best this CPU runs ([`Kernel::best`]). The variable is read once;
    /// every later call returns the same kernel.
    ///
    /// # Panics
    /// If `NIK_KERNEL` is neither `auto` nor a kernel's name, or names a
    /// kernel this CPU lacks (the message names the variable and value);
    /// [`Kernel::from_env`] returns that error instead, for a program to
    /// report at startup.
    pub fn detect() -> Kernel {
        Kernel::from_env().unwrap_or_else(|e| panic!("{e}"))
    }

    /// [`Kernel::detect`]'s choice, or why `NIK_KERNEL` allows none.
    pub fn from_env() -> Result<Kernel, KernelChoiceError> {
        static CHOICE: OnceLock<Result<Kernel, KernelChoiceError>> = OnceLock::new();
        CHOICE
            .get_or_init(|| Kernel::choose(std::env::var_os(KERNEL_ENV).as_deref()))
            .clone()
    }

    /// What a value of `NIK_KERNEL` selects on this CPU (`None`: unset).
    /// Names as everywhere in nik: surrounding spaces and ASCII case
    /// ignored.
    pub fn choose(value: Option<&OsStr>) -> Result<Kernel, KernelChoiceError> {
        let text = value.map(OsStr::to_string_lossy).unwrap_or_default();
        let name = text.trim();
        if name.is_empty() || name.eq_ignore_ascii_case("auto") {
            return Ok(Kernel::best());
        }
        let kernel: Kernel = name.parse().map_err(|_| KernelChoiceError::Unknown {
            value: text.to_string(),
        })?;
        if kernel.is_available() {
            Ok(kernel)
        } else {
            Err(KernelChoiceError::Unavailable { kernel })
        }
    }

    /// The best kernel this CPU runs (detected at run time, never assumed
    /// at compile time), whatever `NIK_KERNEL` says.
    pub fn best() -> Kernel {
        Kernel::ALL
            .into_iter()
            .find(|k| k.is_available())
            .unwrap_or(Kernel::Scalar)
    }

    /// Whether this CPU has the instructions of this kernel.
    pub fn is_available(self) -> bool {
        match self {
            #[cfg(target_arch = "x86_64")]
            Kernel::Avx512 => std::arch::is_x86_feature_detected!("avx512f"),
            #[cfg(target_arch = "x86_64")]
            Kernel::Avx2 => {
                std::arch::is_x86_feature_detected!("avx2")
                    && std::arch::is_x86_feature_detected!("fma")
            }
            #[cfg(not(target_arch = "x86_64"))]
            Kernel::Avx512 | Kernel::Avx2 => false,
            Kernel::Scalar => true,
        }
    }

    /// The CPU features this kernel needs, in words (`"avx512f"`,
    /// `"avx2 and fma"`, `"nothing"`), for messages.
    pub fn features(self) -> &'static str {
        match self {
            Kernel::Avx512 => "avx512f",
            Kernel::Avx2 => "avx2 and fma",
            Kernel::Scalar => "nothing",
        }
    }

    /// Floats per vector in this kernel's weight layout.
    pub fn lanes(self) -> usize {
        match self {
            #[cfg(target_arch = "x86_64")]
            Kernel::Avx512 => avx512::LANES,
            #[cfg(target_arch = "x86_64")]
            Kernel::Avx2 => avx2::LANES,
            _ => scalar::LANES,
        }
    }

    /// The kernel's whole-network passes for one row and for a tile, and
    /// the rows of a tile. Calling them needs the kernel's instructions.
    pub(crate) fn forwards(self) -> (ForwardFn, ForwardFn, usize) {
        match self {
            #[cfg(target_arch = "x86_64")]
            Kernel::Avx512 => (
                avx512::forward::<1>,
                avx512::forward::<{ avx512::TILE_ROWS }>,
                avx512::TILE_ROWS,
            ),
            #[cfg(target_arch = "x86_64")]
            Kernel::Avx2 => (
                avx2::forward::<1>,
                avx2::forward::<{ avx2::TILE_ROWS }>,
                avx2::TILE_ROWS,
            ),
            _ => (
                scalar::forward::<1>,
                scalar::forward::<{ scalar::TILE_ROWS }>,
                scalar::TILE_ROWS,
            ),
        }
    }
}

/// A kernel's whole-network pass (see `avx512::forward` for the contract).
pub(crate) type ForwardFn =
    unsafe fn(&[Packed], *const f32, usize, *mut f32, *mut f32, usize) -> *const f32;

/// The network of a [`Model`], prepared for fast f32 inference.
///
/// The input normalisation is folded into the first layer and the output
/// de-normalisation into the last, so a query is only the dense layers
/// and activations (plus `q_in` in residual and scaled mode). Weights are re-laid out
/// in vector panels for the kernel chosen at construction.
#[derive(Clone)]
pub struct Network {
    kernel: Kernel,
    layers: Vec<Packed>,
    inputs: usize,
    outputs: usize,
    mode: OutputMode,
    target: Target,
    /// Floats per row of the layer buffers: the widest padded layer.
    stride: usize,
    single: ForwardFn,
    tile: ForwardFn,
    tile_rows: usize,
}

impl fmt::Debug for Network {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let widths: Vec<usize> = std::iter::once(self.inputs)
            .chain(self.layers.iter().map(|l| l.outputs))
            .collect();
        f.debug_struct("Network")
            .field("kernel", &self.kernel)
            .field("layer_sizes", &widths)
            .field("mode", &self.mode)
            .finish()
    }
}

/// Per-query working memory of [`Network::forward`]: allocate once with
/// [`Scratch::new`], reuse for every query.
#[derive(Debug, Clone)]
pub struct Scratch {
    a: AlignedBuf,
    b: AlignedBuf,
}

impl Scratch {
    pub fn new(network: &Network) -> Scratch {
        Scratch {
            a: AlignedBuf::zeros(network.stride),
            b: AlignedBuf::zeros(network.stride),
        }
    }
}

/// Working memory of one batch worker.
struct Tile {
    a: AlignedBuf,
    b: AlignedBuf,
    /// The last, partial tile's rows, zero-padded.
    x: Vec<f32>,
}

impl Tile {
    fn new(net: &Network) -> Tile {
        Tile {
            a: AlignedBuf::zeros(net.tile_rows * net.stride),
            b: AlignedBuf::zeros(net.tile_rows * net.stride),
            x: vec![0.0; net.tile_rows * net.inputs],
        }
    }
}

/// Rows per parallel work item of [`Network::forward_batch`].
const PAR_CHUNK: usize = 256;

/// The model's layers with the normalisation folded in (computed in f64,
/// rounded once to f32): `x_norm = (x - m) / s` becomes `W' = W / s`,
/// `b' = b - W' m`; `y * os + om` becomes `W' = os W`, `b' = os b + om`.
pub(crate) fn folded_layers(model: &Model) -> Vec<Dense> {
    let norm = &model.meta.normalisation;
    let last = model.layers.len() - 1;
    model
        .layers
        .iter()
        .enumerate()
        .map(|(k, layer)| {
            let (ni, no) = (layer.inputs, layer.outputs);
            let mut w: Vec<f64> = layer.weight.iter().map(|&v| v as f64).collect();
            let mut b: Vec<f64> = layer.bias.iter().map(|&v| v as f64).collect();
            if k == 0 {
                for o in 0..no {
                    for i in 0..ni {
                        let s = norm.input_std[i] as f64;
                        let m = norm.input_mean[i] as f64;
                        w[o * ni + i] /= s;
                        b[o] -= w[o * ni + i] * m;
                    }
                }
            }
            if k == last {
                for o in 0..no {
                    let s = norm.output_std[o] as f64;
                    let m = norm.output_mean[o] as f64;
                    for v in &mut w[o * ni..(o + 1) * ni] {
                        *v *= s;
                    }
                    b[o] = b[o] * s + m;
                }
            }
            Dense {
                inputs: ni,
                outputs: no,
                weight: w.iter().map(|&v| v as f32).collect(),
                bias: b.iter().map(|&v| v as f32).collect(),
            }
        })
        .collect()
}

impl Network {
    /// Prepares `model` for the kernel of this process ([`Kernel::detect`]:
    /// the best of this CPU unless `NIK_KERNEL` names one).
    ///
    /// # Panics
    /// If the model is invalid ([`Model::validate`]); every model that
    /// [`Model::load`] returns is valid. If `NIK_KERNEL` is invalid
    /// ([`Kernel::detect`]).
    pub fn new(model: &Model) -> Network {
        Network::build(model, Kernel::detect())
    }

    /// Prepares `model` for a given kernel, or `None` when this CPU lacks
    /// its instructions (for tests and benchmarks of each path).
    ///
    /// # Panics
    /// As [`Network::new`].
    pub fn with_kernel(model: &Model, kernel: Kernel) -> Option<Network> {
        kernel.is_available().then(|| Network::build(model, kernel))
    }

    fn build(model: &Model, kernel: Kernel) -> Network {
        if let Err(e) = model.validate() {
            panic!("Network: {e}");
        }
        let lanes = kernel.lanes();
        let hidden: Act = model.meta.activation.into();
        let folded = folded_layers(model);
        let last = folded.len() - 1;
        let layers: Vec<Packed> = folded
            .iter()
            .enumerate()
            .map(|(k, d)| {
                let act = if k == last { Act::Identity } else { hidden };
                Packed::new(d.inputs, d.outputs, &d.weight, &d.bias, act, lanes)
            })
            .collect();
        let stride = layers
            .iter()
            .map(|l| l.panels * lanes)
            .max()
            .unwrap_or(lanes);
        let (single, tile, tile_rows) = kernel.forwards();
        Network {
            kernel,
            inputs: folded[0].inputs,
            outputs: folded[last].outputs,
            layers,
            mode: model.meta.output_mode,
            target: model.meta.target,
            stride,
            single,
            tile,
            tile_rows,
        }
    }

    /// Values per input row: the target's encoding, then the current
    /// joints (`target().width() + dof`).
    pub fn inputs(&self) -> usize {
        self.inputs
    }

    /// What the network reaches, which decides its input encoding.
    pub fn target(&self) -> Target {
        self.target
    }

    /// How its outputs become joints (with the target, the encoding).
    pub fn output_mode(&self) -> OutputMode {
        self.mode
    }

    /// Values per output row: `dof` joints.
    pub fn outputs(&self) -> usize {
        self.outputs
    }

    /// The kernel this network runs on.
    pub fn kernel(&self) -> Kernel {
        self.kernel
    }

    /// One query: `input` (x, y, z, q_in...) to `output` joints. Allocates
    /// nothing.
    ///
    /// # Panics
    /// If `input` or `output` has the wrong length, or `scratch` was made
    /// for a smaller network.
    pub fn forward(&self, input: &[f32], output: &mut [f32], scratch: &mut Scratch) {
        assert_eq!(input.len(), self.inputs, "Network::forward input length");
        assert_eq!(output.len(), self.outputs, "Network::forward output length");
        assert!(
            scratch.a.len() >= self.stride && scratch.b.len() >= self.stride,
            "Network::forward: scratch made for a smaller network"
        );
        // SAFETY: the input holds one row of `inputs` floats; the scratch
        // buffers are aligned and hold `stride` floats (checked above); the
        // kernel was checked available when the network was built.
        let res = unsafe {
            (self.single)(
                &self.layers,
                input.as_ptr(),
                self.inputs,
                scratch.a.as_mut_ptr(),
                scratch.b.as_mut_ptr(),
                self.stride,
            )
        };
        // SAFETY: the result buffer holds at least `outputs` floats.
        let res = unsafe { std::slice::from_raw_parts(res, self.outputs) };
        self.finish_row(res, input, output);
    }

    #[inline]
    fn finish_row(&self, res: &[f32], input: &[f32], output: &mut [f32]) {
        // q_in are the last `outputs` inputs, after the target's encoding
        // (whose last value is the error size of a scaled network).
        let q_in = &input[self.inputs - self.outputs..];
        match self.mode {
            OutputMode::Absolute => output.copy_from_slice(&res[..self.outputs]),
            OutputMode::Residual => {
                for ((o, &r), &q) in output.iter_mut().zip(res).zip(q_in) {
                    *o = r + q;
                }
            }
            OutputMode::Scaled => {
                let size = input[self.inputs - self.outputs - 1];
                for ((o, &r), &q) in output.iter_mut().zip(res).zip(q_in) {
                    *o = r * size + q;
                }
            }
        }
    }

    fn check_batch(&self, inputs: &[f32], outputs: &[f32]) -> usize {
        assert!(
            inputs.len().is_multiple_of(self.inputs),
            "forward_batch: {} input values is not a whole number of {}-value rows",
            inputs.len(),
            self.inputs
        );
        let rows = inputs.len() / self.inputs;
        assert_eq!(
            outputs.len(),
            rows * self.outputs,
            "forward_batch: {rows} rows need {} output values",
            rows * self.outputs
        );
        rows
    }

    /// Many queries, row-major (`inputs()` values per input row,
    /// `outputs()` per output row), spread over the rayon thread pool.
    ///
    /// # Panics
    /// If the lengths are not whole rows or do not match.
    pub fn forward_batch(&self, inputs: &[f32], outputs: &mut [f32]) {
        let rows = self.check_batch(inputs, outputs);
        if rows <= PAR_CHUNK || rayon::current_num_threads() <= 1 {
            return self.forward_batch_single_thread(inputs, outputs);
        }
        inputs
            .par_chunks(PAR_CHUNK * self.inputs)
            .zip(outputs.par_chunks_mut(PAR_CHUNK * self.outputs))
            .for_each_init(|| Tile::new(self), |tile, (x, y)| self.run_rows(x, y, tile));
    }

    /// [`Network::forward_batch`] on the calling thread only.
    pub fn forward_batch_single_thread(&self, inputs: &[f32], outputs: &mut [f32]) {
        self.check_batch(inputs, outputs);
        let mut tile = Tile::new(self);
        self.run_rows(inputs, outputs, &mut tile);
    }

    /// Whole tiles straight from `inputs`, the last partial tile through
    /// a zero-padded copy.
    fn run_rows(&self, inputs: &[f32], outputs: &mut [f32], tile: &mut Tile) {
        let (ni, no, tr) = (self.inputs, self.outputs, self.tile_rows);
        let rows = inputs.len() / ni;
        let full = rows / tr * tr;
        let mut t = 0;
        while t < full {
            // SAFETY: rows t..t + tr exist at stride ni; the tile buffers
            // are aligned and hold tile_rows * stride floats.
            let res = unsafe {
                (self.tile)(
                    &self.layers,
                    inputs.as_ptr().add(t * ni),
                    ni,
                    tile.a.as_mut_ptr(),
                    tile.b.as_mut_ptr(),
                    self.stride,
                )
            };
            self.finish_rows(res, tr, &inputs[t * ni..], &mut outputs[t * no..]);
            t += tr;
        }
        if full < rows {
            let n = rows - full;
            tile.x[..n * ni].copy_from_slice(&inputs[full * ni..]);
            tile.x[n * ni..].fill(0.0);
            // SAFETY: tile.x holds tile_rows rows of ni floats.
            let res = unsafe {
                (self.tile)(
                    &self.layers,
                    tile.x.as_ptr(),
                    ni,
                    tile.a.as_mut_ptr(),
                    tile.b.as_mut_ptr(),
                    self.stride,
                )
            };
            self.finish_rows(res, n, &inputs[full * ni..], &mut outputs[full * no..]);
        }
    }

    fn finish_rows(&self, res: *const f32, n: usize, inputs: &[f32], outputs: &mut [f32]) {
        let (ni, no) = (self.inputs, self.outputs);
        // SAFETY: the result buffer holds tile_rows >= n rows at `stride`.
        let res = unsafe { std::slice::from_raw_parts(res, (n - 1) * self.stride + no) };
        for r in 0..n {
            self.finish_row(
                &res[r * self.stride..r * self.stride + no],
                &inputs[r * ni..(r + 1) * ni],
                &mut outputs[r * no..(r + 1) * no],
            );
        }
    }
}
