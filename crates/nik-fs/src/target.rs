//! What an output path names: where the new file goes, whether it replaces
//! something, and which file an input is.

use std::fs::{self, Metadata};
use std::io;
use std::path::{Path, PathBuf};

use crate::error::{FsError, io_err};

/// Identity of an existing file: device and inode where the platform has
/// them (so hard links and symbolic links to an input are recognised),
/// else the canonical path.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) enum FileId {
    #[cfg(unix)]
    Inode { dev: u64, ino: u64 },
    #[cfg_attr(unix, allow(dead_code))]
    Canonical(PathBuf),
}

impl FileId {
    /// The identity of what `path` names after following symbolic links;
    /// `None` if nothing is there.
    pub(crate) fn of(path: &Path) -> Result<Option<FileId>, FsError> {
        match fs::metadata(path) {
            Ok(meta) => Ok(Some(FileId::from_meta(path, &meta)?)),
            Err(e) if e.kind() == io::ErrorKind::NotFound => Ok(None),
            Err(e) => Err(io_err("inspect", path)(e)),
        }
    }

    #[cfg(unix)]
    fn from_meta(_path: &Path, meta: &Metadata) -> Result<FileId, FsError> {
        use std::os::unix::fs::MetadataExt;
        Ok(FileId::Inode {
            dev: meta.dev(),
            ino: meta.ino(),
        })
    }

    #[cfg(not(unix))]
    fn from_meta(path: &Path, _meta: &Metadata) -> Result<FileId, FsError> {
        fs::canonicalize(path)
            .map(FileId::Canonical)
            .map_err(io_err("resolve", path))
    }
}

/// An output path, checked and resolved.
#[derive(Debug, Clone)]
pub(crate) struct Target {
    /// The path as the caller gave it (for messages).
    pub(crate) given: PathBuf,
    /// Where the new file is renamed to: `given`, or the file a symbolic
    /// link points to.
    pub(crate) real: PathBuf,
    /// The directory of `real` (`.` for a bare file name).
    pub(crate) dir: PathBuf,
    /// `real` with its directory canonicalised: two targets are the same
    /// file exactly when their keys are equal.
    pub(crate) key: PathBuf,
    /// The identity of the regular file there now, if any.
    pub(crate) existing: Option<FileId>,
}

/// What `meta` is, for "it is {kind}, not a regular file".
pub(crate) fn describe(meta: &Metadata) -> &'static str {
    let ft = meta.file_type();
    if ft.is_dir() {
        return "a directory";
    }
    if ft.is_symlink() {
        return "a symbolic link";
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if ft.is_fifo() {
            return "a FIFO (named pipe)";
        }
        if ft.is_char_device() {
            return "a character device";
        }
        if ft.is_block_device() {
            return "a block device";
        }
        if ft.is_socket() {
            return "a socket";
        }
    }
    "not a regular file"
}

fn dir_of(path: &Path) -> PathBuf {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// Checks `path` as an output and resolves it.
///
/// * Nothing there: the new file goes to `path` (its directory must exist
///   when the file is staged; that error comes from creating the file).
/// * A regular file: it is replaced.
/// * A symbolic link: followed, deliberately — the file it points to is
///   replaced and the link stays (a dangling link is refused, so nik never
///   creates a file somewhere the user did not name).
/// * Anything else (directory, FIFO, device, socket): refused.
pub(crate) fn resolve(path: &Path) -> Result<Target, FsError> {
    if path.file_name().is_none() {
        return Err(FsError::NoFileName {
            path: path.to_path_buf(),
        });
    }
    let link = match fs::symlink_metadata(path) {
        Ok(meta) => Some(meta),
        Err(e) if e.kind() == io::ErrorKind::NotFound => None,
        Err(e) => return Err(io_err("inspect", path)(e)),
    };
    let (real, existing) = match link {
        None => (path.to_path_buf(), None),
        Some(meta) if meta.file_type().is_symlink() => match fs::canonicalize(path) {
            Ok(real) => {
                let meta = fs::metadata(&real).map_err(io_err("inspect", &real))?;
                check_regular(path, &meta)?;
                let id = FileId::from_meta(&real, &meta)?;
                (real, Some(id))
            }
            Err(e) if e.kind() == io::ErrorKind::NotFound => {
                let target = fs::read_link(path).unwrap_or_default();
                return Err(FsError::DanglingLink {
                    path: path.to_path_buf(),
                    target,
                });
            }
            Err(e) => return Err(io_err("follow the symbolic link", path)(e)),
        },
        Some(meta) => {
            check_regular(path, &meta)?;
            (path.to_path_buf(), Some(FileId::from_meta(path, &meta)?))
        }
    };
    let dir = dir_of(&real);
    let name = real.file_name().expect("checked above, or canonical");
    let key = match fs::canonicalize(&dir) {
        Ok(d) => d.join(name),
        // The directory is missing: creating the file will say so; until
        // then the path as given is the best key there is.
        Err(_) => std::path::absolute(&real).unwrap_or_else(|_| real.clone()),
    };
    Ok(Target {
        given: path.to_path_buf(),
        real,
        dir,
        key,
        existing,
    })
}

fn check_regular(path: &Path, meta: &Metadata) -> Result<(), FsError> {
    if meta.file_type().is_file() {
        Ok(())
    } else {
        Err(FsError::NotRegular {
            path: path.to_path_buf(),
            kind: describe(meta),
        })
    }
}
