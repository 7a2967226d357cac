use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use clap::{Args, Subcommand};
use nik_infer::Activation;
use nik_kinematics::Robot;
use nik_search::SlurmOptions;
use nik_study::Study;
use nik_train::{LossKind, OptimizerKind};
use tracing::{info, warn};

use super::load_robot;
use crate::args::GridDataArgs;
use crate::training::TrainSettings;

/// `nik search`: the seed's grid search, resumable, shardable.
#[derive(Debug, Args)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct SearchCommand {
    #[command(subcommand)]
    sub: Option<SearchSub>,
    #[command(flatten)]
    run: SearchArgs,
}

#[derive(Debug, Subcommand)]
enum SearchSub {
    /// Print an sbatch job-array script whose tasks each run one shard.
    Slurm(Box<SlurmArgs>),
    /// Merge the results tables (shards) in DIR into DIR/merged.csv.
    Merge { dirs: Vec<PathBuf> },
    /// Heat maps per path and optimizer and summary.md with the best configurations.
    Report {
        dir: PathBuf,
        /// Output folder (default: DIR/report).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Compare two results tables (or search folders) in every column but the timings.
    Compare { a: PathBuf, b: PathBuf },
}

#[derive(Debug, Clone, Args)]
pub struct SearchArgs {
    /// Preset name, TOML robot file or URDF file (`.urdf`).
    #[arg(default_value = "sim")]
    robot: String,
    #[command(flatten)]
    ends: crate::args::ChainEnds,
    /// Search folder: search.json, results tables, failures.
    #[arg(long, value_name = "DIR", required = true)]
    out: Option<PathBuf>,
    /// Optimizers to search (sgd, rmsprop, adam, nadam).
    #[arg(long, value_delimiter = ',', default_value = "sgd,rmsprop,adam,nadam")]
    optimizers: Vec<OptimizerKind>,
    /// Hidden activations to search (relu, tanh, swish, sigmoid).
    #[arg(long, value_delimiter = ',', default_value = "relu,tanh,swish,sigmoid")]
    activations: Vec<Activation>,
    /// Losses to search (mse, mae, huber, log_cosh).
    #[arg(long, value_delimiter = ',', default_value = "mse,mae,huber,log_cosh")]
    losses: Vec<LossKind>,
    /// Trainings per configuration, with distinct seeds.
    #[arg(long, default_value_t = 10)]
    repeats: usize,
    /// Base seed of the runs' seeds.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Training settings of every run; all of them are part of the
    /// search's identity in search.json.
    #[command(flatten)]
    settings: TrainSettings,
    /// The dataset every run trains on (seeded with --seed).
    #[command(flatten)]
    data: GridDataArgs,
    /// Trainings at a time (default: one per core).
    #[arg(long)]
    jobs: Option<usize>,
    /// Threads per training. Part of the search's identity: results are
    /// bit-identical only for the same value.
    #[arg(long, default_value_t = 1)]
    train_threads: usize,
    /// Run only shard I of N (0-based), into its own results file.
    #[arg(long, value_name = "I/N")]
    shard: Option<String>,
}

#[derive(Debug, Args)]
struct SlurmArgs {
    /// Array tasks (shards).
    #[arg(long)]
    shards: usize,
    /// CPUs per task (also its trainings at a time).
    #[arg(long, default_value_t = 2)]
    cpus: usize,
    #[arg(long, default_value = "nik-search")]
    job_name: String,
    /// Log file pattern (%A job id, %a task id).
    #[arg(long, default_value = "nik-search-%A_%a.out")]
    output: String,
    #[arg(long)]
    partition: Option<String>,
    /// Time limit per task, e.g. 04:00:00.
    #[arg(long)]
    time: Option<String>,
    /// Memory per task, e.g. 8G.
    #[arg(long)]
    mem: Option<String>,
    #[command(flatten)]
    search: SearchArgs,
}

impl SearchArgs {
    /// The study these flags describe, on `robot`.
    fn study(&self, robot: Robot) -> Study {
        Study {
            robot,
            optimizers: self.optimizers.clone(),
            activations: self.activations.clone(),
            losses: self.losses.clone(),
            repeats: self.repeats,
            base_seed: self.seed,
            base: self.settings.config(self.train_threads),
            grid: self.data.grid,
            samples: self.data.samples,
            eps: self.data.eps,
        }
    }

    /// The arguments that reproduce this search (for job scripts), without --shard/--jobs.
    fn to_args(&self) -> Vec<String> {
        let mut a = vec![self.robot.clone()];
        a.extend(self.ends.to_args());
        let mut push = |k: &str, v: String| {
            a.push(k.to_string());
            a.push(v);
        };
        let join = |v: Vec<String>| v.join(",");
        if let Some(out) = &self.out {
            push("--out", out.display().to_string());
        }
        push(
            "--optimizers",
            join(self.optimizers.iter().map(|o| o.to_string()).collect()),
        );
        push(
            "--activations",
            join(self.activations.iter().map(|o| o.to_string()).collect()),
        );
        push(
            "--losses",
            join(self.losses.iter().map(|o| o.to_string()).collect()),
        );
        push("--repeats", self.repeats.to_string());
        push("--seed", self.seed.to_string());
        let t = &self.settings;
        push("--protocol", t.protocol.to_string());
        if let Some(v) = t.lr {
            push("--lr", v.to_string());
        }
        if let Some(v) = t.schedule {
            push("--schedule", v.to_string());
        }
        if let Some(v) = t.epochs {
            push("--epochs", v.to_string());
        }
        if let Some(v) = t.batch {
            push("--batch", v.to_string());
        }
        if let Some(v) = t.patience {
            push("--patience", v.to_string());
        }
        if let Some(v) = t.min_delta {
            push("--min-delta", v.to_string());
        }
        if let Some(v) = &t.hidden {
            push("--hidden", join(v.iter().map(|w| w.to_string()).collect()));
        }
        if let Some(v) = t.output_mode {
            push("--output-mode", v.to_string());
        }
        if let Some(v) = t.early_stopping {
            push("--early-stopping", v.to_string());
        }
        if let Some(v) = t.rows {
            push("--rows", v.to_string());
        }
        if let Some(v) = t.fresh_rows {
            push("--fresh-rows", v.to_string());
        }
        if let Some(v) = &t.fresh_eps {
            push(
                "--fresh-eps",
                join(v.iter().map(|w| w.to_string()).collect()),
            );
        }
        if let Some(v) = t.ema {
            push("--ema", v.to_string());
        }
        if let Some(v) = t.position_loss {
            push("--position-loss", v.to_string());
        }
        push("--grid", self.data.grid.to_string());
        push("--samples", self.data.samples.to_string());
        push("--eps", self.data.eps.to_string());
        push("--train-threads", self.train_threads.to_string());
        a
    }
}

pub fn run(cmd: SearchCommand, quiet: bool) -> Result<()> {
    match cmd.sub {
        None => search(cmd.run, quiet),
        Some(SearchSub::Slurm(args)) => slurm(*args),
        Some(SearchSub::Merge { dirs }) => {
            anyhow::ensure!(!dirs.is_empty(), "give at least one search folder");
            let table = nik_search::merge(&dirs)?;
            let out = dirs[0].join(nik_search::MERGED_FILE);
            table.write(&out)?;
            info!("merged {} rows into {}", table.rows.len(), out.display());
            println!("{}", out.display());
            Ok(())
        }
        Some(SearchSub::Report { dir, out }) => {
            let out = out.unwrap_or_else(|| dir.join("report"));
            let summary = nik_search::report(&dir, &out)?;
            info!(
                "{} runs, {} heat maps",
                summary.runs,
                summary.heatmaps.len()
            );
            println!("{}", summary.summary_md.display());
            Ok(())
        }
        Some(SearchSub::Compare { a, b }) => {
            let (ta, tb) = (nik_search::merge(&[&a])?, nik_search::merge(&[&b])?);
            match nik_search::table_difference(&ta, &tb, &[nik_search::TIMING_COLUMN]) {
                None => {
                    println!(
                        "PASS: {} rows equal in every column but {}",
                        ta.rows.len(),
                        nik_search::TIMING_COLUMN
                    );
                    Ok(())
                }
                Some(diff) => bail!("tables differ: {diff}"),
            }
        }
    }
}

fn search(args: SearchArgs, quiet: bool) -> Result<()> {
    let study = args.study(load_robot(&args.robot, &args.ends)?);
    let dir = args.out.clone().context("--out DIR is required")?;
    let spec = study.spec();
    study.validate()?;
    nik_search::check_resumable(&dir, &spec)?;
    let shard = args
        .shard
        .as_deref()
        .map(nik_search::parse_shard)
        .transpose()?;
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let jobs = args
        .jobs
        .unwrap_or((cores / args.train_threads.max(1)).max(1));
    if jobs == 0 {
        bail!("--jobs must be at least 1");
    }
    let runner = study.into_runner()?;
    std::fs::create_dir_all(&dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let bar = crate::progress::bar(quiet, 0, "search runs");
    let progress = |done: usize, total: usize| {
        bar.set_length(total as u64);
        bar.set_position(done as u64);
    };
    let summary = nik_search::run_search(&spec, &dir, shard, jobs, &runner, &progress)?;
    bar.finish_and_clear();
    for (key, message) in &summary.failed {
        warn!("run {key} failed: {message}");
    }
    info!(
        "{} runs: {} already done, {} finished now, {} failed -> {}",
        summary.total,
        summary.skipped,
        summary.succeeded,
        summary.failed.len(),
        summary.results_file.display()
    );
    if !summary.failed.is_empty() {
        bail!(
            "{} runs failed (see {}); rerun to retry them",
            summary.failed.len(),
            summary.failures_file.display()
        );
    }
    Ok(())
}

fn slurm(args: SlurmArgs) -> Result<()> {
    let exe = std::env::current_exe().context("cannot find the nik executable")?;
    let mut search_args = args.search.to_args();
    search_args.push("--jobs".into());
    search_args.push(
        (args.cpus / args.search.train_threads.max(1))
            .max(1)
            .to_string(),
    );
    let options = SlurmOptions {
        program: vec![exe.display().to_string(), "search".into()],
        job_name: args.job_name,
        cpus_per_task: args.cpus,
        output: args.output,
        partition: args.partition,
        time: args.time,
        mem: args.mem,
        chdir: std::env::current_dir().ok(),
        ..SlurmOptions::default()
    };
    print!(
        "{}",
        nik_search::slurm_script(&search_args, args.shards, &options)?
    );
    Ok(())
}
