//! Training data for nik: generates the SPEC 2 dataset (a grid or random
//! sample of target joints, their forward kinematics, and perturbed input
//! joints) for any serial arm, and reads and writes it as Parquet or CSV.
//!
//! A [`Dataset`] is a row-major table of `f64`, one row
//! `x, y, z, q1_in … qn_in, q1 … qn` per sample. [`generate`] is
//! deterministic for a seed whatever the thread count; [`write()`] picks the
//! format from the file extension and replaces the file atomically; [`read()`]
//! checks the columns and rejects non-finite values, corrupt and truncated
//! files with errors that name the file, row and column.
//!
//! This crate must not depend on machine learning, plotting or the CLI: it
//! knows only kinematics (`nik-kinematics`) and file formats.

mod atomic;
mod columns;
mod csv_io;
mod dataset;
mod error;
mod generate;
mod parquet_io;

use std::path::Path;

pub use dataset::{Dataset, column_names};
pub use error::DataError;
pub use generate::{DatasetConfig, MAX_ROWS, Sampling, generate};

/// A dataset file format.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    Parquet,
    Csv,
}

impl Format {
    /// The format named by `path`'s extension (`.parquet` or `.csv`, any case).
    pub fn from_path(path: &Path) -> Result<Format, DataError> {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        match ext.as_deref() {
            Some("parquet") => Ok(Format::Parquet),
            Some("csv") => Ok(Format::Csv),
            _ => Err(DataError::Format {
                path: path.to_path_buf(),
            }),
        }
    }
}

/// Writes `dataset` to `path` as Parquet (SNAPPY, REQUIRED DOUBLE columns)
/// or CSV, chosen by the extension. The file is written under a temporary
/// name in the same directory and renamed into place, so `path` never holds
/// a partial file, and nothing is left behind on failure.
pub fn write(dataset: &Dataset, path: &Path) -> Result<(), DataError> {
    let format = Format::from_path(path)?;
    atomic::write_atomic(path, |file| match format {
        Format::Parquet => parquet_io::write(dataset, path, file),
        Format::Csv => csv_io::write(dataset, path, file),
    })
}

/// Writes any row-major table of finite or non-finite f64 values (for
/// example predictions next to their inputs) with the given column names,
/// as Parquet or CSV by extension, atomically like [`write()`].
pub fn write_table(path: &Path, names: &[String], values: &[f64]) -> Result<(), DataError> {
    if names.is_empty() || !values.len().is_multiple_of(names.len()) {
        return Err(DataError::Shape {
            message: format!(
                "{} values do not fill rows of {} columns",
                values.len(),
                names.len()
            ),
        });
    }
    let format = Format::from_path(path)?;
    atomic::write_atomic(path, |file| match format {
        Format::Parquet => parquet_io::write_table(names, values, &[], path, file),
        Format::Csv => csv_io::write_table(names, values, path, file),
    })
}

/// Reads a dataset written by [`write()`] (or by pandas/polars with the same
/// columns): the columns must be exactly [`column_names`] for some number of
/// joints, in order, and every value finite.
pub fn read(path: &Path) -> Result<Dataset, DataError> {
    match Format::from_path(path)? {
        Format::Parquet => parquet_io::read(path),
        Format::Csv => csv_io::read(path),
    }
}
