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

/// Writes [`history_csv`] to `path` through nik-fs (atomic, fsynced; a
/// path that is not a regular file is refused).
pub fn write_history_csv(history: &[EpochRecord], path: &Path) -> Result<(), TrainError> {
    nik_fs::write(path, history_csv(history).as_bytes()).map_err(|e| TrainError::Io {
        path: path.to_path_buf(),
        source: e.into(),
    })
}
