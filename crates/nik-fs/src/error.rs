//! The one error type of the crate.

use std::io;
use std::path::PathBuf;

/// Why an output was refused or could not be written. Every message names
/// the path concerned.
#[derive(Debug, thiserror::Error)]
pub enum FsError {
    /// The output path names something that is not a regular file (after
    /// following symbolic links): a directory, a FIFO, a device node, a
    /// socket. nik never replaces one.
    #[error("refusing to write {}: it is {kind}, not a regular file", path.display())]
    NotRegular { path: PathBuf, kind: &'static str },
    /// The output path is a symbolic link to nothing.
    #[error(
        "refusing to write {}: it is a symbolic link to {}, which does not exist",
        path.display(),
        target.display()
    )]
    DanglingLink { path: PathBuf, target: PathBuf },
    /// A directory to write into is something else.
    #[error("cannot write into {}: it is {kind}, not a directory", path.display())]
    NotADirectory { path: PathBuf, kind: &'static str },
    /// The output is (the same file as) one of the command's inputs.
    #[error(
        "refusing to write {}: it is the input {} (an output must not overwrite what the command reads)",
        path.display(),
        input.display()
    )]
    IsInput { path: PathBuf, input: PathBuf },
    /// Two outputs of one [`crate::OutputSet`] name the same file.
    #[error("{} is written twice by the same command", path.display())]
    Duplicate { path: PathBuf },
    /// The path ends in `..`, `/` or nothing: it names no file.
    #[error("{} does not name a file", path.display())]
    NoFileName { path: PathBuf },
    /// The operating system refused (`action` says what nik was doing).
    #[error("cannot {action} {}", path.display())]
    Io {
        action: &'static str,
        path: PathBuf,
        #[source]
        source: io::Error,
    },
}

impl FsError {
    /// The path the error is about.
    pub fn path(&self) -> &std::path::Path {
        match self {
            FsError::NotRegular { path, .. }
            | FsError::NotADirectory { path, .. }
            | FsError::DanglingLink { path, .. }
            | FsError::IsInput { path, .. }
            | FsError::Duplicate { path }
            | FsError::NoFileName { path }
            | FsError::Io { path, .. } => path,
        }
    }

    /// The kind of `std::io::Error` this error converts into.
    pub fn kind(&self) -> io::ErrorKind {
        match self {
            FsError::NotRegular { .. }
            | FsError::NotADirectory { .. }
            | FsError::IsInput { .. }
            | FsError::Duplicate { .. } => io::ErrorKind::AlreadyExists,
            FsError::DanglingLink { .. } => io::ErrorKind::NotFound,
            FsError::NoFileName { .. } => io::ErrorKind::InvalidInput,
            FsError::Io { source, .. } => source.kind(),
        }
    }
}

/// For crates whose errors carry an `std::io::Error`: the message is kept
/// whole, and `get_ref()` / `into_inner()` give the [`FsError`] back.
impl From<FsError> for io::Error {
    fn from(e: FsError) -> io::Error {
        io::Error::new(e.kind(), e)
    }
}

pub(crate) fn io_err(
    action: &'static str,
    path: &std::path::Path,
) -> impl FnOnce(io::Error) -> FsError {
    let path = path.to_path_buf();
    move |source| FsError::Io {
        action,
        path,
        source,
    }
}
