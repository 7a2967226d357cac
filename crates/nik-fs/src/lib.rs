//! Output files for nik: every file any nik crate or command writes goes
//! through here, so that no user file is ever lost or damaged.
//!
//! * **Atomic and durable.** A file is written completely under a hidden
//!   temporary name in its own directory, fsynced, renamed over the target
//!   and the directory fsynced: readers (and a crash) see the whole old
//!   file or the whole new one, never a part. The new file keeps the
//!   permissions of the one it replaces.
//! * **Only regular files are replaced.** An output path that is a
//!   directory, FIFO, device node or socket is refused with
//!   [`FsError::NotRegular`], naming the path and what it is (`nik model
//!   export M --onnx /dev/full` leaves `/dev/full` alone).
//! * **Symbolic links are followed, deliberately.** An output path that is
//!   a link to a regular file replaces *the file the link points to* (the
//!   new file is created in that file's directory and renamed over it), and
//!   the link stays a link — like a shell's `>` redirection, and so that a
//!   `latest.nikm -> v3.nikm` link keeps working. A link to a non-file is
//!   refused like the non-file itself, and a dangling link is refused
//!   ([`FsError::DanglingLink`]): nik never creates a file at a place the
//!   user did not name.
//! * **Inputs are never outputs.** An [`OutputSet`] knows the command's
//!   inputs ([`OutputSet::input`]); an output that is the same file
//!   (compared by device and inode, so through any link) is refused with
//!   [`FsError::IsInput`] — `nik train --data X.csv --out X.csv` cannot
//!   overwrite its training data.
//! * **Several outputs commit together.** A command that writes several
//!   files stages them all in one [`OutputSet`] and commits once: if any of
//!   them fails, none is written (see [`OutputSet`] for the exact
//!   guarantee, including what a crash during the commit can leave).
//!
//! [`write`] and [`write_with`] are a one-file set; [`create_new`] creates
//! a file only if the name is free (for claims and markers);
//! [`check_output`] checks a path without writing. Files that grow by
//! appending (nik-search's crash-safe results tables) are not written here,
//! but their paths are checked with [`check_output`] before opening.
//!
//! A crate folds [`FsError`] into its own error enum one way, as
//! `#[error(transparent)] Fs(#[from] nik_fs::FsError)`: the message (the
//! path, what it is or what nik was doing, the I/O error as the source)
//! reaches the user unchanged and `?` converts.
//!
//! This crate depends on nothing of nik and on no other crate but
//! `thiserror`; every nik crate may use it.

mod error;
mod set;
mod target;

use std::fs::{self, File, OpenOptions};
use std::io::Write;
use std::path::Path;

pub use error::FsError;
pub use set::OutputSet;

use error::io_err;

/// Writes `bytes` to `path` atomically and durably (a one-file
/// [`OutputSet`]); refuses what [`check_output`] refuses.
pub fn write(path: impl AsRef<Path>, bytes: &[u8]) -> Result<(), FsError> {
    let mut set = OutputSet::new();
    set.stage(path, bytes)?;
    set.commit().map(|_| ())
}

/// Like [`write`], with the content written by `fill` into the new file
/// (for encoders that take a `File`). Nothing is left behind if `fill`
/// fails.
pub fn write_with<E: From<FsError>>(
    path: impl AsRef<Path>,
    fill: impl FnOnce(&mut File) -> Result<(), E>,
) -> Result<(), E> {
    let mut set = OutputSet::new();
    set.stage_with(path, fill)?;
    set.commit().map(|_| ()).map_err(E::from)
}

/// Checks that `path` may be written as an output: missing, a regular
/// file, or a symbolic link to one, and not one of `inputs`. Writes
/// nothing.
pub fn check_output(path: impl AsRef<Path>, inputs: &[&Path]) -> Result<(), FsError> {
    let mut set = OutputSet::new();
    for i in inputs {
        set.input(i)?;
    }
    set.check(path)
}

/// Creates `path` with `bytes` unless something is there already;
/// `Ok(false)` if a regular file was. The complete, synced temporary file
/// is hard-linked to the name, which fails when the name is taken, so two
/// processes never both create it and no reader sees it half written.
/// File systems without hard links get a rename instead, which is atomic
/// but may replace a file created in the same instant. A name that is
/// taken by a non-file is an error, as for [`write`].
pub fn create_new(path: impl AsRef<Path>, bytes: &[u8]) -> Result<bool, FsError> {
    let path = path.as_ref();
    let target = target::resolve(path)?;
    if target.existing.is_some() {
        return Ok(false);
    }
    let tmp = set::hidden_sibling(&target, "new");
    let written = (|| {
        let mut f = OpenOptions::new().write(true).create_new(true).open(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()
    })();
    if let Err(e) = written {
        let _ = fs::remove_file(&tmp);
        return Err(io_err("write", path)(e));
    }
    let result = match fs::hard_link(&tmp, &target.real) {
        Ok(()) => Ok(true),
        Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => Ok(false),
        Err(_) => fs::rename(&tmp, &target.real)
            .map(|()| true)
            .map_err(io_err("create", path)),
    };
    let _ = fs::remove_file(&tmp);
    if let Ok(true) = result {
        set::sync_dir(&target.dir)?;
    }
    result
}
