//! The results table: one CSV row per finished run, its files in a search
//! directory, merging them and comparing tables.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::error::{SearchError, io_err};
use crate::fsutil;
use crate::spec::{run_key, valid_name};

/// Columns every row starts with, in this order; `epochs` is the number of
/// epochs the run actually trained.
pub const FIXED_COLUMNS: [&str; 11] = [
    "key",
    "optimizer",
    "activation",
    "loss",
    "repeat",
    "seed",
    "epochs",
    "train_seconds",
    "final_train_loss",
    "final_val_loss",
    "val_mae_rad",
];

/// Per-path columns, each written `{path}_{metric}`, for every path in turn.
pub const PATH_COLUMNS: [&str; 6] = [
    "ise",
    "rmse_mm",
    "mean_mm",
    "max_mm",
    "success_1mm",
    "max_step_rad",
];

/// The column that measures time, and so differs between otherwise
/// identical runs; merging and comparisons ignore it.
pub const TIMING_COLUMN: &str = "train_seconds";

/// The name of the merged table [`write_merged`] writes.
pub const MERGED_FILE: &str = "merged.csv";

/// The SPEC 4 figures of one trained model on one path.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PathMetrics {
    /// Mean squared position error, m².
    pub ise: f64,
    pub rmse_mm: f64,
    pub mean_mm: f64,
    pub max_mm: f64,
    /// Fraction (0..1) of points within 1 mm.
    pub success_1mm: f64,
    pub max_step_rad: f64,
}

impl PathMetrics {
    fn values(&self) -> [f64; 6] {
        [
            self.ise,
            self.rmse_mm,
            self.mean_mm,
            self.max_mm,
            self.success_1mm,
            self.max_step_rad,
        ]
    }
}

/// What a finished run reports: training figures and, for every path of
/// [`crate::Runner::path_names`] in that order, its metrics.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunOutcome {
    pub epochs: usize,
    pub train_seconds: f64,
    pub final_train_loss: f64,
    pub final_val_loss: f64,
    /// Validation mean absolute joint error of the kept weights, rad.
    pub val_mae_rad: f64,
    pub paths: Vec<PathMetrics>,
}

/// One row of a results table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Row {
    pub key: String,
    pub optimizer: String,
    pub activation: String,
    pub loss: String,
    pub repeat: usize,
    pub seed: u64,
    pub outcome: RunOutcome,
}

/// A results table: the path names (the per-path column groups) and rows.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Table {
    pub paths: Vec<String>,
    pub rows: Vec<Row>,
}

/// Formats a float so that it parses back to the same bits, positional
/// where that is short and scientific otherwise (ISE spans 1e-12..1e-2).
pub(crate) fn fmt_f64(v: f64) -> String {
    let a = v.abs();
    if v == 0.0 || !v.is_finite() || (1e-4..1e15).contains(&a) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

/// The header fields of a table with these paths.
pub fn header_fields(paths: &[String]) -> Vec<String> {
    let mut h: Vec<String> = FIXED_COLUMNS.iter().map(|s| s.to_string()).collect();
    for p in paths {
        h.extend(PATH_COLUMNS.iter().map(|m| format!("{p}_{m}")));
    }
    h
}

/// Joins plain fields (names and numbers, never a comma, quote or newline:
/// names are validated) into one CSV line.
pub(crate) fn csv_line(fields: &[String]) -> String {
    fields.join(",")
}

/// Checks runner path names: plain, distinct, at least one.
pub(crate) fn check_paths(file: &Path, paths: &[String]) -> Result<(), SearchError> {
    let err = |message: String| SearchError::Paths {
        file: file.to_path_buf(),
        message,
    };
    if paths.is_empty() {
        return Err(err("the runner names no evaluation path".into()));
    }
    for (i, p) in paths.iter().enumerate() {
        if !valid_name(p) {
            return Err(err(format!(
                "path name {p:?} cannot prefix a CSV column (letters, digits, '_', '-', '.')"
            )));
        }
        if paths[..i].contains(p) {
            return Err(err(format!("path name {p:?} is given twice")));
        }
    }
    Ok(())
}

impl Row {
    /// The row's CSV fields, in [`header_fields`] order.
    pub fn fields(&self) -> Vec<String> {
        let o = &self.outcome;
        let mut f = vec![
            self.key.clone(),
            self.optimizer.clone(),
            self.activation.clone(),
            self.loss.clone(),
            self.repeat.to_string(),
            self.seed.to_string(),
            o.epochs.to_string(),
            fmt_f64(o.train_seconds),
            fmt_f64(o.final_train_loss),
            fmt_f64(o.final_val_loss),
            fmt_f64(o.val_mae_rad),
        ];
        for m in &o.paths {
            f.extend(m.values().iter().map(|&v| fmt_f64(v)));
        }
        f
    }

    fn parse(
        fields: &[&str],
        n_paths: usize,
        file: &Path,
        line: usize,
    ) -> Result<Row, SearchError> {
        let perr = |message: String| SearchError::Parse {
            file: file.to_path_buf(),
            line,
            message,
        };
        let expected = FIXED_COLUMNS.len() + PATH_COLUMNS.len() * n_paths;
        if fields.len() != expected {
            return Err(perr(format!(
                "{} fields, the header has {expected}",
                fields.len()
            )));
        }
        let col = |i: usize| -> &str { FIXED_COLUMNS.get(i).copied().unwrap_or("a path column") };
        let int = |i: usize| {
            fields[i]
                .parse::<u64>()
                .map_err(|_| perr(format!("`{}` = {:?} is not an integer", col(i), fields[i])))
        };
        let float = |i: usize, name: &str| {
            fields[i]
                .parse::<f64>()
                .map_err(|_| perr(format!("`{name}` = {:?} is not a number", fields[i])))
        };
        let paths = (0..n_paths)
            .map(|p| {
                let base = FIXED_COLUMNS.len() + PATH_COLUMNS.len() * p;
                let v: Vec<f64> = (0..6)
                    .map(|m| float(base + m, PATH_COLUMNS[m]))
                    .collect::<Result<_, _>>()?;
                Ok(PathMetrics {
                    ise: v[0],
                    rmse_mm: v[1],
                    mean_mm: v[2],
                    max_mm: v[3],
                    success_1mm: v[4],
                    max_step_rad: v[5],
                })
            })
            .collect::<Result<Vec<_>, SearchError>>()?;
        let repeat = int(4)? as usize;
        let row = Row {
            key: fields[0].to_string(),
            optimizer: fields[1].to_string(),
            activation: fields[2].to_string(),
            loss: fields[3].to_string(),
            repeat,
            seed: int(5)?,
            outcome: RunOutcome {
                epochs: int(6)? as usize,
                train_seconds: float(7, FIXED_COLUMNS[7])?,
                final_train_loss: float(8, FIXED_COLUMNS[8])?,
                final_val_loss: float(9, FIXED_COLUMNS[9])?,
                val_mae_rad: float(10, FIXED_COLUMNS[10])?,
                paths,
            },
        };
        let key = run_key(&row.optimizer, &row.activation, &row.loss, row.repeat);
        if row.key != key {
            return Err(perr(format!(
                "key {:?} does not match its fields (expected {key:?})",
                row.key
            )));
        }
        Ok(row)
    }
}

/// The path names of a header, or why it is not a results header.
fn parse_header(fields: &[&str], file: &Path) -> Result<Vec<String>, SearchError> {
    let perr = |message: String| SearchError::Parse {
        file: file.to_path_buf(),
        line: 1,
        message,
    };
    let n = FIXED_COLUMNS.len();
    if fields.len() < n || fields[..n] != FIXED_COLUMNS {
        return Err(perr(format!(
            "not a results table: the header must start with {}",
            FIXED_COLUMNS.join(",")
        )));
    }
    let rest = &fields[n..];
    if !rest.len().is_multiple_of(PATH_COLUMNS.len()) {
        return Err(perr(format!(
            "{} path columns is not a multiple of {}",
            rest.len(),
            PATH_COLUMNS.len()
        )));
    }
    let mut paths = Vec::new();
    for group in rest.chunks(PATH_COLUMNS.len()) {
        let name = group[0]
            .strip_suffix("_ise")
            .ok_or_else(|| perr(format!("column {:?} should be <path>_ise", group[0])))?;
        for (c, m) in group.iter().zip(PATH_COLUMNS) {
            if *c != format!("{name}_{m}") {
                return Err(perr(format!("column {c:?} should be {name}_{m}")));
            }
        }
        paths.push(name.to_string());
    }
    Ok(paths)
}

/// Splits complete lines of a file into fields, numbering lines from 1.
fn lines(bytes: &[u8], file: &Path) -> Result<Vec<(usize, Vec<String>)>, SearchError> {
    let text = std::str::from_utf8(bytes).map_err(|e| SearchError::Parse {
        file: file.to_path_buf(),
        line: 0,
        message: format!("not UTF-8: {e}"),
    })?;
    let mut out = Vec::new();
    for (i, line) in text.lines().enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        out.push((
            i + 1,
            line.split(',').map(|s| s.trim().to_string()).collect(),
        ));
    }
    Ok(out)
}

impl Table {
    /// The header line's fields.
    pub fn header(&self) -> Vec<String> {
        header_fields(&self.paths)
    }

    /// The row with this key.
    pub fn get(&self, key: &str) -> Option<&Row> {
        self.rows.iter().find(|r| r.key == key)
    }

    /// Reads a results table. A partial last line (no `\n`: an append
    /// interrupted by a kill) is dropped with a warning; an empty file is
    /// an empty table without paths. Duplicate keys are kept as they are
    /// (see [`merge`]).
    pub fn read(file: &Path) -> Result<Table, SearchError> {
        let bytes = std::fs::read(file).map_err(io_err(file))?;
        let complete = fsutil::complete_prefix(&bytes);
        if complete.len() < bytes.len() {
            tracing::warn!(file = %file.display(), "ignoring a partial last line (an interrupted append)");
        }
        let lines = lines(complete, file)?;
        let Some(((_, head), body)) = lines.split_first() else {
            return Ok(Table::default());
        };
        let head: Vec<&str> = head.iter().map(String::as_str).collect();
        let paths = parse_header(&head, file)?;
        let rows = body
            .iter()
            .map(|(n, f)| {
                let f: Vec<&str> = f.iter().map(String::as_str).collect();
                Row::parse(&f, paths.len(), file, *n)
            })
            .collect::<Result<_, _>>()?;
        Ok(Table { paths, rows })
    }

    /// The table as CSV text.
    pub fn to_csv(&self) -> String {
        let mut s = csv_line(&self.header());
        s.push('\n');
        for r in &self.rows {
            s.push_str(&csv_line(&r.fields()));
            s.push('\n');
        }
        s
    }

    /// Writes the table atomically (temporary file, then rename).
    pub fn write(&self, file: &Path) -> Result<(), SearchError> {
        fsutil::write_atomic(file, self.to_csv().as_bytes())
    }

    /// Sorts rows by (optimizer, activation, loss, repeat).
    pub fn sort(&mut self) {
        self.rows.sort_by(|a, b| {
            (&a.optimizer, &a.activation, &a.loss, a.repeat).cmp(&(
                &b.optimizer,
                &b.activation,
                &b.loss,
                b.repeat,
            ))
        });
    }
}

/// The results file of a whole search (`None`) or of shard `i` of `n`.
pub fn results_file_name(shard: Option<(usize, usize)>) -> String {
    match shard {
        None => "results.csv".into(),
        Some((i, n)) => format!("results-shard-{i}-of-{n}.csv"),
    }
}

/// The failures file of a whole search (`None`) or of shard `i` of `n`.
pub fn failures_file_name(shard: Option<(usize, usize)>) -> String {
    match shard {
        None => "failures.csv".into(),
        Some((i, n)) => format!("failures-shard-{i}-of-{n}.csv"),
    }
}

/// The run stamps file of a whole search (`None`) or of shard `i` of `n`:
/// one line per finished or failed run, `key,started_unix_s,finished_unix_s,status`
/// ([`STAMPS_HEADER`]), the wall-clock times the run began and ended
/// (seconds since the Unix epoch, UTC) and `ok` or `failed`. A search's
/// wall time comes from these, not from the results table, whose format
/// they leave alone.
pub fn stamps_file_name(shard: Option<(usize, usize)>) -> String {
    match shard {
        None => "stamps.csv".into(),
        Some((i, n)) => format!("stamps-shard-{i}-of-{n}.csv"),
    }
}

/// The header of a stamps file ([`stamps_file_name`]).
pub const STAMPS_HEADER: &str = "key,started_unix_s,finished_unix_s,status";

/// `(n, i)` of a `{prefix}-shard-{i}-of-{n}.csv` name.
fn shard_of(name: &str, prefix: &str) -> Option<(usize, usize)> {
    let rest = name
        .strip_prefix(prefix)?
        .strip_prefix("-shard-")?
        .strip_suffix(".csv")?;
    let (i, n) = rest.split_once("-of-")?;
    Some((n.parse().ok()?, i.parse().ok()?))
}

/// The tables of one kind (`"results"` or `"failures"`) in `dir`:
/// `{prefix}.csv` first, then every shard file by (N, I).
pub(crate) fn kind_files(dir: &Path, prefix: &str) -> Result<Vec<PathBuf>, SearchError> {
    let mut shards = Vec::new();
    let mut whole = None;
    let entries = match std::fs::read_dir(dir) {
        Ok(e) => e,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Vec::new()),
        Err(e) => return Err(io_err(dir)(e)),
    };
    for entry in entries {
        let entry = entry.map_err(io_err(dir))?;
        let name = entry.file_name().to_string_lossy().into_owned();
        if name == format!("{prefix}.csv") {
            whole = Some(entry.path());
        } else if let Some(k) = shard_of(&name, prefix) {
            shards.push((k, entry.path()));
        }
    }
    shards.sort();
    Ok(whole
        .into_iter()
        .chain(shards.into_iter().map(|(_, p)| p))
        .collect())
}

/// Every results table in `dir`: `results.csv`, then every
/// `results-shard-I-of-N.csv` by (N, I). (`merged.csv` is derived and not
/// included.)
pub fn result_files(dir: &Path) -> Result<Vec<PathBuf>, SearchError> {
    kind_files(dir, "results")
}

/// The first column, other than those in `ignore`, where two rows differ.
fn row_difference(
    a: &Row,
    b: &Row,
    header: &[String],
    ignore: &[&str],
) -> Option<(String, String, String)> {
    let (fa, fb) = (a.fields(), b.fields());
    header
        .iter()
        .zip(fa.into_iter().zip(fb))
        .find(|(h, (x, y))| x != y && !ignore.contains(&h.as_str()))
        .map(|(h, (x, y))| (h.clone(), x, y))
}

/// Merges results tables: each input is a directory (all its
/// [`result_files`]) or a file. Rows with the same key must agree in every
/// column but [`TIMING_COLUMN`] (then one is kept: the first) or the merge
/// fails naming the key, column and files; tables must have the same paths.
/// The rows come out sorted (see [`Table::sort`]).
pub fn merge<P: AsRef<Path>>(inputs: &[P]) -> Result<Table, SearchError> {
    let mut files = Vec::new();
    for input in inputs {
        let p = input.as_ref();
        if p.is_dir() {
            let found = result_files(p)?;
            if found.is_empty() {
                tracing::warn!(dir = %p.display(), "no results table in this directory");
            }
            files.extend(found);
        } else {
            files.push(p.to_path_buf());
        }
    }
    let where_ = inputs
        .first()
        .map(|p| p.as_ref().to_path_buf())
        .unwrap_or_default();
    if files.is_empty() {
        return Err(SearchError::Empty {
            file: where_,
            message: "no results table (results.csv or results-shard-I-of-N.csv) to merge".into(),
        });
    }
    let mut out = Table::default();
    let mut paths_from: Option<PathBuf> = None;
    let mut origin: HashMap<String, (usize, PathBuf)> = HashMap::new();
    for file in &files {
        let t = Table::read(file)?;
        if t.rows.is_empty() && t.paths.is_empty() {
            continue;
        }
        match &paths_from {
            None => {
                out.paths = t.paths.clone();
                paths_from = Some(file.clone());
            }
            Some(first) if out.paths != t.paths => {
                return Err(SearchError::Paths {
                    file: file.clone(),
                    message: format!(
                        "paths {:?} differ from {:?} in {}",
                        t.paths,
                        out.paths,
                        first.display()
                    ),
                });
            }
            Some(_) => {}
        }
        let header = out.header();
        for row in t.rows {
            if let Some((i, first)) = origin.get(&row.key) {
                if let Some((column, a, b)) =
                    row_difference(&out.rows[*i], &row, &header, &[TIMING_COLUMN])
                {
                    return Err(SearchError::Conflict(Box::new(crate::error::Conflict {
                        key: row.key,
                        column,
                        first: first.clone(),
                        first_value: a,
                        second: file.clone(),
                        second_value: b,
                    })));
                }
                tracing::debug!(key = %row.key, file = %file.display(), "dropping a duplicate row");
                continue;
            }
            origin.insert(row.key.clone(), (out.rows.len(), file.clone()));
            out.rows.push(row);
        }
    }
    out.sort();
    Ok(out)
}

/// Merges every results table in `dir` and writes the result atomically to
/// `dir/merged.csv`; returns that path and the table.
pub fn write_merged(dir: &Path) -> Result<(PathBuf, Table), SearchError> {
    let table = merge(&[dir])?;
    let file = dir.join(MERGED_FILE);
    table.write(&file)?;
    Ok((file, table))
}

/// The first difference between two tables as rows by key (order does not
/// matter), ignoring the named columns (e.g. `&["train_seconds"]`); `None`
/// if they are equal. Floats compare by their exact text, so NaN equals NaN.
pub fn table_difference(a: &Table, b: &Table, ignore: &[&str]) -> Option<String> {
    if a.paths != b.paths {
        return Some(format!("paths differ: {:?} vs {:?}", a.paths, b.paths));
    }
    let index = |t: &Table| -> Result<HashMap<String, Row>, String> {
        let mut m = HashMap::new();
        for r in &t.rows {
            if m.insert(r.key.clone(), r.clone()).is_some() {
                return Err(r.key.clone());
            }
        }
        Ok(m)
    };
    let (ia, ib) = match (index(a), index(b)) {
        (Ok(x), Ok(y)) => (x, y),
        (Err(k), _) => return Some(format!("the first table has key {k} twice")),
        (_, Err(k)) => return Some(format!("the second table has key {k} twice")),
    };
    let mut keys: Vec<&String> = ia.keys().chain(ib.keys()).collect();
    keys.sort();
    keys.dedup();
    let header = a.header();
    for k in keys {
        match (ia.get(k), ib.get(k)) {
            (Some(_), None) => return Some(format!("key {k} only in the first table")),
            (None, Some(_)) => return Some(format!("key {k} only in the second table")),
            (Some(x), Some(y)) => {
                if let Some((c, va, vb)) = row_difference(x, y, &header, ignore) {
                    return Some(format!("key {k}: `{c}` is {va} vs {vb}"));
                }
            }
            (None, None) => {}
        }
    }
    None
}

/// Whether two tables hold the same rows, ignoring the named columns.
pub fn tables_equal_ignoring(a: &Table, b: &Table, ignore: &[&str]) -> bool {
    table_difference(a, b, ignore).is_none()
}
