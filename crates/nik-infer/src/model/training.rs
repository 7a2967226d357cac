//! The training record of a model file (`training`, `metrics`) and the
//! training vocabulary it is written in (SPEC 3: optimizer, loss, schedule,
//! protocol, …).
//!
//! The vocabulary lives here rather than in nik-train, which runs it,
//! because this crate owns the file format and must not depend on the
//! trainer (the crate graph points one way: nik-train → nik-infer). One
//! type per choice, checked when a file is read, shared by both crates
//! (nik-train re-exports them) instead of strings checked twice.
//!
//! Both records serialise with their fields in alphabetical order: format
//! version 1 files were written from a `serde_json` map, whose keys are
//! sorted, and a model written today must be byte-identical to one written
//! then. Fields added since the first format-1 files have serde defaults,
//! so the older files still load.

use serde::{Deserialize, Serialize};

use super::vocab::{Activation, OutputMode};

/// The optimizer (SPEC 3), with Keras's defaults.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum OptimizerKind {
    /// Plain SGD, no momentum.
    Sgd,
    /// RMSprop: rho 0.9, epsilon 1e-7, no momentum, not centred.
    Rmsprop,
    /// Adam: beta1 0.9, beta2 0.999, epsilon 1e-7.
    Adam,
    /// Nadam (Keras 3 formulation, nik-train's `KerasOptimizer`): beta1
    /// 0.9, beta2 0.999, epsilon 1e-7.
    Nadam,
}

nik_names::named!(OptimizerKind, "optimizer" {
    Sgd => "sgd",
    Rmsprop => "rmsprop",
    Adam => "adam",
    Nadam => "nadam",
});

impl OptimizerKind {
    /// Keras's default learning rate: 0.01 for SGD, 0.001 for the others.
    pub fn default_lr(self) -> f64 {
        match self {
            OptimizerKind::Sgd => 0.01,
            _ => 0.001,
        }
    }
}

/// The training loss, computed on standardised outputs (SPEC 3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LossKind {
    /// Mean squared error.
    Mse,
    /// Mean absolute error.
    Mae,
    /// Huber loss with delta 1.0: `x²/2` for `|x| <= 1`, `|x| - 1/2` beyond.
    Huber,
    /// `log(cosh(x))`, computed as `|x| + softplus(-2|x|) - ln 2` so that it
    /// does not overflow for large errors.
    LogCosh,
}

nik_names::named!(LossKind, "loss" {
    Mse => "mse",
    Mae => "mae",
    Huber => "huber",
    LogCosh => "log_cosh",
});

/// The learning-rate schedule. `lr` below is the resolved learning rate of
/// the training configuration (the optimizer's Keras default unless set);
/// the schedules step once per batch unless said otherwise.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Schedule {
    /// `lr` throughout (the seed's choice).
    #[serde(rename = "constant")]
    Constant,
    /// Smith's one-cycle over the `epochs` budget, shaped like PyTorch's
    /// `OneCycleLR`: cosine warm-up from `peak / 25` to `peak` over the
    /// first 30 % of the steps, then cosine annealing to `peak / 25e4`,
    /// with `peak = 10 * lr` (1e-2 for Adam). No momentum cycling. The best
    /// schedule when training runs its whole budget, but its high-rate
    /// middle makes SPEC 3 early stopping end it early.
    #[serde(rename = "one-cycle")]
    OneCycle,
    /// Cosine annealing from `lr` to `lr / 1000` over the `epochs` budget.
    #[serde(rename = "cosine")]
    Cosine,
    /// Reduce on plateau, in one annealed step: `3 * lr` until the first
    /// plateau — 3 epochs without an early-stopping improvement (at least
    /// `min_delta` rad) — then `0.3 x` that, cosine-annealed to 1e-5 of it
    /// over 40 epochs. Measured the best under SPEC 3 early stopping.
    #[serde(rename = "plateau")]
    ReduceOnPlateau,
}

nik_names::named!(Schedule, "schedule" {
    Constant => "constant",
    OneCycle => "one-cycle",
    Cosine => "cosine",
    ReduceOnPlateau => "plateau",
});

/// Where a run's training rows come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum TrainRows {
    /// The dataset's training split, every epoch (SPEC 3).
    #[default]
    Dataset,
    /// Rows drawn fresh from the forward kinematics every epoch: target
    /// joints uniform inside the limits, perturbed as SPEC 2 with the
    /// configuration's `fresh_eps`.
    Fresh,
}

nik_names::named!(TrainRows, "training rows" {
    Dataset => "dataset",
    Fresh => "fresh",
});

/// The training protocol (SPEC 3.1): what is fixed besides the settings.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Protocol {
    /// The seed's Keras experiment: inputs standardised on the training
    /// split (Keras `Normalization`), outputs and losses in raw radians,
    /// Glorot-uniform weights and zero biases. Its defaults (nik-train's
    /// `TrainConfig::seed`) are the constant Keras rate and absolute
    /// outputs.
    Seed,
    /// nik's measured recipe: standardised inputs and outputs, PyTorch-style
    /// initialisation, and the defaults of nik-train's `TrainConfig::nik`.
    /// Models written before SPEC 3.1 record no protocol and were trained
    /// with this one.
    #[default]
    Nik,
}

nik_names::named!(Protocol, "protocol" {
    Seed => "seed",
    Nik => "nik",
});

/// Where training runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TrainDevice {
    /// The CPU threads (the default; needs nothing installed).
    Cpu,
    /// GPU 0 through burn's CUDA backend: only in nik-train builds with the
    /// `cuda` feature, otherwise a configuration error.
    Cuda,
    /// The default GPU through burn's wgpu backend (Vulkan, Metal, DX12):
    /// only in nik-train builds with the `wgpu` feature, otherwise a
    /// configuration error.
    Wgpu,
}

nik_names::named!(TrainDevice, "device" {
    Cpu => "cpu",
    Cuda => "cuda",
    Wgpu => "wgpu",
});

fn yes() -> bool {
    true
}

/// SPEC 2's perturbation width, the only one before fresh rows existed.
fn spec_eps() -> Vec<f64> {
    vec![0.2]
}

/// The resolved settings a model was trained with (the file's `training`):
/// nik-train's `TrainConfig` with the learning rate and thread count it
/// actually used, plus the sizes of the split. Informational: nothing in
/// inference reads it.
///
/// Fields in alphabetical order (see the module doc); those without a
/// default were in every format-1 file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrainingRecord {
    pub activation: Activation,
    /// Rows per batch.
    pub batch: usize,
    pub device: TrainDevice,
    /// SPEC 3 early stopping on (always, before the setting existed).
    #[serde(default = "yes")]
    pub early_stopping: bool,
    /// Decay of the weight average validated and exported (`None`: the raw weights).
    #[serde(default)]
    pub ema: Option<f64>,
    /// The epoch budget.
    pub epochs: usize,
    /// Perturbation widths of the fresh rows, rad.
    #[serde(default = "spec_eps")]
    pub fresh_eps: Vec<f64>,
    /// Fresh rows per epoch as set (`None`: as many as the training split).
    #[serde(default)]
    pub fresh_rows: Option<usize>,
    /// Hidden layer widths.
    pub hidden: Vec<usize>,
    pub loss: LossKind,
    /// The base learning rate used (the optimizer's default when none was set).
    pub lr: f64,
    /// Early stopping threshold, rad of validation joint MAE.
    pub min_delta: f64,
    pub optimizer: OptimizerKind,
    pub output_mode: OutputMode,
    /// Early stopping patience, epochs.
    pub patience: usize,
    /// Weight of the loss on the reached tool position (0: off).
    #[serde(default)]
    pub position_loss: f64,
    /// Absent before SPEC 3.1: those models were trained with nik's protocol.
    #[serde(default)]
    pub protocol: Protocol,
    #[serde(default)]
    pub rows: TrainRows,
    pub schedule: Schedule,
    pub seed: u64,
    /// Worker threads used (the same seed and count give the same weights).
    pub threads: usize,
    /// Training rows per epoch.
    pub train_rows: usize,
    /// Fraction of the dataset held out for validation.
    pub val_fraction: f64,
    /// Validation rows.
    pub val_rows: usize,
}

/// What training measured (the file's `metrics`). Informational.
///
/// Fields in alphabetical order (see the module doc).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrainingMetrics {
    /// The epoch whose weights were kept (1-based).
    pub best_epoch: usize,
    /// Validation loss of the kept weights.
    pub best_val_loss: f64,
    /// Validation mean absolute joint error of the kept weights, rad.
    pub best_val_mae_rad: f64,
    pub epochs_run: usize,
    pub final_train_loss: f64,
    pub final_val_loss: f64,
    /// Wall-clock seconds of the whole run.
    pub seconds: f64,
    pub stopped_early: bool,
    /// Tool orientation error on the validation rows of a pose network,
    /// degrees (absent for a position network).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub val_orientation_error_deg_max: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub val_orientation_error_deg_mean: Option<f64>,
    /// Tool position error on the validation rows, mm.
    pub val_position_error_mm_max: f64,
    pub val_position_error_mm_mean: f64,
}
