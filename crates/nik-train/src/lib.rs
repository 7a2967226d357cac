//! Training of nik's inverse-kinematics network (SPEC 3) with burn.
//!
//! [`train`] fits the MLP `(x, y, z, q1_in…qn_in) -> 128 -> 128 -> 64 -> n`
//! (hidden widths configurable, last layer linear) to a
//! [`nik_data::Dataset`] and returns a [`nik_infer::Model`] ready to
//! [`save`](nik_infer::Model::save), with its [`ModelMeta`](nik_infer::ModelMeta)
//! filled in (robot, layer sizes, activation, output mode, normalisation,
//! seed, the training config as JSON and the final metrics).
//!
//! This crate must not depend on ROS, plotting or the CLI; it knows
//! kinematics (`nik-kinematics`), data (`nik-data`), the model file
//! (`nik-infer`) and burn.
//!
//! # What a run does
//!
//! * A seeded random 10 % of the rows is held out for validation (not the
//!   last rows). Inputs are standardised with the mean and std of the
//!   training rows, and so are the outputs (`q`, or `q - q_in` with
//!   [`OutputMode::Residual`](nik_infer::OutputMode)); the statistics go
//!   into the model's `Normalisation` (a constant column gets std 1).
//! * Batches (450) are reshuffled every epoch from the seed. The loss
//!   ([`LossKind`]) is the mean over the batch's standardised outputs.
//! * After every epoch the validation mean absolute joint error in radians
//!   (de-normalised, whatever the loss) drives early stopping exactly as
//!   SPEC 3: an epoch counts as an improvement only if it beats the last
//!   counted one by `min_delta` (0.0005 rad); `patience` (10) epochs without
//!   one stop the run; the weights kept are those of the epoch with the
//!   lowest value.
//! * The metrics include the validation position error (forward kinematics
//!   of the predicted joints against the row's target position), mean and
//!   max in mm.
//!
//! # Optimizers, losses, schedules
//!
//! [`OptimizerKind`]: SGD (no momentum), RMSprop (rho 0.9, no momentum),
//! Adam and Nadam, all with Keras's defaults (lr 0.01 for SGD, 0.001 for the
//! others, betas 0.9/0.999, epsilon 1e-7). Nadam is [`Nadam`], a burn
//! `Optimizer` in the Keras 3 formulation. Losses: mse, mae, Huber (delta 1)
//! and a stable log-cosh. Schedules: see [`Schedule`].
//!
//! # Measured defaults
//!
//! Adam / swish / mse, default 135,000-row sim dataset, seed 0, 2 threads;
//! validation position error in mm (mean / max) of the kept model:
//!
//! | schedule (SPEC 3 early stopping) | residual | absolute |
//! |---|---|---|
//! | constant 1e-3 (the seed's) | 1.42 / 10.6 (79 epochs) | 1.93 / 13.1 (63) |
//! | one-cycle, peak 3e-3 | 2.44 / 11.8 (55) | 2.75 / 15.0 (63) |
//! | one-cycle, peak 1e-2 (the default peak) | 2.00 / 11.7 (62) | – |
//! | cosine 1e-3 | 1.68 / 9.0 (58) | 1.93 / 13.4 (61) |
//! | **plateau** (3e-3, annealed at the first plateau) | **1.01 / 7.3 (55)**; seeds 1, 2: 1.10 / 7.9, 1.17 / 10.8 | 1.69 / 12.0 (61) |
//!
//! Without early stopping (all 170 epochs) one-cycle with peak 1e-2 reaches
//! 0.46 / 3.9 mm (residual; 0.0014 rad), peak 3e-3 0.59 / 4.8 mm (absolute
//! 0.62 / 6.9). SPEC 3's `min_delta` of 0.0005 rad is larger than the joint
//! error that 0.2 mm needs (~0.0004 rad), so SPEC 3 early stopping ends
//! every schedule at about 1 mm; the default is the schedule that does best
//! under it ([`Schedule::ReduceOnPlateau`]) with residual outputs.
//!
//! # Speed and reproducibility
//!
//! Each batch is split into `threads` contiguous parts whose gradients are
//! computed in parallel (separate autodiff graphs on shared weights) and
//! summed in a fixed order; flex's own matmul threading runs in the same
//! private pool. The hidden activations use a fused, vectorised kernel with
//! its own backward pass (module `fused`), several times faster than burn's
//! composite `x * sigmoid(x)` on flex. The same seed and the same thread
//! count give bit-identical weights on one machine (the vector kernels are
//! chosen by CPU features). `benches/train.rs` measures seconds per epoch.
//!
//! # GPU
//!
//! The `wgpu` and `cuda` Cargo features (off by default) make
//! [`TrainDevice::Wgpu`] / [`TrainDevice::Cuda`] available; the default
//! build needs no GPU or toolkit.

mod config;
mod error;
mod fused;
mod history;
mod loss;
mod nadam;
mod net;
mod optim;
mod schedule;
mod train;

pub use config::{
    DEFAULT_BATCH, DEFAULT_EPOCHS, DEFAULT_HIDDEN, DEFAULT_MIN_DELTA, DEFAULT_PATIENCE,
    DEFAULT_VAL_FRACTION, LossKind, OptimizerKind, Schedule, TrainConfig, TrainDevice,
};
pub use error::TrainError;
pub use history::{HISTORY_HEADER, history_csv, write_history_csv};
pub use loss::loss_reference;
pub use nadam::{KERAS3_MOMENTUM_DECAY, LEGACY_MOMENTUM_DECAY, Nadam, NadamConfig, NadamState};
pub use schedule::{
    COSINE_END_DIVISOR, ONE_CYCLE_DIV, ONE_CYCLE_FINAL_DIV, ONE_CYCLE_PEAK_FACTOR,
    ONE_CYCLE_WARMUP, PLATEAU_ANNEAL_EPOCHS, PLATEAU_DROP, PLATEAU_END_DIVISOR, PLATEAU_PATIENCE,
    PLATEAU_START_FACTOR,
};
pub use train::{EpochRecord, TrainOutcome, train};
