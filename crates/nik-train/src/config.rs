//! Training configuration: the choices of SPEC 3 and their defaults.

use nik_infer::{Activation, OutputMode, TrainingRecord};
use serde::{Deserialize, Serialize};

use crate::error::TrainError;

// The training vocabulary lives in nik-infer, beside the model file that
// records it (nik-infer cannot depend on this crate); re-exported here.
pub use nik_infer::{LossKind, OptimizerKind, Protocol, Schedule, TrainDevice, TrainRows};

/// Everything that decides a training run besides the robot and the data.
///
/// `Default` is SPEC 3 (adam, swish, mse, 170 epochs, batch 450, patience
/// 10, min delta 0.0005 rad, 10 % validation, hidden 128-128-64) plus
/// nik's measured choices of schedule and output mode (see the crate docs).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrainConfig {
    /// Older model files, written before protocols existed, were trained with nik's.
    #[serde(default)]
    pub protocol: Protocol,
    pub optimizer: OptimizerKind,
    pub activation: Activation,
    pub loss: LossKind,
    /// Base learning rate; `None` means the optimizer's Keras default
    /// ([`OptimizerKind::default_lr`]). The schedules scale it (see
    /// [`Schedule`]).
    pub lr: Option<f64>,
    pub schedule: Schedule,
    /// Maximum number of epochs (also the length of the one-cycle and cosine schedules).
    pub epochs: usize,
    /// Rows per batch.
    pub batch: usize,
    /// Early stopping: epochs without an improvement of at least
    /// `min_delta` in validation joint MAE before training stops.
    pub patience: usize,
    /// Early stopping threshold in radians (validation mean absolute joint error).
    pub min_delta: f64,
    /// Fraction of rows held out for validation (a seeded random subset).
    pub val_fraction: f64,
    /// Seeds the weight initialisation, the split and every epoch's shuffle.
    pub seed: u64,
    /// Hidden layer widths.
    pub hidden: Vec<usize>,
    pub output_mode: OutputMode,
    /// Stop on SPEC 3's rule (`patience`, `min_delta`); when false every
    /// run trains its whole `epochs` budget, so the schedule completes.
    /// The weights kept are those of the lowest validation error either way.
    #[serde(default = "yes")]
    pub early_stopping: bool,
    /// Where the training rows come from. With [`TrainRows::Fresh`] the
    /// dataset still gives the normalisation and the validation rows.
    #[serde(default)]
    pub rows: TrainRows,
    /// Fresh rows per epoch; `None` = as many as the dataset's training split.
    #[serde(default)]
    pub fresh_rows: Option<usize>,
    /// Perturbation widths of the fresh rows (rad, SPEC 2's `eps`), the rows
    /// split evenly between them.
    #[serde(default = "spec_eps")]
    pub fresh_eps: Vec<f64>,
    /// Keep an exponential moving average of the weights with this decay per
    /// batch and validate and export the average (None = the raw weights).
    #[serde(default)]
    pub ema: Option<f64>,
    /// Weight of a loss on the tool position the predicted joints reach,
    /// added to the joint loss (0 = off).
    #[serde(default)]
    pub position_loss: f64,
    /// Worker threads for the data-parallel gradient computation (each
    /// batch is split into this many contiguous parts whose gradients are
    /// summed in a fixed order). `0` means the number of available cores.
    /// The same seed and the same thread count give bit-identical weights.
    pub threads: usize,
    pub device: TrainDevice,
}

fn yes() -> bool {
    true
}

fn spec_eps() -> Vec<f64> {
    vec![0.2]
}

/// Default epochs, batch, patience, min delta and validation fraction (SPEC 3).
pub const DEFAULT_EPOCHS: usize = 170;
pub const DEFAULT_BATCH: usize = 450;
pub const DEFAULT_PATIENCE: usize = 10;
pub const DEFAULT_MIN_DELTA: f64 = 0.0005;
pub const DEFAULT_VAL_FRACTION: f64 = 0.1;
/// The `nik` protocol's perturbation widths, rows split evenly between them.
pub const NIK_FRESH_EPS: [f64; 4] = [0.2, 0.02, 0.02, 0.02];
/// The `nik` protocol's weight of the position loss.
pub const NIK_POSITION_LOSS: f64 = 100.0;
/// Most weights a network may have (80 MB of f32 per copy).
pub const MAX_WEIGHTS: usize = 20_000_000;
/// The output mode of a `nik` pose network unless one is asked for:
/// scaled. Measured on UR5 (200,000 targets x 5 rows, nik's recipe):
/// residual outputs missed the derived paths by 1.2-1.9 mm and 0.45-0.63°
/// mean, scaled ones by 0.35-0.72 mm and 0.09-0.19° in one pass, and they
/// keep converging over further passes instead of stalling near 1 mm
/// (docs/BENCHMARKS.md).
pub const POSE_OUTPUT_MODE: OutputMode = OutputMode::Scaled;
/// Every protocol but `seed`, SGD only: the gradient's global L2 norm is
/// clipped to this before each step (Keras's `global_clipnorm`). nik's
/// one-cycle schedule peaks at 10x Keras's SGD rate (0.1), where plain SGD
/// (no momentum, no per-weight scaling) steps out of the loss's basin when
/// one batch's gradient is large: without the clip, 23 of the 48 SGD runs
/// of the published nik-protocol grid ended with a non-finite loss, and a
/// 3-epoch run diverges in its first epoch (tests/train.rs). With it the
/// peak rate stays and only the rare large step is shortened; it tracked
/// better than lowering the peak to Keras's rate on 3 of 4 configurations
/// (docs/study/sgd-clip-choice). Adaptive optimizers scale their steps
/// themselves and are not clipped; the `seed` protocol is Keras's SGD,
/// which has no clip by default.
pub const SGD_CLIP_NORM: f64 = 1.0;
/// The seed's hidden layers.
pub const DEFAULT_HIDDEN: [usize; 3] = [128, 128, 64];

impl Default for TrainConfig {
    /// [`TrainConfig::nik`].
    fn default() -> Self {
        TrainConfig::nik()
    }
}

impl TrainConfig {
    /// The defaults of `protocol`.
    pub fn for_protocol(protocol: Protocol) -> TrainConfig {
        match protocol {
            Protocol::Seed => TrainConfig::seed(),
            Protocol::Nik => TrainConfig::nik(),
        }
    }

    /// The defaults of `protocol` for a dataset of `target`s: under `nik`
    /// a pose network's output mode is [`POSE_OUTPUT_MODE`].
    pub fn for_target(protocol: Protocol, target: nik_infer::Target) -> TrainConfig {
        let cfg = TrainConfig::for_protocol(protocol);
        match (protocol, target) {
            (Protocol::Nik, nik_infer::Target::Pose) => TrainConfig {
                output_mode: POSE_OUTPUT_MODE,
                ..cfg
            },
            _ => cfg,
        }
    }

    /// SPEC 3.1's `seed` protocol: Keras's constant default rate, absolute
    /// outputs, SPEC 3 early stopping.
    pub fn seed() -> TrainConfig {
        TrainConfig {
            protocol: Protocol::Seed,
            schedule: Schedule::Constant,
            output_mode: OutputMode::Absolute,
            ..TrainConfig::spec3()
        }
    }

    /// SPEC 3.1's `nik` protocol: nik's measured recipe (docs/BENCHMARKS.md,
    /// "nik's recipe"). Rows drawn fresh from the forward kinematics every
    /// epoch, three quarters of them with small perturbations (eps 0.02,
    /// the steps a tracking arm takes) and a quarter with SPEC 2's 0.2; a
    /// loss on the reached tool position (weight 100) beside the joint
    /// loss; one-cycle over the whole budget with no early stop.
    pub fn nik() -> TrainConfig {
        TrainConfig {
            schedule: Schedule::OneCycle,
            early_stopping: false,
            rows: TrainRows::Fresh,
            fresh_eps: NIK_FRESH_EPS.to_vec(),
            position_loss: NIK_POSITION_LOSS,
            ..TrainConfig::spec3()
        }
    }

    /// SPEC 3 as the CLI had it before the protocols: plateau schedule,
    /// residual outputs, SPEC 3 early stopping, the dataset's rows.
    pub fn spec3() -> TrainConfig {
        TrainConfig {
            protocol: Protocol::Nik,
            optimizer: OptimizerKind::Adam,
            activation: Activation::Swish,
            loss: LossKind::Mse,
            lr: None,
            schedule: Schedule::ReduceOnPlateau,
            epochs: DEFAULT_EPOCHS,
            batch: DEFAULT_BATCH,
            patience: DEFAULT_PATIENCE,
            min_delta: DEFAULT_MIN_DELTA,
            val_fraction: DEFAULT_VAL_FRACTION,
            seed: 0,
            hidden: DEFAULT_HIDDEN.to_vec(),
            output_mode: OutputMode::Residual,
            early_stopping: true,
            rows: TrainRows::Dataset,
            fresh_rows: None,
            fresh_eps: spec_eps(),
            ema: None,
            position_loss: 0.0,
            threads: 0,
            device: TrainDevice::Cpu,
        }
    }
}

impl TrainConfig {
    /// Checks the values that need no data: counts at least 1, a
    /// validation fraction in (0, 1), finite non-negative min delta,
    /// finite positive learning rate, non-empty hidden layers.
    pub fn validate(&self) -> Result<(), TrainError> {
        let bad = |field: &'static str, value: String, reason: &str| {
            Err(TrainError::Config {
                field,
                value,
                reason: reason.to_string(),
            })
        };
        if self.epochs == 0 {
            return bad("epochs", "0".into(), "must be at least 1");
        }
        if self.batch == 0 {
            return bad("batch", "0".into(), "must be at least 1");
        }
        if !(self.val_fraction > 0.0 && self.val_fraction < 1.0) {
            return bad(
                "val_fraction",
                self.val_fraction.to_string(),
                "must lie strictly between 0 and 1",
            );
        }
        if !(self.min_delta.is_finite() && self.min_delta >= 0.0) {
            return bad(
                "min_delta",
                self.min_delta.to_string(),
                "must be finite and >= 0",
            );
        }
        if let Some(lr) = self.lr
            && !(lr.is_finite() && lr > 0.0)
        {
            return bad("lr", lr.to_string(), "must be finite and > 0");
        }
        if self.hidden.is_empty() || self.hidden.contains(&0) {
            return bad(
                "hidden",
                format!("{:?}", self.hidden),
                "needs at least one layer, each at least 1 wide",
            );
        }
        if !(self.position_loss.is_finite() && self.position_loss >= 0.0) {
            return bad(
                "position_loss",
                self.position_loss.to_string(),
                "must be finite and >= 0",
            );
        }
        if self.fresh_rows == Some(0) {
            return bad("fresh_rows", "0".into(), "must be at least 1");
        }
        if self.fresh_eps.is_empty()
            || self
                .fresh_eps
                .iter()
                .any(|e| !(e.is_finite() && *e >= 0.0 && *e <= 2.0 * std::f64::consts::PI))
        {
            return bad(
                "fresh_eps",
                format!("{:?}", self.fresh_eps),
                "needs at least one width, each finite in [0, 2 pi] rad",
            );
        }
        if let Some(d) = self.ema
            && !(d.is_finite() && (0.0..1.0).contains(&d))
        {
            return bad("ema", d.to_string(), "must be a decay in [0, 1)");
        }
        // A network that cannot be allocated is refused with its size
        // rather than aborting the process (inputs counted as 3 + 7 joints).
        let mut widths = vec![10];
        widths.extend(&self.hidden);
        widths.push(7);
        let weights: u128 = widths
            .windows(2)
            .map(|w| (w[0] as u128 + 1) * w[1] as u128)
            .sum();
        if weights > MAX_WEIGHTS as u128 {
            return bad(
                "hidden",
                format!("{:?}", self.hidden),
                &format!(
                    "has about {weights} weights ({:.1} GB per copy, training keeps several); at most {MAX_WEIGHTS} are supported",
                    weights as f64 * 4.0 / 1e9
                ),
            );
        }
        Ok(())
    }

    /// The global gradient-norm clip this configuration trains with
    /// ([`SGD_CLIP_NORM`]), if any: SGD under every protocol but `seed`.
    pub fn clip_norm(&self) -> Option<f64> {
        (self.optimizer == OptimizerKind::Sgd && self.protocol != Protocol::Seed)
            .then_some(SGD_CLIP_NORM)
    }

    /// The learning rate actually used: `lr`, or the optimizer's Keras default.
    pub fn resolved_lr(&self) -> f64 {
        self.lr.unwrap_or_else(|| self.optimizer.default_lr())
    }

    /// The model file's record of a run of this configuration that used
    /// `lr` and `threads`, on `train_rows` training rows per epoch and
    /// `val_rows` validation rows.
    pub fn record(
        &self,
        lr: f64,
        threads: usize,
        train_rows: usize,
        val_rows: usize,
    ) -> TrainingRecord {
        // Destructured in full so that a new setting cannot be left out of
        // the record (`lr` and `threads` are the resolved values instead).
        let TrainConfig {
            protocol,
            optimizer,
            activation,
            loss,
            lr: _,
            schedule,
            epochs,
            batch,
            patience,
            min_delta,
            val_fraction,
            seed,
            hidden,
            output_mode,
            early_stopping,
            rows,
            fresh_rows,
            fresh_eps,
            ema,
            position_loss,
            threads: _,
            device,
        } = self.clone();
        TrainingRecord {
            activation,
            batch,
            device,
            early_stopping,
            ema,
            epochs,
            fresh_eps,
            fresh_rows,
            hidden,
            loss,
            lr,
            min_delta,
            optimizer,
            output_mode,
            patience,
            position_loss,
            protocol,
            rows,
            schedule,
            seed,
            threads,
            train_rows,
            val_fraction,
            val_rows,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_match_serde() {
        for o in OptimizerKind::ALL {
            assert_eq!(o.to_string().parse::<OptimizerKind>().unwrap(), o);
            assert_eq!(serde_json::to_value(o).unwrap(), o.name());
        }
        for l in LossKind::ALL {
            assert_eq!(l.to_string().parse::<LossKind>().unwrap(), l);
            assert_eq!(serde_json::to_value(l).unwrap(), l.name());
        }
        for s in Schedule::ALL {
            assert_eq!(s.to_string().parse::<Schedule>().unwrap(), s);
            assert_eq!(serde_json::to_value(s).unwrap(), s.name());
        }
        assert_eq!(
            " NAdam ".parse::<OptimizerKind>().unwrap(),
            OptimizerKind::Nadam
        );
        assert_eq!("log_cosh".parse::<LossKind>().unwrap(), LossKind::LogCosh);
        assert_eq!("one-cycle".parse::<Schedule>().unwrap(), Schedule::OneCycle);
        assert_eq!(
            "plateau".parse::<Schedule>().unwrap(),
            Schedule::ReduceOnPlateau
        );
    }

    #[test]
    fn bad_names_list_the_choices() {
        let e = "adamw".parse::<OptimizerKind>().unwrap_err();
        assert_eq!(e.got, "adamw");
        assert_eq!(e.expected, "sgd, rmsprop, adam, nadam");
        let e = "logcosh".parse::<LossKind>().unwrap_err();
        assert!(e.to_string().contains("log_cosh"), "{e}");
        assert!("cyclic".parse::<Schedule>().is_err());
    }

    #[test]
    fn keras_default_rates_and_spec_defaults() {
        assert_eq!(OptimizerKind::Sgd.default_lr(), 0.01);
        for o in [
            OptimizerKind::Rmsprop,
            OptimizerKind::Adam,
            OptimizerKind::Nadam,
        ] {
            assert_eq!(o.default_lr(), 0.001);
        }
        let c = TrainConfig::default();
        assert_eq!((c.epochs, c.batch, c.patience), (170, 450, 10));
        assert_eq!((c.min_delta, c.val_fraction), (0.0005, 0.1));
        assert_eq!(c.hidden, vec![128, 128, 64]);
        assert_eq!(c.resolved_lr(), 0.001);
        let back: TrainConfig = serde_json::from_value(serde_json::to_value(&c).unwrap()).unwrap();
        assert_eq!(back, c);
    }
}
