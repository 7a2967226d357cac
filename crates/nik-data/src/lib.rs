//! Training data for nik: generates the SPEC 2 dataset (a grid or random
//! sample of target joints, their forward kinematics, and perturbed input
//! joints) for any serial arm, and reads and writes it as Parquet or CSV.
//!
//! A [`Dataset`] is a row-major table of `f64`, one row
//! `x, y, z, q1_in … qn_in, q1 … qn` per sample. [`generate`] is
//! deterministic for a seed whatever the thread count; [`write()`] picks the
//! format from the file extension and replaces the file atomically through
//! nik-fs ([`write_into`] stages it into a command's output set); [`read()`]
//! checks the columns and rejects non-finite values, corrupt and truncated
//! files with errors that name the file, row and column; [`load`] adds the
//! physical sanity data must have before it is used (rows, plausible
//! positions and joints).
//!
//! This crate must not depend on machine learning, plotting or the CLI: it
//! knows only kinematics (`nik-kinematics`), file formats and nik-fs
//! (through which it writes).

mod columns;
mod csv_io;
mod dataset;
mod error;
mod generate;
mod parquet_io;

use std::path::Path;

use nik_fs::OutputSet;

pub use dataset::{Dataset, QUATERNION_NORM_TOLERANCE, column_names, pose_column_names};
pub use error::DataError;
pub use generate::{
    DatasetConfig, MAX_EPS, MAX_ROWS, SPEC_EPS, SPEC_GRID, SPEC_SAMPLES, Sampling, generate,
    generate_pose,
};

/// Largest |value| of a joint column nik uses from a file, rad: the
/// largest joint limit a robot may have plus half the widest perturbation
/// (4π + π).
pub const MAX_JOINT_VALUE_RAD: f64 = nik_kinematics::MAX_ANGLE_RAD + MAX_EPS / 2.0;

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
/// or CSV, chosen by the extension, through nik-fs: under a temporary name
/// in the same directory, fsynced and renamed into place, so `path` never
/// holds a partial file and nothing is left behind on failure. A path that
/// is not a regular file (a directory, FIFO, device) is refused.
pub fn write(dataset: &Dataset, path: &Path) -> Result<(), DataError> {
    let mut set = OutputSet::new();
    write_into(&mut set, dataset, path)?;
    set.commit()?;
    Ok(())
}

/// [`write()`] staged into an output set: the file appears when `set` is
/// committed, together with the command's other outputs, or not at all.
pub fn write_into(set: &mut OutputSet, dataset: &Dataset, path: &Path) -> Result<(), DataError> {
    set.check(path)?;
    let format = Format::from_path(path)?;
    set.stage_with(path, |file| match format {
        Format::Parquet => parquet_io::write(dataset, path, file),
        Format::Csv => csv_io::write(dataset, path, file),
    })
}

/// Writes any row-major table of finite or non-finite f64 values (for
/// example predictions next to their inputs) with the given column names,
/// as Parquet or CSV by extension, atomically like [`write()`].
pub fn write_table(path: &Path, names: &[String], values: &[f64]) -> Result<(), DataError> {
    let mut set = OutputSet::new();
    write_table_into(&mut set, path, names, values)?;
    set.commit()?;
    Ok(())
}

/// [`write_table`] staged into an output set (see [`write_into`]).
pub fn write_table_into(
    set: &mut OutputSet,
    path: &Path,
    names: &[String],
    values: &[f64],
) -> Result<(), DataError> {
    if names.is_empty() || !values.len().is_multiple_of(names.len()) {
        return Err(DataError::Shape {
            message: format!(
                "{} values do not fill rows of {} columns",
                values.len(),
                names.len()
            ),
        });
    }
    set.check(path)?;
    let format = Format::from_path(path)?;
    set.stage_with(path, |file| match format {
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

/// Reads a dataset to use it (training, prediction, drawing): [`read()`],
/// then physical sanity, since a file that parses is not yet data. It must
/// have at least one row; every position coordinate must lie within
/// [`nik_kinematics::MAX_POSITION_M`] and every joint value within
/// [`MAX_JOINT_VALUE_RAD`]. Errors name the file, row, column and value.
pub fn load(path: &Path) -> Result<Dataset, DataError> {
    let data = read(path)?;
    if data.rows() == 0 {
        return Err(DataError::NoRows {
            path: path.to_path_buf(),
        });
    }
    let width = data.width();
    let bad = data.values().iter().enumerate().find(|&(i, v)| {
        let bound = if i % width < 3 {
            nik_kinematics::MAX_POSITION_M
        } else {
            MAX_JOINT_VALUE_RAD
        };
        v.abs() > bound
    });
    if let Some((i, &value)) = bad {
        let (row, col) = (i / width, i % width);
        let (bound, unit, what) = if col < 3 {
            (
                nik_kinematics::MAX_POSITION_M,
                "m",
                "no robot nik accepts reaches that far",
            )
        } else {
            (
                MAX_JOINT_VALUE_RAD,
                "rad",
                "no joint nik accepts turns that far (4π limits plus a 2π perturbation)",
            )
        };
        return Err(DataError::Implausible {
            path: path.to_path_buf(),
            row,
            column: data.column_names().swap_remove(col),
            value,
            message: format!("|value| must be at most {bound} {unit}: {what}"),
        });
    }
    Ok(data)
}
