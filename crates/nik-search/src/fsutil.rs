//! File writing that survives a kill at any moment: whole files through
//! nik-fs (a temporary name, fsync and a rename), tables through
//! single-write appends.

use std::fs::{File, OpenOptions};
use std::io::{Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

use crate::error::{SearchError, io_err};

/// Writes `file` whole through nik-fs: a temporary file in the same
/// directory, fsynced, renamed over `file`, the directory fsynced, so
/// readers see the old or the new content; a path that is not a regular
/// file is refused.
pub(crate) fn write_atomic(file: &Path, bytes: &[u8]) -> Result<(), SearchError> {
    Ok(nik_fs::write(file, bytes)?)
}

/// Creates `file` with `bytes` unless it exists; `Ok(false)` if it did
/// (nik-fs's [`nik_fs::create_new`]: a hard link of the complete file, so
/// two processes never both create it and a reader never sees it half
/// written).
pub(crate) fn create_new_atomic(file: &Path, bytes: &[u8]) -> Result<bool, SearchError> {
    Ok(nik_fs::create_new(file, bytes)?)
}

/// Reads `file`, `None` if it does not exist.
pub(crate) fn read_optional(file: &Path) -> Result<Option<Vec<u8>>, SearchError> {
    match std::fs::read(file) {
        Ok(b) => Ok(Some(b)),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
        Err(e) => Err(io_err(file)(e)),
    }
}

/// The complete lines of `bytes`: everything up to and including the last
/// `\n`. A kill during an append can leave only a partial last line, which
/// has no `\n` yet.
pub(crate) fn complete_prefix(bytes: &[u8]) -> &[u8] {
    match bytes.iter().rposition(|&b| b == b'\n') {
        Some(p) => &bytes[..=p],
        None => &[],
    }
}

/// An append-only line file (one CSV table). Each line goes out in a
/// single `write_all` of the complete line, followed by `sync_data`: a kill
/// at any moment loses no line already appended and leaves at most one
/// partial last line, which the next [`Appender::open`] cuts off and every
/// reader ignores.
pub(crate) struct Appender {
    file: File,
    path: PathBuf,
}

impl Appender {
    /// Opens (creating) `path`, cuts off a partial last line, writes
    /// `header` (a line without `\n`) if the file has none, and checks it
    /// against the header there otherwise.
    pub(crate) fn open(path: &Path, header: &str) -> Result<Appender, SearchError> {
        // Appending never replaces the file, but a FIFO or device there
        // would block or swallow the results: refuse it like nik-fs does.
        nik_fs::check_output(path, &[])?;
        let mut file = OpenOptions::new()
            .read(true)
            .append(true)
            .create(true)
            .open(path)
            .map_err(io_err(path))?;
        let mut bytes = Vec::new();
        file.read_to_end(&mut bytes).map_err(io_err(path))?;
        let keep = complete_prefix(&bytes).len();
        if keep < bytes.len() {
            tracing::warn!(file = %path.display(), dropped = bytes.len() - keep, "cutting off a partial last line (an interrupted append)");
            file.set_len(keep as u64).map_err(io_err(path))?;
            file.seek(SeekFrom::End(0)).map_err(io_err(path))?;
            file.sync_data().map_err(io_err(path))?;
        }
        let mut app = Appender {
            file,
            path: path.to_path_buf(),
        };
        if keep == 0 {
            app.append(header)?;
        } else {
            let first = bytes[..keep].split(|&b| b == b'\n').next().unwrap_or(&[]);
            let first = String::from_utf8_lossy(first);
            let first = first.trim_end_matches('\r');
            if first != header {
                return Err(SearchError::Parse {
                    file: path.to_path_buf(),
                    line: 1,
                    message: format!(
                        "header {first:?} differs from this search's {header:?} (other paths or another table kind)"
                    ),
                });
            }
        }
        Ok(app)
    }

    /// Appends one line (`line` without its `\n`).
    pub(crate) fn append(&mut self, line: &str) -> Result<(), SearchError> {
        let mut buf = Vec::with_capacity(line.len() + 1);
        buf.extend_from_slice(line.as_bytes());
        buf.push(b'\n');
        self.file.write_all(&buf).map_err(io_err(&self.path))?;
        self.file.sync_data().map_err(io_err(&self.path))
    }
}
