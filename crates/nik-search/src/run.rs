//! Running a search (or one shard of it): resumable, concurrent, crash-safe.

use std::collections::HashMap;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::mpsc;

use crate::error::{SearchError, io_err};
use crate::fsutil::{self, Appender};
use crate::spec::{RunSpec, SearchSpec, SpecExtra, check_shard, record_spec, shard};
use crate::table::{self, Row, RunOutcome, Table, check_paths, csv_line, header_fields};

/// The work of one run: train a model for the run's configuration and seed
/// and evaluate it on every path. Implementations are built from the same
/// [`SearchSpec`] (robot, epochs, extra) and must be callable from several
/// threads at once.
pub trait Runner: Sync {
    /// The evaluation paths, in the order of [`RunOutcome::paths`].
    fn path_names(&self) -> Vec<String>;
    /// Trains and evaluates one run. An `Err` (or a panic) is recorded as a
    /// failure and the run is retried by the next invocation.
    fn run(&self, run: &RunSpec) -> Result<RunOutcome, String>;
}

/// What one invocation of [`run_search`] did.
#[derive(Debug, Clone, PartialEq)]
pub struct SearchSummary {
    /// Runs in the search (or shard).
    pub total: usize,
    /// Runs already in a results table of the directory, not run again.
    pub skipped: usize,
    /// Runs finished and appended now.
    pub succeeded: usize,
    /// `(key, message)` of the runs that failed now.
    pub failed: Vec<(String, String)>,
    /// The table rows were appended to.
    pub results_file: PathBuf,
    /// The table failures were appended to.
    pub failures_file: PathBuf,
}

/// A failure message as one CSV line's field: newlines would break the
/// one-record-per-line invariant the crash-safe append relies on.
fn failure_line(key: &str, message: &str) -> String {
    let flat: String = message
        .chars()
        .map(|c| if c == '\n' || c == '\r' { ' ' } else { c })
        .collect();
    let mut w = csv::WriterBuilder::new()
        .terminator(csv::Terminator::Any(b'\n'))
        .from_writer(Vec::new());
    // Writing to a Vec cannot fail.
    let _ = w.write_record([key, flat.as_str()]);
    let bytes = w.into_inner().unwrap_or_default();
    String::from_utf8_lossy(&bytes)
        .trim_end_matches('\n')
        .to_string()
}

/// `(key, message)` of every failure recorded in `dir` (all failures
/// tables), including runs that later succeeded.
pub fn read_failures(dir: &Path) -> Result<Vec<(String, String)>, SearchError> {
    let mut out = Vec::new();
    for file in table::kind_files(dir, "failures")? {
        let bytes = fsutil::read_optional(&file)?.unwrap_or_default();
        let complete = fsutil::complete_prefix(&bytes);
        let mut r = csv::ReaderBuilder::new()
            .has_headers(true)
            .flexible(false)
            .from_reader(complete);
        for rec in r.records() {
            let rec = rec.map_err(|e| SearchError::Parse {
                file: file.clone(),
                line: e.position().map_or(0, |p| p.line() as usize),
                message: e.to_string(),
            })?;
            out.push((
                rec.get(0).unwrap_or("").to_string(),
                rec.get(1).unwrap_or("").to_string(),
            ));
        }
    }
    Ok(out)
}

fn panic_message(p: Box<dyn std::any::Any + Send>) -> String {
    if let Some(s) = p.downcast_ref::<&str>() {
        format!("panicked: {s}")
    } else if let Some(s) = p.downcast_ref::<String>() {
        format!("panicked: {s}")
    } else {
        "panicked".into()
    }
}

/// Seconds since the Unix epoch now (0 on a clock set before it).
fn unix_seconds() -> f64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0.0, |d| d.as_secs_f64())
}

/// Runs `spec` (or shard `(i, n)` of it) into `dir`.
///
/// * `dir/search.json` records the spec; a directory holding a search that
///   differs in a run-relevant field (robot, base_seed, epochs, extra) is
///   an error naming the field. Changing only the grid is allowed.
/// * Every run whose key is in any results table of `dir` (whatever shard
///   wrote it) is skipped, so rerunning after a crash, a kill or failures
///   finishes the rest and never duplicates a row.
/// * The rest run `jobs` at a time; each finished run is appended at once
///   to `results.csv` (`results-shard-I-of-N.csv` for a shard) by one
///   writer thread, crash-safely. A failed run goes to `failures.csv`
///   (`failures-shard-I-of-N.csv`) instead and is retried next time.
/// * Every finished or failed run also gets a line in `stamps.csv`
///   (`stamps-shard-I-of-N.csv`; [`table::stamps_file_name`]): when it
///   began and ended, so the search's wall time can be told.
/// * `progress(done, total)` is called on this thread, first with the
///   skipped count, then after every run (done counts failures too).
///
/// Two processes must not run the same shard into one directory at once.
pub fn run_search<E: SpecExtra>(
    spec: &SearchSpec<E>,
    dir: &Path,
    shard_of: Option<(usize, usize)>,
    jobs: usize,
    runner: &dyn Runner,
    progress: &dyn Fn(usize, usize),
) -> Result<SearchSummary, SearchError> {
    spec.validate()?;
    if let Some((i, n)) = shard_of {
        check_shard(i, n)?;
    }
    if jobs == 0 {
        return Err(SearchError::Jobs);
    }
    std::fs::create_dir_all(dir).map_err(io_err(dir))?;
    record_spec(dir, spec)?;

    let results_file = dir.join(table::results_file_name(shard_of));
    let failures_file = dir.join(table::failures_file_name(shard_of));
    let paths = runner.path_names();
    check_paths(&results_file, &paths)?;
    let mut results = Appender::open(&results_file, &csv_line(&header_fields(&paths)))?;

    // What is done already, in any table of the directory.
    let all = spec.runs();
    let expected_seed: HashMap<String, u64> = all.iter().map(|r| (r.key(), r.seed)).collect();
    let mut done = std::collections::HashSet::new();
    for file in table::result_files(dir)? {
        let t = Table::read(&file)?;
        if !t.rows.is_empty() && t.paths != paths {
            return Err(SearchError::Paths {
                file,
                message: format!(
                    "this table has paths {:?}, the runner evaluates {paths:?}",
                    t.paths
                ),
            });
        }
        for row in t.rows {
            if let Some(&seed) = expected_seed.get(&row.key)
                && seed != row.seed
            {
                return Err(SearchError::SpecMismatch {
                    file,
                    field: format!("seed of {}", row.key),
                    recorded: row.seed.to_string(),
                    now: seed.to_string(),
                });
            }
            done.insert(row.key);
        }
    }

    let mine = match shard_of {
        Some((i, n)) => shard(&all, i, n)?,
        None => all,
    };
    let total = mine.len();
    let todo: Vec<RunSpec> = mine
        .into_iter()
        .filter(|r| !done.contains(&r.key()))
        .collect();
    let skipped = total - todo.len();
    tracing::info!(total, skipped, todo = todo.len(), jobs, dir = %dir.display(), "search");
    progress(skipped, total);

    let mut failures: Option<Appender> = None;
    let mut summary = SearchSummary {
        total,
        skipped,
        succeeded: 0,
        failed: Vec::new(),
        results_file: results_file.clone(),
        failures_file: failures_file.clone(),
    };
    let mut write_error: Option<SearchError> = None;
    let next = AtomicUsize::new(0);
    let stop = AtomicBool::new(false);
    let mut stamps = Appender::open(
        &dir.join(table::stamps_file_name(shard_of)),
        table::STAMPS_HEADER,
    )?;
    let (tx, rx) = mpsc::channel::<(usize, Result<RunOutcome, String>, (f64, f64))>();
    std::thread::scope(|s| {
        for _ in 0..jobs.min(todo.len()) {
            let tx = tx.clone();
            let (todo, next, stop) = (&todo, &next, &stop);
            s.spawn(move || {
                while !stop.load(Ordering::Relaxed) {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    let Some(run) = todo.get(i) else { break };
                    let started = unix_seconds();
                    let res = catch_unwind(AssertUnwindSafe(|| runner.run(run)))
                        .unwrap_or_else(|p| Err(panic_message(p)));
                    if tx.send((i, res, (started, unix_seconds()))).is_err() {
                        break;
                    }
                }
            });
        }
        drop(tx);
        let mut finished = skipped;
        for (i, res, (started, finished_at)) in rx {
            let run = &todo[i];
            let key = run.key();
            let status = if res.is_ok() { "ok" } else { "failed" };
            let res = res.and_then(|o| {
                if o.paths.len() == paths.len() {
                    Ok(o)
                } else {
                    Err(format!(
                        "the runner returned {} path results for {} paths {paths:?}",
                        o.paths.len(),
                        paths.len()
                    ))
                }
            });
            let written = match res {
                Ok(outcome) => {
                    let row = Row {
                        key: key.clone(),
                        optimizer: run.optimizer.clone(),
                        activation: run.activation.clone(),
                        loss: run.loss.clone(),
                        repeat: run.repeat,
                        seed: run.seed,
                        outcome,
                    };
                    tracing::info!(key = %key, "run finished");
                    summary.succeeded += 1;
                    results.append(&csv_line(&row.fields()))
                }
                Err(message) => {
                    tracing::warn!(key = %key, %message, "run failed");
                    summary.failed.push((key.clone(), message.clone()));
                    let app = match failures.take() {
                        Some(a) => Ok(a),
                        None => Appender::open(&failures_file, "key,message"),
                    };
                    app.and_then(|mut a| {
                        let r = a.append(&failure_line(&key, &message));
                        failures = Some(a);
                        r
                    })
                }
            };
            // The stamp after the row: a stamp never names a run whose row
            // was lost.
            let written = written.and_then(|()| {
                stamps.append(&format!("{key},{started:.3},{finished_at:.3},{status}"))
            });
            if let Err(e) = written {
                // Stop handing out runs; those in flight finish and are lost
                // (a rerun redoes them).
                stop.store(true, Ordering::Relaxed);
                write_error.get_or_insert(e);
                continue;
            }
            finished += 1;
            progress(finished, total);
        }
    });
    match write_error {
        Some(e) => Err(e),
        None => Ok(summary),
    }
}
