//! File writing that survives a kill at any moment: whole files through a
//! temporary name and a rename, tables through single-write appends.

use std::fs::{File, OpenOptions};
use std::io::{Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

use crate::error::{SearchError, io_err};

fn tmp_name(file: &Path) -> PathBuf {
    let name = file
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    file.with_file_name(format!("{name}.tmp-{}", std::process::id()))
}

fn write_tmp(file: &Path, bytes: &[u8]) -> Result<PathBuf, SearchError> {
    let tmp = tmp_name(file);
    let result = (|| {
        let mut f = File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()
    })();
    if let Err(e) = result {
        let _ = std::fs::remove_file(&tmp);
        return Err(io_err(&tmp)(e));
    }
    Ok(tmp)
}

/// Writes `file` whole: `<name>.tmp-<pid>` in the same directory, synced,
/// then renamed over `file`, so readers see the old or the new content.
pub(crate) fn write_atomic(file: &Path, bytes: &[u8]) -> Result<(), SearchError> {
    let tmp = write_tmp(file, bytes)?;
    std::fs::rename(&tmp, file).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        io_err(file)(e)
    })
}

/// Creates `file` with `bytes` unless it exists; `Ok(false)` if it did.
/// The complete temporary file is hard-linked to the name, which fails
/// when the name is taken, so two processes never both "create" it and a
/// reader never sees it half written. File systems without hard links get
/// a rename, which is atomic but may overwrite a file created meanwhile.
pub(crate) fn create_new_atomic(file: &Path, bytes: &[u8]) -> Result<bool, SearchError> {
    if file.exists() {
        return Ok(false);
    }
    let tmp = write_tmp(file, bytes)?;
    let linked = std::fs::hard_link(&tmp, file);
    let result = match linked {
        Ok(()) => Ok(true),
        Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => Ok(false),
        Err(_) => std::fs::rename(&tmp, file)
            .map(|_| true)
            .map_err(io_err(file)),
    };
    let _ = std::fs::remove_file(&tmp);
    result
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
