//! Training as the commands run it (`nik train`, `nik demo`, `nik
//! search`): the training flags, a progress bar over the epochs, and the
//! files written beside a model.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use clap::Args;
use nik_infer::{Activation, OutputMode};
use nik_plot::Series;
use nik_train::{
    EpochRecord, LossKind, OptimizerKind, Protocol, Schedule, TrainConfig, TrainOutcome, TrainRows,
};
use tracing::info;

/// The training settings shared by `nik train`, `nik demo` and `nik
/// search` (everything but the optimizer, activation, loss and seed, which
/// a search varies). Unset values are the protocol's defaults (SPEC 3.1).
#[derive(Debug, Clone, Args)]
pub struct TrainSettings {
    /// nik (nik's recipe, the default) or seed (the seed's Keras setup, SPEC 3.1).
    #[arg(long, default_value = "nik")]
    pub protocol: Protocol,
    /// Learning rate (default: the optimizer's Keras default).
    #[arg(long)]
    pub lr: Option<f64>,
    /// constant, one-cycle, cosine or plateau (default: the protocol's).
    #[arg(long)]
    pub schedule: Option<Schedule>,
    /// Most epochs (default: the protocol's, 170).
    #[arg(long)]
    pub epochs: Option<usize>,
    /// Rows per batch (default: the protocol's, 450).
    #[arg(long)]
    pub batch: Option<usize>,
    /// Early stopping patience in epochs (validation joint MAE, SPEC 3; default 10).
    #[arg(long)]
    pub patience: Option<usize>,
    /// Early stopping min delta in rad (SPEC 3; default 0.0005).
    #[arg(long)]
    pub min_delta: Option<f64>,
    /// Hidden layer widths, comma-separated (default 128,128,64).
    #[arg(long, value_delimiter = ',')]
    pub hidden: Option<Vec<usize>>,
    /// residual (predict q - q_in), absolute, or scaled (pose networks:
    /// q - q_in in units of the tool's error; default: the protocol's, and
    /// under nik scaled for a pose dataset).
    #[arg(long)]
    pub output_mode: Option<OutputMode>,
    /// true: SPEC 3 early stopping; false: train the whole epoch budget
    /// (default: the protocol's).
    #[arg(long, value_name = "BOOL")]
    pub early_stopping: Option<bool>,
    /// Training rows: dataset (the dataset's training split) or fresh
    /// (drawn from the forward kinematics every epoch; default: the protocol's).
    #[arg(long)]
    pub rows: Option<TrainRows>,
    /// Fresh rows per epoch (default: as many as the dataset's training split).
    #[arg(long, value_name = "N")]
    pub fresh_rows: Option<usize>,
    /// Perturbation widths (rad) of the fresh rows, comma-separated.
    #[arg(long, value_delimiter = ',', value_name = "EPS")]
    pub fresh_eps: Option<Vec<f64>>,
    /// Decay of an exponential moving average of the weights (e.g. 0.999),
    /// validated and exported instead of the raw weights.
    #[arg(long, value_name = "DECAY")]
    pub ema: Option<f64>,
    /// Weight of a loss on the reached tool position, added to the joint loss.
    #[arg(long, value_name = "WEIGHT")]
    pub position_loss: Option<f64>,
}

impl TrainSettings {
    /// [`TrainSettings::config`] for a dataset of `target`s: under nik, a
    /// pose network's output mode is [`nik_train::POSE_OUTPUT_MODE`] unless
    /// one is given.
    pub fn config_for(&self, threads: usize, target: nik_infer::Target) -> TrainConfig {
        self.config_from(TrainConfig::for_target(self.protocol, target), threads)
    }

    /// The protocol's config with every given setting applied.
    pub fn config(&self, threads: usize) -> TrainConfig {
        self.config_from(TrainConfig::for_protocol(self.protocol), threads)
    }

    /// `d` with every given setting applied.
    fn config_from(&self, d: TrainConfig, threads: usize) -> TrainConfig {
        TrainConfig {
            lr: self.lr.or(d.lr),
            schedule: self.schedule.unwrap_or(d.schedule),
            epochs: self.epochs.unwrap_or(d.epochs),
            batch: self.batch.unwrap_or(d.batch),
            patience: self.patience.unwrap_or(d.patience),
            min_delta: self.min_delta.unwrap_or(d.min_delta),
            hidden: self.hidden.clone().unwrap_or_else(|| d.hidden.clone()),
            output_mode: self.output_mode.unwrap_or(d.output_mode),
            early_stopping: self.early_stopping.unwrap_or(d.early_stopping),
            rows: self.rows.unwrap_or(d.rows),
            fresh_rows: self.fresh_rows.or(d.fresh_rows),
            fresh_eps: self
                .fresh_eps
                .clone()
                .unwrap_or_else(|| d.fresh_eps.clone()),
            ema: self.ema.or(d.ema),
            position_loss: self.position_loss.unwrap_or(d.position_loss),
            threads,
            ..d
        }
    }
}

/// Training options of one run (`nik train`, `nik demo`).
#[derive(Debug, Clone, Args)]
pub struct TrainOptions {
    /// sgd, rmsprop, adam or nadam.
    #[arg(long, default_value = "adam")]
    pub optimizer: OptimizerKind,
    /// relu, tanh, swish or sigmoid (hidden layers).
    #[arg(long, default_value = "swish")]
    pub activation: Activation,
    /// mse, mae, huber or log_cosh.
    #[arg(long, default_value = "mse")]
    pub loss: LossKind,
    /// Seed of the initialisation, split and shuffles.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    #[command(flatten)]
    pub settings: TrainSettings,
}

impl TrainOptions {
    pub fn config(&self, threads: usize) -> TrainConfig {
        self.config_for(threads, nik_infer::Target::Position)
    }

    /// The config for a dataset of `target`s ([`TrainSettings::config_for`]).
    pub fn config_for(&self, threads: usize, target: nik_infer::Target) -> TrainConfig {
        TrainConfig {
            optimizer: self.optimizer,
            activation: self.activation,
            loss: self.loss,
            seed: self.seed,
            ..self.settings.config_for(threads, target)
        }
    }
}

/// Trains with a progress bar showing each epoch's losses and validation error.
pub fn train_with_progress(
    robot: &nik_kinematics::Robot,
    data: &nik_data::Dataset,
    cfg: &TrainConfig,
    quiet: bool,
) -> Result<TrainOutcome> {
    let bar = crate::progress::bar(quiet, cfg.epochs as u64, "training");
    let mut on_epoch = |r: &EpochRecord| {
        bar.set_position(r.epoch as u64);
        bar.set_message(format!(
            "epoch {} loss {:.3e} val {:.3e} val joint MAE {:.5} rad",
            r.epoch, r.train_loss, r.val_loss, r.val_mae_rad
        ));
    };
    let outcome = nik_train::train(robot, data, cfg, &mut on_epoch).map_err(with_hint)?;
    bar.finish_and_clear();
    info!(
        "trained {} epochs in {:.1} s; best epoch {} ({})",
        outcome.history.len(),
        outcome.seconds,
        outcome.best_epoch,
        if outcome.stopped_early {
            "stopped early"
        } else {
            "all epochs"
        }
    );
    Ok(outcome)
}

/// A training error as the CLI reports it: the library's words, then how
/// to get past it with nik's commands where there is a way.
fn with_hint(e: nik_train::TrainError) -> anyhow::Error {
    let hint = match &e {
        nik_train::TrainError::NeedsPose { .. } => Some(
            "make a pose dataset with `nik dataset ROBOT --pose`, or choose another --output-mode",
        ),
        _ => None,
    };
    match hint {
        Some(hint) => anyhow::anyhow!("training failed: {e}; {hint}"),
        None => anyhow::Error::new(e).context("training failed"),
    }
}

/// Learns the model's cold-start table (`rows` rows, from `seed`) with a
/// progress line per growth round, and stores it in the model.
pub fn grow_cold_start(
    model: &mut nik_infer::Model,
    robot: &nik_kinematics::Robot,
    rows: usize,
    seed: u64,
    quiet: bool,
) -> Result<()> {
    let spinner = crate::progress::spinner(quiet, "learning the cold-start table");
    let cfg = nik_train::TableConfig::for_rows(rows, seed);
    let started = std::time::Instant::now();
    let success = nik_train::add_cold_start(model, robot, &cfg, &mut |have, failed| {
        spinner.set_message(format!(
            "cold-start table: {have} of {rows} rows, {failed} of {} probe poses unsolved",
            cfg.probes_per_round
        ));
    })
    .context("cannot learn the cold-start table (--cold-start-rows)")?;
    spinner.finish_and_clear();
    info!(
        "cold-start table: {rows} rows in {:.1} s; its candidates solve {:.2} % of {} held-out poses \
         (the rest go to the restarts)",
        started.elapsed().as_secs_f64(),
        100.0 * success,
        cfg.held_out
    );
    Ok(())
}

/// The file stem beside `model` for companion files: `dir/name` of `dir/name.nikm`.
fn companion(model: &Path, suffix: &str) -> PathBuf {
    let stem = model
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "model".into());
    model.with_file_name(format!("{stem}{suffix}"))
}

/// The files [`save_outcome`] writes for the model file `model`: the
/// model, `<name>-history.csv`, `<name>-training.png` and `.svg`.
pub fn outcome_paths(model: &Path) -> [PathBuf; 4] {
    [
        model.to_path_buf(),
        companion(model, "-history.csv"),
        companion(model, "-training.png"),
        companion(model, "-training.svg"),
    ]
}

/// Stages the model, its history CSV and its training-curve pictures
/// ([`outcome_paths`]) into `set`: the caller's commit writes them all, and
/// if any of them fails, none is written.
pub fn save_outcome(
    set: &mut nik_fs::OutputSet,
    outcome: &TrainOutcome,
    model_path: &Path,
) -> Result<Vec<PathBuf>> {
    outcome
        .model
        .save_into(set, model_path)
        .with_context(|| format!("cannot write model {}", model_path.display()))?;
    let history = companion(model_path, "-history.csv");
    set.stage(
        &history,
        nik_train::history_csv(&outcome.history).as_bytes(),
    )?;
    let dir = model_path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let stem = companion(model_path, "-training")
        .file_name()
        .unwrap()
        .to_string_lossy()
        .into_owned();
    let h = &outcome.history;
    let series =
        |f: fn(&EpochRecord) -> f64| h.iter().map(|r| (r.epoch as f64, f(r))).collect::<Vec<_>>();
    let panels = vec![
        (
            "loss (log)".to_string(),
            vec![
                Series::new("train", series(|r| r.train_loss)),
                Series::new("validation", series(|r| r.val_loss)),
            ],
            true,
        ),
        (
            "val joint MAE [rad] (log)".to_string(),
            vec![Series::new("validation", series(|r| r.val_mae_rad))],
            true,
        ),
        (
            "learning rate".to_string(),
            vec![Series::new("lr", series(|r| r.lr))],
            false,
        ),
    ];
    let title = format!(
        "training {} (best epoch {})",
        model_path.file_name().unwrap_or_default().to_string_lossy(),
        outcome.best_epoch
    );
    let pics = nik_plot::line_panels_into(set, &panels, &title, "epoch", dir, &stem)?;
    Ok(vec![model_path.to_path_buf(), history, pics.png, pics.svg])
}
