use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use clap::Args;
use nik_infer::{Activation, OutputMode};
use nik_plot::Series;
use nik_train::{EpochRecord, LossKind, OptimizerKind, Schedule, TrainConfig, TrainOutcome};
use tracing::info;

use super::load_robot;

/// Training options shared by `nik train`, `nik search` and `nik demo`.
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
    /// Learning rate (default: the optimizer's Keras default).
    #[arg(long)]
    pub lr: Option<f64>,
    /// constant (the seed's), one-cycle, cosine or plateau.
    #[arg(long)]
    pub schedule: Option<Schedule>,
    /// Most epochs.
    #[arg(long, default_value_t = TrainConfig::default().epochs)]
    pub epochs: usize,
    /// Rows per batch.
    #[arg(long, default_value_t = TrainConfig::default().batch)]
    pub batch: usize,
    /// Early stopping patience in epochs (validation joint MAE, SPEC 3).
    #[arg(long, default_value_t = TrainConfig::default().patience)]
    pub patience: usize,
    /// Seed of the initialisation, split and shuffles.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Hidden layer widths, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "128,128,64")]
    pub hidden: Vec<usize>,
    /// residual (predict q - q_in) or absolute.
    #[arg(long)]
    pub output_mode: Option<OutputMode>,
}

impl TrainOptions {
    pub fn config(&self, threads: usize) -> TrainConfig {
        let d = TrainConfig::default();
        TrainConfig {
            optimizer: self.optimizer,
            activation: self.activation,
            loss: self.loss,
            lr: self.lr,
            schedule: self.schedule.unwrap_or(d.schedule),
            epochs: self.epochs,
            batch: self.batch,
            patience: self.patience,
            seed: self.seed,
            hidden: self.hidden.clone(),
            output_mode: self.output_mode.unwrap_or(d.output_mode),
            threads,
            ..d
        }
    }
}

#[derive(Debug, Args)]
pub struct TrainArgs {
    /// Preset name or TOML robot file.
    robot: String,
    /// Training data (.parquet or .csv, from `nik dataset`).
    #[arg(long, value_name = "FILE")]
    data: PathBuf,
    /// Model file to write (e.g. sim.nikm); history CSV and training-curve
    /// pictures are written beside it.
    #[arg(long, value_name = "MODEL")]
    out: PathBuf,
    #[command(flatten)]
    options: TrainOptions,
}

pub fn run(args: TrainArgs, threads: usize, quiet: bool) -> Result<()> {
    let robot = load_robot(&args.robot)?;
    let data = nik_data::read(&args.data)
        .with_context(|| format!("cannot read {}", args.data.display()))?;
    let cfg = args.options.config(threads);
    let outcome = train_with_progress(&robot, &data, &cfg, quiet)?;
    save_outcome(&outcome, &args.out)?;
    Ok(())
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
    let outcome = nik_train::train(robot, data, cfg, &mut on_epoch).context("training failed")?;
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

/// The file stem beside `model` for companion files: `dir/name` of `dir/name.nikm`.
fn companion(model: &Path, suffix: &str) -> PathBuf {
    let stem = model
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "model".into());
    model.with_file_name(format!("{stem}{suffix}"))
}

/// Writes the model, its history CSV and its training-curve pictures.
pub fn save_outcome(outcome: &TrainOutcome, model_path: &Path) -> Result<Vec<PathBuf>> {
    outcome
        .model
        .save(model_path)
        .with_context(|| format!("cannot write model {}", model_path.display()))?;
    let history = companion(model_path, "-history.csv");
    nik_train::write_history_csv(&outcome.history, &history)?;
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
    let pics = nik_plot::line_panels(&panels, &title, "epoch", dir, &stem)?;
    info!(
        "wrote {}, {}, {}",
        model_path.display(),
        history.display(),
        pics.png.display()
    );
    Ok(vec![model_path.to_path_buf(), history, pics.png, pics.svg])
}
