//! A Slurm job-array script that runs a search as N shards.

use std::fmt::Write as _;
use std::path::PathBuf;

use crate::error::SearchError;

/// `#SBATCH` settings and the command of a [`slurm_script`].
#[derive(Debug, Clone, PartialEq)]
pub struct SlurmOptions {
    /// The command before the search arguments, e.g. the absolute path of
    /// `nik` and `search` (an absolute path: tasks run on other nodes,
    /// maybe with another `PATH`).
    pub program: Vec<String>,
    pub job_name: String,
    pub cpus_per_task: usize,
    /// `--output` pattern (`%A` = array job id, `%a` = task id).
    pub output: String,
    pub partition: Option<String>,
    /// `--time` limit per task, e.g. `"04:00:00"`.
    pub time: Option<String>,
    /// `--mem` per task, e.g. `"8G"`.
    pub mem: Option<String>,
    /// `--chdir` of every task (default: the directory sbatch ran in).
    pub chdir: Option<PathBuf>,
    /// More directives, each the text after `#SBATCH ` (e.g. `--gres=gpu:1`).
    pub extra_directives: Vec<String>,
}

impl Default for SlurmOptions {
    fn default() -> Self {
        SlurmOptions {
            program: vec!["nik".into(), "search".into()],
            job_name: "nik-search".into(),
            cpus_per_task: 1,
            output: "nik-search-%A_%a.out".into(),
            partition: None,
            time: None,
            mem: None,
            chdir: None,
            extra_directives: Vec::new(),
        }
    }
}

/// `s` as one POSIX shell word: unchanged when it is made of characters
/// no shell treats specially, else in single quotes (a `'` written `'\''`).
pub fn shell_quote(s: &str) -> String {
    let plain = |c: char| c.is_ascii_alphanumeric() || "_@%+=:,./-".contains(c);
    if !s.is_empty() && s.chars().all(plain) {
        s.to_string()
    } else {
        format!("'{}'", s.replace('\'', r"'\''"))
    }
}

/// A directive value sbatch reads as one word.
fn directive_value(name: &str, v: &str) -> Result<(), SearchError> {
    if v.is_empty()
        || v.chars()
            .any(|c| c.is_whitespace() || c.is_control() || c == '"' || c == '\'')
    {
        return Err(SearchError::Slurm(format!(
            "{name} {v:?}: must be one word without spaces, quotes or control characters"
        )));
    }
    Ok(())
}

/// An sbatch script running the search as a job array of `shards` tasks,
/// `--array=0-{shards-1}`: task I runs
/// `<program> <args> --shard I/<shards>` (each word shell-quoted).
///
/// The shard count is the one the script was made for, not
/// `$SLURM_ARRAY_TASK_COUNT`: resubmitting some tasks
/// (`sbatch --array=3,7 script`, e.g. after a timeout) gives a smaller
/// task count, which must not change the partition. The script compares
/// the count (`$SLURM_ARRAY_TASK_COUNT`, or `$SLURM_ARRAY_TASK_MAX + 1`
/// where a Slurm older than 18.08 lacks it) and notes a difference.
/// Rerunning a task is safe: finished runs are skipped.
///
/// Errors: `shards == 0`; a `--shard` already in `args`; arguments with NUL
/// bytes; directive values with spaces, quotes or newlines.
pub fn slurm_script(
    args: &[String],
    shards: usize,
    options: &SlurmOptions,
) -> Result<String, SearchError> {
    if shards == 0 {
        return Err(SearchError::Slurm(
            "0 shards: at least one array task is needed".into(),
        ));
    }
    if options.program.is_empty() {
        return Err(SearchError::Slurm("no program to run".into()));
    }
    if options.cpus_per_task == 0 {
        return Err(SearchError::Slurm(
            "--cpus-per-task 0: at least one CPU is needed".into(),
        ));
    }
    for a in options.program.iter().chain(args) {
        if a.contains('\0') {
            return Err(SearchError::Slurm(format!(
                "argument {a:?} contains a NUL byte"
            )));
        }
    }
    if let Some(a) = args
        .iter()
        .find(|a| *a == "--shard" || a.starts_with("--shard="))
    {
        return Err(SearchError::Slurm(format!(
            "argument {a:?}: the script adds --shard itself, one per array task"
        )));
    }
    directive_value("--job-name", &options.job_name)?;
    directive_value("--output", &options.output)?;
    let mut directives = vec![
        format!("--job-name={}", options.job_name),
        format!("--array=0-{}", shards - 1),
        format!("--cpus-per-task={}", options.cpus_per_task),
        format!("--output={}", options.output),
    ];
    for (name, v) in [
        ("--partition", &options.partition),
        ("--time", &options.time),
        ("--mem", &options.mem),
    ] {
        if let Some(v) = v {
            directive_value(name, v)?;
            directives.push(format!("{name}={v}"));
        }
    }
    if let Some(d) = &options.chdir {
        let d = d
            .to_str()
            .ok_or_else(|| SearchError::Slurm(format!("--chdir {d:?} is not UTF-8")))?;
        directive_value("--chdir", d)?;
        directives.push(format!("--chdir={d}"));
    }
    for d in &options.extra_directives {
        if d.is_empty() || d.chars().any(|c| c.is_control()) {
            return Err(SearchError::Slurm(format!(
                "directive {d:?} is empty or has a newline or control character"
            )));
        }
        directives.push(d.clone());
    }

    let command: Vec<String> = options
        .program
        .iter()
        .chain(args)
        .map(|a| shell_quote(a))
        .collect();
    let mut s = String::new();
    let _ = writeln!(s, "#!/bin/bash");
    let _ = writeln!(
        s,
        "# nik grid search as a Slurm job array of {shards} tasks; task I runs shard I/{shards}."
    );
    let _ = writeln!(
        s,
        "# Submit with: sbatch <this file>. Resubmitting all or some tasks"
    );
    let _ = writeln!(
        s,
        "# (sbatch --array=2,5 <this file>) is safe: finished runs are skipped."
    );
    for d in &directives {
        let _ = writeln!(s, "#SBATCH {d}");
    }
    let _ = writeln!(s, "set -euo pipefail");
    let _ = writeln!(s, "shards={shards}");
    let _ = writeln!(s, "if [ -z \"${{SLURM_ARRAY_TASK_ID:-}}\" ]; then");
    let _ = writeln!(
        s,
        "  echo \"SLURM_ARRAY_TASK_ID is unset: submit this script with sbatch\" >&2"
    );
    let _ = writeln!(s, "  exit 2");
    let _ = writeln!(s, "fi");
    let _ = writeln!(s, "count=\"${{SLURM_ARRAY_TASK_COUNT:-}}\"");
    let _ = writeln!(
        s,
        "if [ -z \"$count\" ] && [ -n \"${{SLURM_ARRAY_TASK_MAX:-}}\" ]; then"
    );
    let _ = writeln!(s, "  count=$((SLURM_ARRAY_TASK_MAX + 1))");
    let _ = writeln!(s, "fi");
    let _ = writeln!(s, "if [ \"$count\" != \"$shards\" ]; then");
    let _ = writeln!(
        s,
        "  echo \"note: ${{count:-an unknown number of}} array tasks, but the search is split in $shards shards (a resubmitted subset?): running shard $SLURM_ARRAY_TASK_ID/$shards\" >&2"
    );
    let _ = writeln!(s, "fi");
    let _ = writeln!(
        s,
        "exec {} --shard \"$SLURM_ARRAY_TASK_ID/$shards\"",
        command.join(" ")
    );
    Ok(s)
}
