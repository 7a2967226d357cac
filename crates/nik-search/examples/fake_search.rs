//! `nik search` with the deterministic fake runner, for the Slurm CI test
//! (scripts/slurm-ci.sh) and for trying the orchestration without training:
//!
//! ```text
//! fake_search [SEARCH ARGS]                      run the search (or --shard I/N of it)
//! fake_search slurm --shards N [--cpus C] [--job-name X] [--output PAT]
//!             [--partition P] [--time T] [SEARCH ARGS]   print an sbatch job-array script
//! fake_search merge DIR [--out FILE]             merge DIR's tables (default DIR/merged.csv)
//! fake_search compare A B                        PASS if equal but for train_seconds (exit 1 if not)
//! fake_search report DIR OUT                     heat maps and summary.md
//!
//! SEARCH ARGS: --out DIR (required) --robot R --optimizers a,b --activations a,b
//!   --losses a,b --repeats N --seed S --epochs E --shard I/N --jobs J
//!   --sleep-ms M (per run) --fail KEY (repeatable)
//! ```
//!
//! A and B of `compare` are results files or directories (merged).

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Duration;

use nik_search::fake::FakeRunner;
use nik_search::{
    SearchSpec, SlurmOptions, TIMING_COLUMN, Table, merge, parse_shard, report, run_search,
    slurm_script, table_difference,
};

struct Search {
    spec: SearchSpec,
    out: PathBuf,
    shard: Option<(usize, usize)>,
    jobs: usize,
    runner: FakeRunner,
}

fn list(v: &str) -> Vec<String> {
    v.split(',')
        .map(|s| s.trim().to_string())
        .filter(|s| !s.is_empty())
        .collect()
}

fn number<T: std::str::FromStr>(flag: &str, v: &str) -> Result<T, String> {
    v.parse().map_err(|_| format!("{flag} {v:?}: not a number"))
}

fn parse_search(args: &[String]) -> Result<Search, String> {
    let mut spec = SearchSpec::default_grid("sim");
    let mut out = None;
    let mut shard = None;
    let mut jobs = 1;
    let mut runner = FakeRunner::default();
    let mut it = args.iter();
    while let Some(flag) = it.next() {
        let mut value = || {
            it.next()
                .cloned()
                .ok_or_else(|| format!("{flag} needs a value"))
        };
        match flag.as_str() {
            "--out" => out = Some(PathBuf::from(value()?)),
            "--robot" => spec.robot = value()?,
            "--optimizers" => spec.optimizers = list(&value()?),
            "--activations" => spec.activations = list(&value()?),
            "--losses" => spec.losses = list(&value()?),
            "--repeats" => spec.repeats = number(flag, &value()?)?,
            "--seed" => spec.base_seed = number(flag, &value()?)?,
            "--epochs" => spec.epochs = Some(number(flag, &value()?)?),
            "--shard" => shard = Some(parse_shard(&value()?).map_err(|e| e.to_string())?),
            "--jobs" => jobs = number(flag, &value()?)?,
            "--sleep-ms" => runner.sleep = Duration::from_millis(number(flag, &value()?)?),
            "--fail" => runner.fail_keys.push(value()?),
            other => return Err(format!("unknown argument {other:?}")),
        }
    }
    spec.validate().map_err(|e| e.to_string())?;
    let out = out.ok_or("--out DIR is required")?;
    Ok(Search {
        spec,
        out,
        shard,
        jobs,
        runner,
    })
}

fn search(args: &[String]) -> Result<(), String> {
    let s = parse_search(args)?;
    let sum = run_search(&s.spec, &s.out, s.shard, s.jobs, &s.runner, &|_, _| {})
        .map_err(|e| e.to_string())?;
    println!(
        "{}: {} runs, {} skipped, {} done, {} failed",
        sum.results_file.display(),
        sum.total,
        sum.skipped,
        sum.succeeded,
        sum.failed.len()
    );
    Ok(())
}

fn slurm(args: &[String]) -> Result<(), String> {
    let exe = std::env::current_exe().map_err(|e| format!("current_exe: {e}"))?;
    let cwd = std::env::current_dir().map_err(|e| format!("current_dir: {e}"))?;
    let mut opts = SlurmOptions {
        program: vec![exe.to_string_lossy().into_owned()],
        job_name: "nik-fake-search".into(),
        chdir: Some(cwd),
        ..SlurmOptions::default()
    };
    let mut shards = None;
    let mut rest = Vec::new();
    let mut it = args.iter();
    while let Some(flag) = it.next() {
        let mut value = || {
            it.next()
                .cloned()
                .ok_or_else(|| format!("{flag} needs a value"))
        };
        match flag.as_str() {
            "--shards" => shards = Some(number::<usize>(flag, &value()?)?),
            "--cpus" => opts.cpus_per_task = number(flag, &value()?)?,
            "--job-name" => opts.job_name = value()?,
            "--output" => opts.output = value()?,
            "--partition" => opts.partition = Some(value()?),
            "--time" => opts.time = Some(value()?),
            _ => {
                rest.push(flag.clone());
                if flag.starts_with("--") {
                    rest.push(value()?);
                }
            }
        }
    }
    parse_search(&rest)?; // refuse arguments the tasks would refuse
    let shards = shards.ok_or("--shards N is required")?;
    print!(
        "{}",
        slurm_script(&rest, shards, &opts).map_err(|e| e.to_string())?
    );
    Ok(())
}

fn load(p: &Path) -> Result<Table, String> {
    if p.is_dir() {
        merge(&[p])
    } else {
        Table::read(p)
    }
    .map_err(|e| e.to_string())
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let result = match args.first().map(String::as_str) {
        Some("slurm") => slurm(&args[1..]),
        Some("merge") => (|| {
            let dir = PathBuf::from(args.get(1).ok_or("merge DIR [--out FILE]")?);
            let out = match (args.get(2).map(String::as_str), args.get(3)) {
                (Some("--out"), Some(f)) => PathBuf::from(f),
                (None, _) => dir.join(nik_search::MERGED_FILE),
                _ => return Err("merge DIR [--out FILE]".to_string()),
            };
            let t = merge(&[&dir]).map_err(|e| e.to_string())?;
            t.write(&out).map_err(|e| e.to_string())?;
            println!("{}: {} rows", out.display(), t.rows.len());
            Ok(())
        })(),
        Some("compare") => (|| {
            let (a, b) = match (args.get(1), args.get(2)) {
                (Some(a), Some(b)) => (load(Path::new(a))?, load(Path::new(b))?),
                _ => return Err("compare A B".to_string()),
            };
            match table_difference(&a, &b, &[TIMING_COLUMN]) {
                None => {
                    println!(
                        "PASS: {} rows equal in every column but {TIMING_COLUMN}",
                        a.rows.len()
                    );
                    Ok(())
                }
                Some(d) => Err(format!("FAIL: {d}")),
            }
        })(),
        Some("report") => (|| {
            let (dir, out) = match (args.get(1), args.get(2)) {
                (Some(d), Some(o)) => (PathBuf::from(d), PathBuf::from(o)),
                _ => return Err("report DIR OUT".to_string()),
            };
            let r = report(&dir, &out).map_err(|e| e.to_string())?;
            println!(
                "{}: {} runs, {} heat maps",
                r.summary_md.display(),
                r.runs,
                r.heatmaps.len()
            );
            Ok(())
        })(),
        _ => search(&args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("fake_search: {e}");
            ExitCode::FAILURE
        }
    }
}
