//! The one error type of the crate.

use std::path::PathBuf;

/// Why a search, merge, report or script could not be done. Messages name
/// the file, field or value concerned.
#[derive(Debug, thiserror::Error)]
pub enum SearchError {
    /// A [`crate::SearchSpec`] field that cannot describe a search.
    #[error("search spec: `{field}`: {message}")]
    Spec { field: String, message: String },
    /// A `search.json` whose field cannot describe a search of this
    /// runner: an unknown name, an empty list, settings of another kind.
    #[error("{}: `{field}`: {message}", file.display())]
    SpecFile {
        file: PathBuf,
        field: String,
        message: String,
    },
    /// A `--shard I/N` text or `(i, n)` pair that names no shard.
    #[error("shard {text:?}: {message}")]
    Shard { text: String, message: String },
    /// The directory holds a search that differs in a field that changes
    /// the result of a run.
    #[error(
        "{}: the search recorded there has `{field}` = {recorded}, this one has {now}; \
         use another directory, or the recorded value",
        file.display()
    )]
    SpecMismatch {
        file: PathBuf,
        field: String,
        recorded: String,
        now: String,
    },
    /// `jobs` was 0.
    #[error("jobs = 0: at least one concurrent run is needed")]
    Jobs,
    /// The runner's path names cannot be CSV column prefixes, or disagree
    /// with a table already in the directory.
    #[error("{}: {message}", file.display())]
    Paths { file: PathBuf, message: String },
    /// A results or failures file whose content is not a table of this crate.
    #[error("{}: line {line}: {message}", file.display())]
    Parse {
        file: PathBuf,
        line: usize,
        message: String,
    },
    /// The same run key with different values in two tables.
    #[error("{0}")]
    Conflict(Box<Conflict>),
    /// Nothing to merge or report.
    #[error("{}: {message}", file.display())]
    Empty { file: PathBuf, message: String },
    /// `search.json` did not parse.
    #[error("{}: {message}", file.display())]
    Json { file: PathBuf, message: String },
    /// Reading or appending to a file failed.
    #[error("file {}", file.display())]
    Io {
        file: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// An output path refused by nik-fs, or a whole file it did not write
    /// (its message names the file and what it is, or the I/O error as its
    /// source).
    #[error(transparent)]
    Fs(#[from] nik_fs::FsError),
    /// A heat map could not be drawn.
    #[error(transparent)]
    Plot(#[from] nik_plot::PlotError),
    /// Arguments or options that cannot go into a Slurm script.
    #[error("slurm script: {0}")]
    Slurm(String),
}

/// Two rows of one run that disagree (see [`crate::merge`]).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error(
    "key {key}: `{column}` is {first_value} in {} but {second_value} in {}",
    first.display(),
    second.display()
)]
pub struct Conflict {
    pub key: String,
    pub column: String,
    pub first: PathBuf,
    pub first_value: String,
    pub second: PathBuf,
    pub second_value: String,
}

pub(crate) fn io_err(file: impl Into<PathBuf>) -> impl FnOnce(std::io::Error) -> SearchError {
    let file = file.into();
    move |source| SearchError::Io { file, source }
}
