use std::path::{Path, PathBuf};

/// Everything that can go wrong generating, writing or reading a dataset.
///
/// File errors name the file; value errors name the row (or CSV line), the
/// column and the offending value.
#[derive(Debug, thiserror::Error)]
pub enum DataError {
    #[error("dataset config: `{field}` = {value}: {message}")]
    Config {
        field: &'static str,
        value: String,
        message: String,
    },
    #[error("dataset of {rows} rows is too large: {message}")]
    TooLarge { rows: String, message: String },
    #[error("dataset shape: {message}")]
    Shape { message: String },
    #[error("dataset row {row} (0-based), column `{column}`: value {value} is not finite")]
    NonFiniteValue {
        row: usize,
        column: String,
        value: f64,
    },
    /// Reading a dataset file, or writing its content into the staged
    /// file, failed.
    #[error("cannot {action} {path}")]
    Io {
        action: &'static str,
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{path}: unsupported file extension; a dataset file must end in .parquet or .csv")]
    Format { path: PathBuf },
    #[error("{path}: wrong columns: {message}")]
    Columns { path: PathBuf, message: String },
    #[error("{path}: {location}, column `{column}`: value {value} is not finite")]
    NonFinite {
        path: PathBuf,
        location: String,
        column: String,
        value: f64,
    },
    #[error("{path}: the file has no rows (a header only); a dataset needs at least one row")]
    NoRows { path: PathBuf },
    #[error("{path}: row {row} (0-based), column `{column}`: {value:?} is implausible: {message}")]
    Implausible {
        path: PathBuf,
        row: usize,
        column: String,
        value: f64,
        message: String,
    },
    #[error("{path}: row {row} (0-based), column `{column}`: the value is missing (null)")]
    Null {
        path: PathBuf,
        row: usize,
        column: String,
    },
    #[error("{path}: line {line}, column `{column}`: cannot parse `{value}` as a number")]
    Parse {
        path: PathBuf,
        line: u64,
        column: String,
        value: String,
    },
    #[error("{path}: line {line}: {message}")]
    Csv {
        path: PathBuf,
        line: u64,
        message: String,
    },
    #[error("{path}: {message}")]
    Unsupported { path: PathBuf, message: String },
    #[error("{path}: not a valid Parquet dataset: {message}")]
    Corrupt { path: PathBuf, message: String },
    /// An output refused or not written by nik-fs (its message names the
    /// file and what it is, or the I/O error as its source).
    #[error(transparent)]
    Fs(#[from] nik_fs::FsError),
    #[error("forward kinematics: {0}")]
    Kinematics(#[from] nik_kinematics::IkError),
}

pub(crate) fn io_error(action: &'static str, path: &Path, source: std::io::Error) -> DataError {
    DataError::Io {
        action,
        path: path.to_path_buf(),
        source,
    }
}
