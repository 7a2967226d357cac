//! CSV I/O: a header row, then one row per sample; values in Rust's shortest
//! round-trip form so that reading a written file gives the same bits.

use std::fmt::Write as _;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;

use rayon::prelude::*;

use crate::columns::dof_from_columns;
use crate::error::io_error;
use crate::{DataError, Dataset};

/// Rows formatted per rayon task.
const FORMAT_ROWS: usize = 4096;
/// Rows formatted before they are written, bounding memory for huge tables.
const BATCH_ROWS: usize = 64 * FORMAT_ROWS;

fn format_rows(rows: &[f64], w: usize) -> String {
    let mut s = String::with_capacity(rows.len() * 20);
    for row in rows.chunks_exact(w) {
        for (i, v) in row.iter().enumerate() {
            if i > 0 {
                s.push(',');
            }
            // `{}` on f64 prints the shortest string that parses back to the
            // same value; writing to a String cannot fail.
            let _ = write!(s, "{v}");
        }
        s.push('\n');
    }
    s
}

pub(crate) fn write(dataset: &Dataset, path: &Path, out: &mut File) -> Result<(), DataError> {
    write_table(&dataset.column_names(), dataset.values(), path, out)
}

/// Writes any row-major table of f64 with a header row.
pub(crate) fn write_table(
    names: &[String],
    values: &[f64],
    path: &Path,
    out: &mut File,
) -> Result<(), DataError> {
    let w = names.len();
    let mut out = BufWriter::with_capacity(1 << 20, out);
    let err = |e| io_error("write", path, e);
    writeln!(out, "{}", names.join(",")).map_err(err)?;
    for batch in values.chunks(BATCH_ROWS * w) {
        let texts: Vec<String> = batch
            .par_chunks(FORMAT_ROWS * w)
            .map(|rows| format_rows(rows, w))
            .collect();
        for t in &texts {
            out.write_all(t.as_bytes()).map_err(err)?;
        }
    }
    out.flush().map_err(err)?;
    Ok(())
}

fn csv_error(path: &Path, e: csv::Error) -> DataError {
    let line = e.position().map_or(0, |p| p.line());
    let message = e.to_string();
    match e.into_kind() {
        csv::ErrorKind::Io(io) => io_error("read", path, io),
        _ => DataError::Csv {
            path: path.to_path_buf(),
            line,
            message,
        },
    }
}

pub(crate) fn read(path: &Path) -> Result<Dataset, DataError> {
    let file = File::open(path).map_err(|e| io_error("read", path, e))?;
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(true)
        .trim(csv::Trim::All)
        .buffer_capacity(1 << 20)
        .from_reader(file);
    let names: Vec<String> = reader
        .headers()
        .map_err(|e| csv_error(path, e))?
        .iter()
        .map(String::from)
        .collect();
    let (dof, pose) = dof_from_columns(path, &names)?;
    let mut values = Vec::new();
    let mut record = csv::StringRecord::new();
    while reader
        .read_record(&mut record)
        .map_err(|e| csv_error(path, e))?
    {
        let line = record.position().map_or(0, |p| p.line());
        for (field, column) in record.iter().zip(&names) {
            let v: f64 = field.parse().map_err(|_| DataError::Parse {
                path: path.to_path_buf(),
                line,
                column: column.clone(),
                value: field.to_string(),
            })?;
            if !v.is_finite() {
                return Err(DataError::NonFinite {
                    path: path.to_path_buf(),
                    location: format!("line {line}"),
                    column: column.clone(),
                    value: v,
                });
            }
            values.push(v);
        }
    }
    Dataset::with_target(dof, pose, values)
}
