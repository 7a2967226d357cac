//! The per-epoch history as CSV.

use std::fmt::Write as _;
use std::path::Path;

use crate::error::TrainError;
use crate::train::EpochRecord;

/// The CSV header of [`write_history_csv`].
pub const HISTORY_HEADER: &str = "epoch,train_loss,val_loss,val_mae_rad,lr,seconds";

/// The history as CSV text: [`HISTORY_HEADER`], then one line per epoch
/// (floats in Rust's shortest round-trip form).
pub fn history_csv(history: &[EpochRecord]) -> String {
    let mut s = String::from(HISTORY_HEADER);
    s.push('\n');
    for r in history {
        let _ = writeln!(
            s,
            "{},{},{},{},{},{}",
            r.epoch, r.train_loss, r.val_loss, r.val_mae_rad, r.lr, r.seconds
        );
    }
    s
}

/// Writes [`history_csv`] to `path` atomically: into `<name>.tmp-<pid>` in
/// the same directory, then renamed over `path` (removed on failure).
pub fn write_history_csv(history: &[EpochRecord], path: &Path) -> Result<(), TrainError> {
    let io = |source| TrainError::Io {
        path: path.to_path_buf(),
        source,
    };
    let name = path.file_name().ok_or_else(|| {
        io(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            "not a file name",
        ))
    })?;
    let mut tmp_name = name.to_os_string();
    tmp_name.push(format!(".tmp-{}", std::process::id()));
    let tmp = path.with_file_name(tmp_name);
    let result =
        std::fs::write(&tmp, history_csv(history)).and_then(|()| std::fs::rename(&tmp, path));
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result.map_err(io)
}
