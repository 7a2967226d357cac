//! Training errors.

use std::path::PathBuf;

use nik_infer::{OutputMode, TrainDevice};

/// What went wrong in [`crate::train`] or [`crate::write_history_csv`].
#[derive(Debug, thiserror::Error)]
pub enum TrainError {
    /// The caller stopped the run after this epoch ([`crate::train_until`]).
    #[error("training stopped by the caller after epoch {epoch}")]
    Stopped { epoch: usize },
    #[error("training config: `{field}` = {value} {reason}")]
    Config {
        field: &'static str,
        value: String,
        reason: String,
    },
    /// A device other than the CPU, asked of a build without the Cargo
    /// feature that brings its engine (burn's backend for it).
    #[error(
        "training on `{device}` needs nik-train built with its `{feature}` Cargo feature, \
         which this build lacks"
    )]
    DeviceNotBuilt {
        device: TrainDevice,
        feature: &'static str,
    },
    /// An output mode that needs the pose a position dataset lacks.
    #[error(
        "`output_mode` = {mode} needs a pose dataset: this one has no orientation columns \
         (qx, qy, qz, qw), and a {mode} step is measured in the tool's pose error, which a \
         position network's inputs lack"
    )]
    NeedsPose { mode: OutputMode },
    #[error("the dataset has {dataset} joints but robot `{robot_name}` has {robot}")]
    DofMismatch {
        dataset: usize,
        robot: usize,
        robot_name: String,
    },
    #[error("dataset row {row}, column `{column}`: non-finite value {value}")]
    NonFinite {
        row: usize,
        column: String,
        value: f64,
    },
    #[error(
        "{rows} rows are too few for a validation fraction of {val_fraction} \
         ({val_rows} validation rows; both splits must be non-empty)"
    )]
    TooFewRows {
        rows: usize,
        val_fraction: f64,
        val_rows: usize,
    },
    #[error("training diverged: non-finite loss or validation error in epoch {epoch}")]
    Diverged { epoch: usize },
    #[error("forward kinematics of a predicted joint vector failed: {0}")]
    Kinematics(String),
    #[error("drawing fresh training rows failed: {0}")]
    Data(String),
    #[error("could not start the training threads: {0}")]
    ThreadPool(String),
    #[error(transparent)]
    Model(#[from] nik_infer::ModelError),
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
}
