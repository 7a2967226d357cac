//! Training of nik's inverse-kinematics network (SPEC 3).
//!
//! [`train`] fits the MLP `(x, y, z, q1_in…qn_in) -> 128 -> 128 -> 64 -> n`
//! (hidden widths configurable, last layer linear) to a
//! [`nik_data::Dataset`] and returns a [`nik_infer::Model`] ready to
//! [`save`](nik_infer::Model::save), with its [`ModelMeta`](nik_infer::ModelMeta)
//! filled in (robot, layer sizes, activation, output mode, normalisation,
//! seed, the [`TrainingRecord`](nik_infer::TrainingRecord) of the run and
//! its [`TrainingMetrics`](nik_infer::TrainingMetrics)). The training
//! vocabulary ([`OptimizerKind`], [`LossKind`], [`Schedule`], …) is
//! nik-infer's, re-exported here: the model file records it.
//!
//! This crate must not depend on ROS, plotting or the CLI; it knows
//! kinematics (`nik-kinematics`), data (`nik-data`), the model file
//! (`nik-infer`), seeds (`nik-rng`) and, with the `gpu` feature only (for
//! GPUs and as its tests' oracle), burn.
//!
//! # Two protocols (SPEC 3.1)
//!
//! * [`TrainConfig::seed`] reruns the seed's Keras experiment: inputs
//!   standardised on the training split, raw radian outputs and losses,
//!   Glorot-uniform weights and zero biases, the constant Keras rate and
//!   Keras 3's optimizer formulas ([`KerasConfig`]), SPEC 3 early
//!   stopping.
//! * [`TrainConfig::nik`] (the default) is nik's recipe: standardised
//!   inputs and residual outputs, rows drawn fresh from the forward
//!   kinematics every epoch (mostly small perturbations, the steps a
//!   tracking arm takes), a loss on the reached tool position beside the
//!   joint loss, one-cycle over the whole budget without early stopping.
//!   A pose network's step is scaled by the size of the tool's error
//!   instead ([`POSE_OUTPUT_MODE`], `OutputMode::Scaled`), and its
//!   position loss gains the orientation error, both relative to that size.
//!   The experiments that chose it are in docs/BENCHMARKS.md.
//!
//! # What a run does
//!
//! * A seeded random 10 % of the dataset's rows is held out for validation
//!   (not the last rows); the training rows are the rest, or fresh rows
//!   every epoch ([`TrainRows::Fresh`]). The normalisation statistics come from
//!   the training split and go into the model's `Normalisation`.
//! * Batches are reshuffled every epoch from the seed. The loss
//!   ([`LossKind`]) is the mean over the batch's outputs, plus the
//!   position loss where it is on. SGD's gradient is clipped to a global
//!   norm of [`SGD_CLIP_NORM`] under every protocol but `seed`
//!   ([`TrainConfig::clip_norm`]).
//! * After every epoch the validation mean absolute joint error in radians
//!   (de-normalised, whatever the loss) is measured; SPEC 3 early stopping
//!   (where on) watches it: an epoch counts as an improvement only if it
//!   beats the last counted one by `min_delta` (0.0005 rad); `patience`
//!   (10) epochs without one stop the run. The weights kept are those of
//!   the epoch with the lowest value.
//! * The metrics include the validation position error (forward kinematics
//!   of the predicted joints against the row's target position), mean and
//!   max in mm.
//!
//! Optimizers: SGD, RMSprop, Adam and Nadam in Keras 3's formulation
//! ([`KerasConfig`]) with Keras's defaults. Losses: mse, mae, Huber
//! (delta 1) and a stable log-cosh. Schedules: see [`Schedule`].
//!
//! # Speed and reproducibility
//!
//! On the CPU the batch steps run on [`cpu`], a burn-free engine: flat f32
//! parameters, hand-written forward and backward passes with register-tiled
//! AVX-512 matrix products (the `gemm` crate elsewhere), nothing allocated
//! per batch. Each batch is split into `threads` contiguous parts whose
//! gradients are computed in parallel and summed in a fixed order, so the
//! same seed and the same thread count give bit-identical weights for one
//! kernel: nik-infer's [`Kernel::detect`](nik_infer::Kernel::detect), the
//! best of the CPU or the one the `NIK_KERNEL` environment variable names
//! (`avx512`: nik's AVX-512 products and 16-lane activations; `avx2` and
//! `scalar`: the `gemm` crate's products and the portable activations).
//! No kernel uses a vendor-dependent estimate instruction, so the bits do
//! not depend on the CPU's vendor; the `gemm` crate picks its own
//! microkernel from the CPU's features (AVX-512F, else FMA), which
//! `NIK_KERNEL` does not reach (see [`cpu::MatKernel::Gemm`]).
//! `benches/train.rs` measures seconds per epoch; docs/BENCHMARKS.md has
//! the figures.
//!
//! # GPU
//!
//! The `wgpu` and `cuda` Cargo features (off by default) make
//! [`TrainDevice::Wgpu`] / [`TrainDevice::Cuda`] available: there burn's
//! autodiff computes the steps (same initial weights, batches and Keras
//! formulas). Both imply the `gpu` feature, which brings burn in; alone it
//! compiles burn's CPU backend, the oracle the CPU engine's tests compare
//! against (the test command enables it). The default build compiles no
//! burn and needs no GPU or toolkit; a GPU device asked of a build without
//! its feature is [`TrainError::DeviceNotBuilt`].

#[doc(hidden)]
pub mod bench;
mod cold_table;
mod config;
pub mod cpu;
mod engine;
mod error;
#[cfg(feature = "gpu")]
mod gpu;
mod history;
mod init;
mod keras;
mod loss;
mod position;
mod rows;
mod schedule;
mod stopping;
mod train;
mod validation;

pub use cold_table::{
    DEFAULT_COLD_START_ROWS, GrownTable, MAX_COLD_START_ROWS, TableConfig, add_cold_start,
    grow_table,
};
pub use config::{
    DEFAULT_BATCH, DEFAULT_EPOCHS, DEFAULT_HIDDEN, DEFAULT_MIN_DELTA, DEFAULT_PATIENCE,
    DEFAULT_VAL_FRACTION, LossKind, MAX_WEIGHTS, NIK_FRESH_EPS, NIK_POSITION_LOSS, OptimizerKind,
    POSE_OUTPUT_MODE, Protocol, SGD_CLIP_NORM, Schedule, TrainConfig, TrainDevice, TrainRows,
};
pub use error::TrainError;
#[cfg(feature = "gpu")]
pub use gpu::{KerasOptimizer, KerasState};
pub use history::{HISTORY_HEADER, history_csv, write_history_csv};
pub use keras::{KERAS3_MOMENTUM_DECAY, KerasConfig, LEGACY_MOMENTUM_DECAY};
pub use loss::loss_reference;
pub use schedule::{
    COSINE_END_DIVISOR, ONE_CYCLE_DIV, ONE_CYCLE_FINAL_DIV, ONE_CYCLE_PEAK_FACTOR,
    ONE_CYCLE_WARMUP, PLATEAU_ANNEAL_EPOCHS, PLATEAU_DROP, PLATEAU_END_DIVISOR, PLATEAU_PATIENCE,
    PLATEAU_START_FACTOR,
};
pub use train::{EpochRecord, POSE_LR, TrainOutcome, train, train_until};
