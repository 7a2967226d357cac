//! Parquet I/O through the low-level column API (no Arrow).

use std::fs::File;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::Path;
use std::sync::Arc;

use bytes::Bytes;
use parquet::basic::{Compression, Repetition, Type as PhysicalType};
use parquet::column::reader::ColumnReader;
use parquet::data_type::DoubleType;
use parquet::errors::ParquetError;
use parquet::file::properties::WriterProperties;
use parquet::file::reader::{FileReader, RowGroupReader, SerializedFileReader};
use parquet::file::writer::SerializedFileWriter;
use parquet::schema::types::{ColumnPath, Type};
use rayon::prelude::*;

use crate::columns::dof_from_columns;
use crate::dataset::first_non_finite;
use crate::error::io_error;
use crate::generate::MAX_ROWS;
use crate::{DataError, Dataset};

/// Rows per row group: the 135,000-row default dataset is one group, and a
/// group's column buffer stays a few MiB.
const ROW_GROUP_ROWS: usize = 1 << 20;
/// Records decoded per call when reading.
const READ_BATCH: usize = 1 << 16;

fn write_error(path: &Path, e: ParquetError) -> DataError {
    io_error("write", path, std::io::Error::other(e.to_string()))
}

/// Writes REQUIRED DOUBLE columns named per SPEC 2, SNAPPY-compressed.
pub(crate) fn write(dataset: &Dataset, path: &Path, out: &mut File) -> Result<(), DataError> {
    // Perturbed inputs are all distinct: a dictionary would only be built
    // and thrown away. Positions and targets repeat (per grid point), so
    // they keep the default dictionary encoding.
    let no_dictionary: Vec<String> = (1..=dataset.dof()).map(|j| format!("q{j}_in")).collect();
    write_table(
        &dataset.column_names(),
        dataset.values(),
        &no_dictionary,
        path,
        out,
    )
}

/// Writes any row-major table of f64 as REQUIRED DOUBLE columns.
pub(crate) fn write_table(
    names: &[String],
    values: &[f64],
    no_dictionary: &[String],
    path: &Path,
    out: &mut File,
) -> Result<(), DataError> {
    write_inner(names, values, no_dictionary, out).map_err(|e| write_error(path, e))
}

fn write_inner(
    names: &[String],
    values: &[f64],
    no_dictionary: &[String],
    out: &mut File,
) -> Result<(), ParquetError> {
    let fields = names
        .iter()
        .map(|n| {
            Type::primitive_type_builder(n, PhysicalType::DOUBLE)
                .with_repetition(Repetition::REQUIRED)
                .build()
                .map(Arc::new)
        })
        .collect::<Result<Vec<_>, _>>()?;
    let schema = Arc::new(
        Type::group_type_builder("schema")
            .with_fields(fields)
            .build()?,
    );
    let mut props = WriterProperties::builder()
        .set_compression(Compression::SNAPPY)
        .set_max_row_group_row_count(Some(ROW_GROUP_ROWS));
    for name in no_dictionary {
        props = props.set_column_dictionary_enabled(ColumnPath::from(name.as_str()), false);
    }
    let mut writer = SerializedFileWriter::new(out, schema, Arc::new(props.build()))?;
    let w = names.len();
    let mut column = Vec::with_capacity((values.len() / w.max(1)).min(ROW_GROUP_ROWS));
    for group in values.chunks(ROW_GROUP_ROWS * w) {
        let mut rg = writer.next_row_group()?;
        let mut c = 0;
        while let Some(mut cw) = rg.next_column()? {
            column.clear();
            column.extend(group.iter().skip(c).step_by(w));
            cw.typed::<DoubleType>().write_batch(&column, None, None)?;
            cw.close()?;
            c += 1;
        }
        rg.close()?;
    }
    writer.close()?;
    Ok(())
}

/// Reads a dataset, turning any decoder failure (error or panic) into
/// [`DataError::Corrupt`].
pub(crate) fn read(path: &Path) -> Result<Dataset, DataError> {
    // In memory, so that columns can be decoded in parallel (the File
    // reader's cloned handles share one seek position).
    let bytes = Bytes::from(std::fs::read(path).map_err(|e| io_error("read", path, e))?);
    match catch_unwind(AssertUnwindSafe(|| read_inner(path, bytes))) {
        Ok(result) => result,
        Err(panic) => {
            let what = panic
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| panic.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_else(|| "unknown failure".into());
            Err(DataError::Corrupt {
                path: path.to_path_buf(),
                message: format!("the Parquet decoder failed: {what}"),
            })
        }
    }
}

fn read_inner(path: &Path, bytes: Bytes) -> Result<Dataset, DataError> {
    let corrupt = |message: String| DataError::Corrupt {
        path: path.to_path_buf(),
        message,
    };
    let reader = SerializedFileReader::new(bytes).map_err(|e| corrupt(e.to_string()))?;
    let meta = reader.metadata();
    let schema = meta.file_metadata().schema_descr();
    let names: Vec<String> = schema.columns().iter().map(|c| c.path().string()).collect();
    let (dof, pose) = dof_from_columns(path, &names)?;
    let w = names.len();
    let mut optional = vec![false; w];
    for (i, col) in schema.columns().iter().enumerate() {
        if col.physical_type() != PhysicalType::DOUBLE {
            return Err(DataError::Columns {
                path: path.to_path_buf(),
                message: format!(
                    "column `{}` has type {}, expected DOUBLE",
                    names[i],
                    col.physical_type()
                ),
            });
        }
        // Files written by pandas/polars mark columns OPTIONAL; accept them
        // as long as no value is actually null.
        if col.max_rep_level() != 0 || col.max_def_level() > 1 {
            return Err(DataError::Columns {
                path: path.to_path_buf(),
                message: format!("column `{}` is a repeated or nested field", names[i]),
            });
        }
        optional[i] = col.max_def_level() == 1;
    }

    let mut group_rows = Vec::with_capacity(meta.num_row_groups());
    let mut rows: u64 = 0;
    for (g, rg) in meta.row_groups().iter().enumerate() {
        let n = u64::try_from(rg.num_rows())
            .map_err(|_| corrupt(format!("row group {g} claims {} rows", rg.num_rows())))?;
        // The decoder asserts on negative ranges; refuse them politely first.
        for (c, chunk) in rg.columns().iter().enumerate() {
            let start = chunk
                .dictionary_page_offset()
                .unwrap_or(chunk.data_page_offset());
            if start < 0 || chunk.compressed_size() < 0 {
                return Err(corrupt(format!(
                    "row group {g}, column {}: negative byte range",
                    c + 1
                )));
            }
        }
        group_rows.push(n as usize);
        rows = rows.saturating_add(n);
    }
    if rows > MAX_ROWS {
        return Err(corrupt(format!(
            "claims {rows} rows, more than nik handles ({MAX_ROWS})"
        )));
    }

    // Columns grow as values are actually decoded (see `read_column`).
    let mut columns: Vec<Vec<f64>> = vec![Vec::new(); w];
    let mut first_row = 0;
    for (g, &n) in group_rows.iter().enumerate() {
        let rg = reader
            .get_row_group(g)
            .map_err(|e| corrupt(format!("row group {g}: {e}")))?;
        let chunk = Chunk {
            path,
            rg: &*rg,
            g,
            n,
            first_row,
        };
        // Columns decode independently; report the first failing column
        // in file order, whatever the thread timing.
        let results: Vec<Result<(), DataError>> = columns
            .par_iter_mut()
            .enumerate()
            .map(|(c, column)| chunk.read_column(c, &names[c], optional[c], column))
            .collect();
        results.into_iter().collect::<Result<(), _>>()?;
        first_row += n;
    }
    let rows = first_row;
    let mut values = Vec::with_capacity(rows * w);
    for r in 0..rows {
        values.extend(columns.iter().map(|col| col[r]));
    }
    drop(columns);
    if let Some((row, c, value)) = first_non_finite(&values, w) {
        return Err(DataError::NonFinite {
            path: path.to_path_buf(),
            location: format!("row {row} (0-based)"),
            column: names[c].clone(),
            value,
        });
    }
    Dataset::with_target(dof, pose, values)
}

/// One row group being read.
struct Chunk<'a> {
    path: &'a Path,
    rg: &'a dyn RowGroupReader,
    /// Row group index.
    g: usize,
    /// Rows the metadata claims.
    n: usize,
    /// Index of the group's first row in the file.
    first_row: usize,
}

impl Chunk<'_> {
    fn corrupt(&self, message: String) -> DataError {
        DataError::Corrupt {
            path: self.path.to_path_buf(),
            message,
        }
    }

    /// Appends column `c` of this group to `column`.
    fn read_column(
        &self,
        c: usize,
        name: &str,
        optional: bool,
        column: &mut Vec<f64>,
    ) -> Result<(), DataError> {
        let column_error = |e: ParquetError| {
            let message = e.to_string();
            // This build decodes SNAPPY and uncompressed files only (the
            // parquet crate's "snap" feature).
            if message.contains("Disabled feature at compile time") {
                let codec = self.rg.metadata().column(c).compression();
                DataError::Unsupported {
                    path: self.path.to_path_buf(),
                    message: format!(
                        "column `{name}` is compressed with {codec}, which nik cannot \
                         decode; rewrite the file with SNAPPY or no compression \
                         (pandas and pyarrow use SNAPPY by default; in polars pass \
                         compression=\"snappy\")"
                    ),
                }
            } else {
                self.corrupt(format!("column `{name}`: {message}"))
            }
        };
        let ColumnReader::DoubleColumnReader(mut cr) =
            self.rg.get_column_reader(c).map_err(column_error)?
        else {
            return Err(self.corrupt(format!("column `{name}` is not DOUBLE")));
        };
        let n = self.n;
        let mut defs: Vec<i16> = Vec::new();
        let mut got = 0;
        // Bounded batches: a corrupt footer claiming billions of rows cannot
        // make us allocate them before the data runs out.
        while got < n {
            let before = column.len();
            defs.clear();
            let (records, _, _) = cr
                .read_records(
                    READ_BATCH.min(n - got),
                    optional.then_some(&mut defs),
                    None,
                    column,
                )
                .map_err(column_error)?;
            if records == 0 {
                break;
            }
            if column.len() - before != records {
                let null = defs.iter().position(|&d| d == 0).unwrap_or(0);
                return Err(DataError::Null {
                    path: self.path.to_path_buf(),
                    row: self.first_row + got + null,
                    column: name.to_string(),
                });
            }
            got += records;
        }
        if got != n {
            return Err(self.corrupt(format!(
                "column `{name}` of row group {} has {got} values, the metadata says {n}",
                self.g
            )));
        }
        Ok(())
    }
}
