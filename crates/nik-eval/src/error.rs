use std::path::PathBuf;

use nik_kinematics::{IkError, Vec3};

/// Why an evaluation step failed.
#[derive(Debug, thiserror::Error)]
pub enum EvalError {
    /// Reading a file failed.
    #[error("cannot {action} {path}")]
    Io {
        action: &'static str,
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// A malformed path file; `line` is 1-based where known.
    #[error("path file {path}{}: {message}", match .line { Some(l) => format!(", line {l}"), None => String::new() })]
    Csv {
        path: PathBuf,
        line: Option<u64>,
        message: String,
    },
    /// A malformed targets file (`nik ik --targets`): `line` is 1-based
    /// (the header is line 1), `column` 1-based with its header `name`
    /// where the problem lies in one column.
    #[error(
        "targets file {path}, line {line}{}: {message}",
        match (.column, .name) {
            (Some(c), Some(n)) => format!(", column {c} (`{n}`)"),
            (Some(c), None) => format!(", column {c}"),
            _ => String::new(),
        }
    )]
    TargetsCsv {
        path: PathBuf,
        line: u64,
        column: Option<usize>,
        name: Option<String>,
        message: String,
    },
    /// A name that is no [`Shape`](crate::Shape) (from `str::parse`, so
    /// that `?` works where an `EvalError` is returned).
    #[error(transparent)]
    UnknownShape(#[from] nik_names::ParseNameError),
    #[error("path `{name}` is not circle, ellipse, star, all or an existing CSV file")]
    UnknownPath { name: String },
    #[error("path `{name}` has no points")]
    EmptyPath { name: String },
    #[error(
        "failure tolerance {value:?} m: must be a finite number > 0 (an answer missing its point by more is a failure)"
    )]
    Tolerance { value: f64 },
    #[error("path `{path}` point {index} {point:?} is not finite or implausibly far (over 10 km)")]
    NonFinitePoint {
        path: String,
        index: usize,
        point: Vec3,
    },
    #[error(
        "solver `{solver}` answers for {solver_dof} joints but robot `{robot}` has {robot_dof}"
    )]
    DofMismatch {
        solver: String,
        solver_dof: usize,
        robot: String,
        robot_dof: usize,
    },
    /// No exact joint solution for the first point of a path.
    #[error("robot `{robot}` cannot start at {point:?}: {reason}")]
    StartUnreachable {
        robot: String,
        point: Vec3,
        reason: String,
    },
    /// No automatic path could be derived for an unfamiliar arm.
    #[error(
        "cannot derive a reachable {shape} path for robot `{robot}`: {reason}; \
         give your own path as a CSV file (header x,y,z, metres)"
    )]
    NoAutoPath {
        robot: String,
        shape: String,
        reason: String,
    },
    /// An output refused or not written by nik-fs (its message names the
    /// file and what it is, or the I/O error as its source).
    #[error(transparent)]
    Fs(#[from] nik_fs::FsError),
    #[error(transparent)]
    Kinematics(#[from] IkError),
    #[error("cannot encode metrics as JSON: {0}")]
    Json(#[from] serde_json::Error),
}
