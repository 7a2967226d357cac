//! Writing a file so that readers see either the old one or the whole new one.

use std::fs::File;
use std::path::{Path, PathBuf};

use crate::DataError;

/// Removes the temporary file unless the write was committed.
struct TempGuard(Option<PathBuf>);

impl Drop for TempGuard {
    fn drop(&mut self) {
        if let Some(p) = self.0.take() {
            let _ = std::fs::remove_file(p);
        }
    }
}

pub(crate) fn io_error(action: &'static str, path: &Path, source: std::io::Error) -> DataError {
    DataError::Io {
        action,
        path: path.to_path_buf(),
        source,
    }
}

/// Writes `<name>.tmp-<pid>` next to `path` with `fill`, then renames it over
/// `path`; on any failure nothing is left behind.
pub(crate) fn write_atomic(
    path: &Path,
    fill: impl FnOnce(&mut File) -> Result<(), DataError>,
) -> Result<(), DataError> {
    let name = path.file_name().ok_or_else(|| {
        io_error(
            "write",
            path,
            std::io::Error::new(
                std::io::ErrorKind::InvalidInput,
                "the path has no file name",
            ),
        )
    })?;
    let mut tmp_name = name.to_os_string();
    tmp_name.push(format!(".tmp-{}", std::process::id()));
    let tmp = path.with_file_name(tmp_name);
    let mut file = File::create(&tmp).map_err(|e| io_error("write", path, e))?;
    let mut guard = TempGuard(Some(tmp.clone()));
    fill(&mut file)?;
    // Data must be on disk before the rename makes it visible, or a crash
    // could leave a complete-looking name with partial contents.
    file.sync_all().map_err(|e| io_error("write", path, e))?;
    drop(file);
    std::fs::rename(&tmp, path).map_err(|e| io_error("write", path, e))?;
    guard.0 = None;
    Ok(())
}
