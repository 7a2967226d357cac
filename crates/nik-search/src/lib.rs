//! Orchestration of nik's grid search (the report's optimizers ×
//! activations × losses, repeated with distinct seeds): the run list and
//! its seeds, shards for job arrays, a resumable crash-safe results table,
//! merging shard tables, the report (heat maps and `summary.md`) and Slurm
//! job-array scripts.
//!
//! The work of a run (training a network, evaluating it on the paths) is
//! injected through the [`Runner`] trait; this crate must not depend on
//! burn, `nik-train`, `nik-eval` or `nik-data`, so that the orchestration is
//! tested in milliseconds with [`fake::FakeRunner`]. It draws through
//! `nik-plot` only.
//!
//! A search directory holds `search.json` (the [`SearchSpec`]), one results
//! table per writer (`results.csv`, or `results-shard-I-of-N.csv` per
//! shard), failures tables alike, and after [`write_merged`] `merged.csv`.

mod error;
pub mod fake;
mod fsutil;
mod report;
mod run;
mod slurm;
mod spec;
mod table;

pub use error::{Conflict, SearchError};
pub use report::{
    BestConfig, ConfigStats, Incomplete, PathStats, ReportSummary, RunStats, SEED_TABLE_4_1,
    SeedChoice, aggregate, best_per_path, report, run_stats, seed_choices,
};
pub use run::{Runner, SearchSummary, read_failures, run_search};
pub use slurm::{SlurmOptions, shell_quote, slurm_script};
pub use spec::{
    GridNames, RunSpec, SPEC_FILE, SearchSpec, SpecExtra, check_resumable, check_shard,
    parse_shard, read_spec, run_seed, shard,
};
pub use table::{
    FIXED_COLUMNS, MERGED_FILE, PATH_COLUMNS, PathMetrics, Row, RunOutcome, STAMPS_HEADER,
    TIMING_COLUMN, Table, failures_file_name, header_fields, merge, result_files,
    results_file_name, stamps_file_name, table_difference, tables_equal_ignoring, write_merged,
};
