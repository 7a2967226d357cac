//! Behaviour of the orchestration with the deterministic fake runner.
//!
//! Over 600 lines on purpose: every orchestration behaviour (resume,
//! shards, merge, refusals) against the one wrapped fake runner defined here.

use std::collections::{BTreeSet, HashSet};
use std::path::Path;
use std::sync::Mutex;
use std::time::Duration;

use nik_search::fake::FakeRunner;
use nik_search::*;

fn small_spec() -> SearchSpec {
    let v = |s: &[&str]| s.iter().map(|x| x.to_string()).collect();
    SearchSpec {
        robot: "sim".into(),
        optimizers: v(&["sgd", "adam"]),
        activations: v(&["relu", "tanh", "swish"]),
        losses: v(&["mse", "mae"]),
        repeats: 3,
        base_seed: 42,
        epochs: Some(5),
        extra: serde_json::json!({"lr": 0.001}),
    }
}

fn quiet(_: usize, _: usize) {}

/// A runner that records which keys it was asked to run.
struct Counting {
    inner: FakeRunner,
    seen: Mutex<Vec<String>>,
}

impl Counting {
    fn new(inner: FakeRunner) -> Self {
        Counting {
            inner,
            seen: Mutex::new(Vec::new()),
        }
    }
    fn seen(&self) -> Vec<String> {
        let mut v = self.seen.lock().unwrap().clone();
        v.sort();
        v
    }
}

impl Runner for Counting {
    fn path_names(&self) -> Vec<String> {
        self.inner.path_names()
    }
    fn run(&self, run: &RunSpec) -> Result<RunOutcome, String> {
        self.seen.lock().unwrap().push(run.key());
        self.inner.run(run)
    }
}

/// The table a search must produce: the fake runner's oracle for every run.
fn oracle(spec: &SearchSpec, runner: &FakeRunner) -> Table {
    let rows = spec
        .runs()
        .iter()
        .map(|r| Row {
            key: r.key(),
            optimizer: r.optimizer.clone(),
            activation: r.activation.clone(),
            loss: r.loss.clone(),
            repeat: r.repeat,
            seed: r.seed,
            outcome: runner.outcome(r),
        })
        .collect();
    Table {
        paths: runner.paths.clone(),
        rows,
    }
}

#[test]
fn run_list_size_order_keys_and_seeds() {
    let spec = SearchSpec::default_grid("sim");
    let runs = spec.runs();
    assert_eq!(runs.len(), 4 * 4 * 4 * 10);
    let (o, a, l) = (4, 4, 4);
    for (i, r) in runs.iter().enumerate() {
        assert_eq!(r.index, i);
        let oi = spec
            .optimizers
            .iter()
            .position(|x| *x == r.optimizer)
            .unwrap();
        let ai = spec
            .activations
            .iter()
            .position(|x| *x == r.activation)
            .unwrap();
        let li = spec.losses.iter().position(|x| *x == r.loss).unwrap();
        assert_eq!(
            i,
            ((r.repeat * o + oi) * a + ai) * l + li,
            "documented order"
        );
        assert_eq!(r.seed, run_seed(spec.base_seed, r.repeat));
    }
    assert_eq!(runs[0].key(), "sgd/relu/mse/r0");
    assert_eq!(runs[63].key(), "nadam/sigmoid/log_cosh/r0");
    let r = runs
        .iter()
        .find(|r| {
            r.optimizer == "adam" && r.activation == "swish" && r.loss == "mse" && r.repeat == 3
        })
        .unwrap();
    assert_eq!(r.key(), "adam/swish/mse/r3");
    let unique: HashSet<String> = runs.iter().map(RunSpec::key).collect();
    assert_eq!(unique.len(), runs.len());
    // One seed per repeat, the same for every configuration, distinct repeats.
    let seeds: BTreeSet<(usize, u64)> = runs.iter().map(|r| (r.repeat, r.seed)).collect();
    assert_eq!(seeds.len(), 10);
    assert_eq!(seeds.iter().map(|s| s.1).collect::<HashSet<_>>().len(), 10);
}

#[test]
fn seeds_are_splitmix64_outputs() {
    // Published SplitMix64 outputs for seed 0 (the xoshiro reference code).
    assert_eq!(run_seed(0, 0), 0xE220_A839_7B1D_CDAF);
    assert_eq!(run_seed(0, 1), 0x6E78_9E6A_A1B9_65F4);
    assert_eq!(run_seed(0, 2), 0x06C4_5D18_8009_454F);
    assert_ne!(run_seed(1, 0), run_seed(0, 0));
}

#[test]
fn spec_validation_names_the_field() {
    let mut s = small_spec();
    s.losses.push("mse".into());
    assert!(matches!(s.validate(), Err(SearchError::Spec { field, .. }) if field == "losses"));
    let mut s = small_spec();
    s.optimizers.clear();
    assert!(matches!(s.validate(), Err(SearchError::Spec { field, .. }) if field == "optimizers"));
    let mut s = small_spec();
    s.activations[0] = "re lu".into();
    assert!(matches!(s.validate(), Err(SearchError::Spec { field, .. }) if field == "activations"));
    let mut s = small_spec();
    s.repeats = 0;
    assert!(matches!(s.validate(), Err(SearchError::Spec { field, .. }) if field == "repeats"));
    assert!(small_spec().validate().is_ok());
}

#[test]
fn shards_partition_the_runs() {
    let runs = small_spec().runs();
    for n in [1, 2, 3, 4, 5, 7, 36, 50] {
        let mut all = Vec::new();
        let mut sizes = Vec::new();
        for i in 0..n {
            let s = shard(&runs, i, n).unwrap();
            // Order preserved within a shard.
            assert!(s.windows(2).all(|w| w[0].index < w[1].index));
            sizes.push(s.len());
            all.extend(s.into_iter().map(|r| r.index));
        }
        let distinct: HashSet<usize> = all.iter().copied().collect();
        assert_eq!(all.len(), runs.len(), "n = {n}: disjoint");
        assert_eq!(
            distinct,
            (0..runs.len()).collect(),
            "n = {n}: union is everything"
        );
        assert!(
            sizes.iter().max().unwrap() - sizes.iter().min().unwrap() <= 1,
            "n = {n}: balanced {sizes:?}"
        );
    }
    assert!(shard(&runs, 3, 3).is_err());
    assert!(shard(&runs, 0, 0).is_err());
}

#[test]
fn shard_text_parses_zero_based() {
    assert_eq!(parse_shard("2/4").unwrap(), (2, 4));
    assert_eq!(parse_shard("0/1").unwrap(), (0, 1));
    assert_eq!(parse_shard(" 3 / 4 ").unwrap(), (3, 4));
    for bad in ["4/4", "0/0", "a/4", "2", "-1/3", "1/-3", "", "1/2/3"] {
        let e = parse_shard(bad).unwrap_err();
        assert!(
            matches!(&e, SearchError::Shard { text, .. } if text == bad),
            "{bad:?}: {e}"
        );
    }
    let msg = parse_shard("4/4").unwrap_err().to_string();
    assert!(msg.contains("0-based") && msg.contains("4/4"), "{msg}");
}

#[test]
fn search_writes_the_oracle_and_resume_skips_finished_runs() {
    let dir = tempfile::tempdir().unwrap();
    let spec = small_spec();
    let runner = Counting::new(FakeRunner::default());
    let calls = Mutex::new(Vec::new());
    let s = run_search(&spec, dir.path(), None, 1, &runner, &|d, t| {
        calls.lock().unwrap().push((d, t))
    })
    .unwrap();
    assert_eq!(
        (s.total, s.skipped, s.succeeded, s.failed.len()),
        (36, 0, 36, 0)
    );
    let calls = calls.into_inner().unwrap();
    assert_eq!(calls.first(), Some(&(0, 36)));
    assert_eq!(calls.last(), Some(&(36, 36)));
    let t = Table::read(&dir.path().join("results.csv")).unwrap();
    assert_eq!(
        table_difference(&t, &oracle(&spec, &FakeRunner::default()), &[TIMING_COLUMN]),
        None
    );
    // Timings are real, so a comparison that includes them sees a difference.
    assert!(table_difference(&t, &oracle(&spec, &FakeRunner::default()), &[]).is_some());
    let spec_back = read_spec(dir.path()).unwrap().unwrap();
    assert_eq!(spec_back, spec);

    let again = Counting::new(FakeRunner::default());
    let s = run_search(&spec, dir.path(), None, 2, &again, &quiet).unwrap();
    assert_eq!((s.skipped, s.succeeded), (36, 0));
    assert!(again.seen().is_empty(), "nothing rerun");
    assert_eq!(
        Table::read(&dir.path().join("results.csv"))
            .unwrap()
            .rows
            .len(),
        36
    );
}

#[test]
fn failures_are_recorded_apart_and_retried() {
    let dir = tempfile::tempdir().unwrap();
    let spec = small_spec();
    let fail = vec![
        "adam/tanh/mae/r1".to_string(),
        "sgd/relu/mse/r0".to_string(),
    ];
    let runner = FakeRunner {
        fail_keys: fail.clone(),
        ..FakeRunner::default()
    };
    let s = run_search(&spec, dir.path(), None, 3, &runner, &quiet).unwrap();
    assert_eq!((s.succeeded, s.failed.len()), (34, 2));
    let t = Table::read(&dir.path().join("results.csv")).unwrap();
    assert!(fail.iter().all(|k| t.get(k).is_none()));
    let mut f = read_failures(dir.path()).unwrap();
    f.sort();
    assert_eq!(f.iter().map(|x| x.0.clone()).collect::<Vec<_>>(), fail);
    // The multi-line, comma- and quote-holding message stays one record.
    assert!(f[0].1.contains("\"diverged\", loss = NaN"), "{}", f[0].1);
    let text = std::fs::read_to_string(dir.path().join("failures.csv")).unwrap();
    assert_eq!(text.lines().count(), 3, "{text}");

    let retry = Counting::new(FakeRunner::default());
    let s = run_search(&spec, dir.path(), None, 1, &retry, &quiet).unwrap();
    assert_eq!((s.skipped, s.succeeded), (34, 2));
    assert_eq!(retry.seen(), fail);
    let t = Table::read(&dir.path().join("results.csv")).unwrap();
    assert_eq!(
        table_difference(&t, &oracle(&spec, &FakeRunner::default()), &[TIMING_COLUMN]),
        None
    );

    // Every attempt has its stamps: 36 in the first search (2 failed), the
    // 2 retries in the second, each ending no earlier than it began.
    let text = std::fs::read_to_string(dir.path().join(stamps_file_name(None))).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some(STAMPS_HEADER));
    let stamps: Vec<(String, f64, f64, String)> = lines
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            assert_eq!(f.len(), 4, "{l}");
            (
                f[0].into(),
                f[1].parse().unwrap(),
                f[2].parse().unwrap(),
                f[3].into(),
            )
        })
        .collect();
    assert_eq!(stamps.len(), 38);
    assert!(
        stamps.iter().all(|(_, a, b, _)| *a > 1.6e9 && b >= a),
        "{text}"
    );
    let failed: Vec<&str> = stamps
        .iter()
        .filter(|s| s.3 == "failed")
        .map(|s| s.0.as_str())
        .collect();
    let mut failed_sorted = failed.clone();
    failed_sorted.sort();
    assert_eq!(failed_sorted, fail);
    assert_eq!(stamps.iter().filter(|s| s.3 == "ok").count(), 36);
    let retried: BTreeSet<&str> = stamps[36..].iter().map(|s| s.0.as_str()).collect();
    assert_eq!(retried, fail.iter().map(String::as_str).collect());
}

#[test]
fn a_partial_last_line_is_dropped_and_rerun() {
    let dir = tempfile::tempdir().unwrap();
    let spec = small_spec();
    run_search(&spec, dir.path(), None, 1, &FakeRunner::default(), &quiet).unwrap();
    let file = dir.path().join("results.csv");
    let full = std::fs::read(&file).unwrap();
    // Cut into the middle of the last row, as a kill during its write would.
    let last_start = full[..full.len() - 1]
        .iter()
        .rposition(|&b| b == b'\n')
        .unwrap()
        + 1;
    let last_line = String::from_utf8(full[last_start..].to_vec()).unwrap();
    let last_key = last_line.split(',').next().unwrap().to_string();
    std::fs::write(&file, &full[..last_start + 25]).unwrap();

    let t = Table::read(&file).unwrap();
    assert_eq!(t.rows.len(), 35);
    assert!(t.get(&last_key).is_none());

    let again = Counting::new(FakeRunner::default());
    run_search(&spec, dir.path(), None, 1, &again, &quiet).unwrap();
    assert_eq!(again.seen(), vec![last_key]);
    let text = std::fs::read_to_string(&file).unwrap();
    assert!(text.ends_with('\n'));
    assert_eq!(
        text.lines().count(),
        37,
        "header + 36 rows, the partial one gone"
    );
    let t = Table::read(&file).unwrap();
    assert_eq!(
        table_difference(&t, &oracle(&spec, &FakeRunner::default()), &[TIMING_COLUMN]),
        None
    );

    // A partial header alone: the file is started again.
    let dir2 = tempfile::tempdir().unwrap();
    std::fs::write(dir2.path().join("results.csv"), b"key,optimi").unwrap();
    run_search(&spec, dir2.path(), None, 1, &FakeRunner::default(), &quiet).unwrap();
    assert_eq!(
        Table::read(&dir2.path().join("results.csv"))
            .unwrap()
            .rows
            .len(),
        36
    );
}

#[test]
fn concurrent_jobs_give_the_same_rows() {
    let spec = small_spec();
    let runner = FakeRunner {
        sleep: Duration::from_millis(2),
        ..FakeRunner::default()
    };
    let one = tempfile::tempdir().unwrap();
    let four = tempfile::tempdir().unwrap();
    run_search(&spec, one.path(), None, 1, &runner, &quiet).unwrap();
    let counting = Counting::new(runner.clone());
    let s = run_search(&spec, four.path(), None, 4, &counting, &quiet).unwrap();
    assert_eq!(s.succeeded, 36);
    let all: Vec<String> = {
        let mut k: Vec<String> = spec.runs().iter().map(RunSpec::key).collect();
        k.sort();
        k
    };
    assert_eq!(counting.seen(), all, "each run exactly once");
    let a = Table::read(&one.path().join("results.csv")).unwrap();
    let b = Table::read(&four.path().join("results.csv")).unwrap();
    assert_eq!(b.rows.len(), 36);
    assert_eq!(table_difference(&a, &b, &[TIMING_COLUMN]), None);
    assert!(tables_equal_ignoring(&a, &b, &["train_seconds"]));
}

#[test]
fn merged_shards_equal_a_single_run() {
    let spec = small_spec();
    let runner = FakeRunner::default();
    let single = tempfile::tempdir().unwrap();
    run_search(&spec, single.path(), None, 2, &runner, &quiet).unwrap();
    let whole = merge(&[single.path()]).unwrap();

    for n in [2, 3, 5] {
        // All shards into one directory, as a job array does.
        let shared = tempfile::tempdir().unwrap();
        for i in 0..n {
            let s = run_search(&spec, shared.path(), Some((i, n)), 1, &runner, &quiet).unwrap();
            assert_eq!(
                s.results_file,
                shared.path().join(format!("results-shard-{i}-of-{n}.csv"))
            );
        }
        assert_eq!(result_files(shared.path()).unwrap().len(), n);
        let (file, merged) = write_merged(shared.path()).unwrap();
        assert_eq!(merged.rows.len(), 36);
        assert_eq!(
            table_difference(&merged, &whole, &[TIMING_COLUMN]),
            None,
            "n = {n}"
        );
        assert_eq!(
            table_difference(&Table::read(&file).unwrap(), &merged, &[]),
            None,
            "merged.csv round trip"
        );
        // merged.csv is not itself a results table: merging again gives the same.
        assert_eq!(
            table_difference(&merge(&[shared.path()]).unwrap(), &merged, &[]),
            None
        );
    }

    // Shards in separate directories, merged by listing them.
    let dirs: Vec<tempfile::TempDir> = (0..3).map(|_| tempfile::tempdir().unwrap()).collect();
    for (i, d) in dirs.iter().enumerate() {
        run_search(&spec, d.path(), Some((i, 3)), 1, &runner, &quiet).unwrap();
    }
    let paths: Vec<&Path> = dirs.iter().map(|d| d.path()).collect();
    assert_eq!(
        table_difference(&merge(&paths).unwrap(), &whole, &[TIMING_COLUMN]),
        None
    );
}

#[test]
fn merge_drops_identical_duplicates_and_rejects_conflicts() {
    let spec = small_spec();
    let dir = tempfile::tempdir().unwrap();
    run_search(
        &spec,
        dir.path(),
        Some((0, 2)),
        1,
        &FakeRunner::default(),
        &quiet,
    )
    .unwrap();
    run_search(
        &spec,
        dir.path(),
        Some((1, 2)),
        1,
        &FakeRunner::default(),
        &quiet,
    )
    .unwrap();
    let shard0 = dir.path().join("results-shard-0-of-2.csv");
    // The same runs again under another layout (timings differ): dropped.
    let copy = dir.path().join("results-shard-0-of-4.csv");
    let text = std::fs::read_to_string(&shard0).unwrap();
    let retimed: String = text
        .lines()
        .enumerate()
        .map(|(i, l)| {
            let mut f: Vec<String> = l.split(',').map(String::from).collect();
            if i > 0 {
                f[7] = "123.5".into();
            }
            f.join(",") + "\n"
        })
        .collect();
    std::fs::write(&copy, &retimed).unwrap();
    assert_eq!(merge(&[dir.path()]).unwrap().rows.len(), 36);

    // A duplicate whose ISE differs is a conflict naming key and column.
    let mut lines: Vec<String> = retimed.lines().map(String::from).collect();
    let mut f: Vec<String> = lines[1].split(',').map(String::from).collect();
    let key = f[0].clone();
    f[11] = "0.5".into();
    lines[1] = f.join(",");
    std::fs::write(&copy, lines.join("\n") + "\n").unwrap();
    match merge(&[dir.path()]) {
        Err(SearchError::Conflict(c)) => {
            assert_eq!(c.key, key);
            assert_eq!(c.column, "circle_ise");
            assert!(c.second.ends_with("results-shard-0-of-4.csv"), "{c}");
        }
        other => panic!("expected a conflict, got {other:?}"),
    }
    let empty = tempfile::tempdir().unwrap();
    assert!(matches!(
        merge(&[empty.path()]),
        Err(SearchError::Empty { .. })
    ));
}

#[test]
fn a_different_search_in_the_same_directory_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let spec = small_spec();
    run_search(&spec, dir.path(), None, 1, &FakeRunner::default(), &quiet).unwrap();

    let mut other = spec.clone();
    other.base_seed = 7;
    let e = run_search(&other, dir.path(), None, 1, &FakeRunner::default(), &quiet).unwrap_err();
    assert!(
        matches!(&e, SearchError::SpecMismatch { field, .. } if field == "base_seed"),
        "{e}"
    );
    assert!(
        e.to_string().contains("base_seed") && e.to_string().contains("search.json"),
        "{e}"
    );

    let mut other = spec.clone();
    other.extra = serde_json::json!({"lr": 0.01});
    let e = run_search(&other, dir.path(), None, 1, &FakeRunner::default(), &quiet).unwrap_err();
    assert!(
        matches!(&e, SearchError::SpecMismatch { field, .. } if field == "extra.lr"),
        "{e}"
    );

    let mut other = spec.clone();
    other.robot = "real".into();
    let e = run_search(&other, dir.path(), None, 1, &FakeRunner::default(), &quiet).unwrap_err();
    assert!(
        matches!(&e, SearchError::SpecMismatch { field, .. } if field == "robot"),
        "{e}"
    );

    // Growing the grid changes no finished run: allowed, runs only the new ones.
    let mut grown = spec.clone();
    grown.repeats = 4;
    let c = Counting::new(FakeRunner::default());
    let s = run_search(&grown, dir.path(), None, 1, &c, &quiet).unwrap();
    assert_eq!((s.skipped, s.succeeded), (36, 12));
    assert!(c.seen().iter().all(|k| k.ends_with("/r3")));
    assert_eq!(read_spec(dir.path()).unwrap().unwrap().repeats, 4);

    // Other path names than the table's: refused.
    let paths = FakeRunner {
        paths: vec!["circle".into(), "line".into()],
        ..FakeRunner::default()
    };
    let mut more = grown.clone();
    more.repeats = 5;
    assert!(matches!(
        run_search(&more, dir.path(), None, 1, &paths, &quiet),
        Err(SearchError::Parse { .. } | SearchError::Paths { .. })
    ));
    assert!(matches!(
        run_search(&spec, dir.path(), None, 0, &FakeRunner::default(), &quiet),
        Err(SearchError::Jobs)
    ));
}

#[test]
fn report_draws_a_heatmap_per_path_and_names_the_best_configs() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("report");
    let spec = small_spec();
    let runner = FakeRunner {
        fail_keys: vec!["adam/relu/mse/r2".into()],
        ..FakeRunner::default()
    };
    run_search(&spec, dir.path(), Some((0, 2)), 1, &runner, &quiet).unwrap();
    run_search(&spec, dir.path(), Some((1, 2)), 1, &runner, &quiet).unwrap();
    let r = report(dir.path(), &out).unwrap();
    assert_eq!(r.runs, 35);
    assert_eq!(r.heatmaps.len(), 3, "one figure per path");
    for path in ["circle", "ellipse", "star"] {
        for ext in ["png", "svg"] {
            let f = out.join(format!("heatmap-{path}.{ext}"));
            let bytes = std::fs::read(&f).unwrap_or_else(|e| panic!("{}: {e}", f.display()));
            assert!(bytes.len() > 1000, "{}", f.display());
        }
        assert!(
            std::fs::read(out.join(format!("heatmap-{path}.png")))
                .unwrap()
                .starts_with(b"\x89PNG")
        );
        for opt in ["sgd", "adam"] {
            assert!(!out.join(format!("heatmap-{path}-{opt}.png")).exists());
        }
    }
    // The oracle: brute-force mean ISE over repeats from the fake's formula.
    let fake = FakeRunner::default();
    let md = std::fs::read_to_string(&r.summary_md).unwrap();
    assert!(md.contains("35 runs"), "{md}");
    assert!(
        md.contains("adam/relu/mse/r2"),
        "outstanding failure listed"
    );
    for (p, path) in fake.paths.iter().enumerate() {
        let mut best: Option<(f64, String)> = None;
        for o in &spec.optimizers {
            for a in &spec.activations {
                for l in &spec.losses {
                    let ises: Vec<f64> = spec
                        .runs()
                        .iter()
                        .filter(|r| &r.optimizer == o && &r.activation == a && &r.loss == l)
                        .filter(|r| !runner.fail_keys.contains(&r.key()))
                        .map(|r| fake.outcome(r).paths[p].ise)
                        .collect();
                    let m = ises.iter().sum::<f64>() / ises.len() as f64;
                    if best.as_ref().is_none_or(|b| m < b.0) {
                        best = Some((m, format!("| {path} | {o} | {a} | {l} | {m:.3e} ± ")));
                    }
                }
            }
        }
        let (_, line) = best.unwrap();
        assert!(md.contains(&line), "best for {path}: {line:?} not in\n{md}");
    }
    // The full table lists every configuration once, sorted by mean ISE.
    assert_eq!(r.configs.len(), 12);
    assert!(
        r.configs
            .windows(2)
            .all(|w| w[0].ise_over_paths <= w[1].ise_over_paths)
    );
    assert_eq!(
        md.lines()
            .filter(|l| l.starts_with("| ")
                && l.split('|')
                    .nth(1)
                    .is_some_and(|c| c.trim().parse::<usize>().is_ok()))
            .count(),
        12
    );
}

#[test]
fn slurm_script_has_the_array_and_shard_and_quotes_arguments() {
    let args: Vec<String> = [
        "--out",
        "runs/a b",
        "--seed",
        "7",
        "it's",
        "$HOME",
        "`id`",
        "semi;colon",
        "",
        "new\nline",
        "*",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let opts = SlurmOptions {
        program: vec!["printf".into(), "%s\\0".into()],
        cpus_per_task: 4,
        ..SlurmOptions::default()
    };
    let script = slurm_script(&args, 4, &opts).unwrap();
    assert!(script.starts_with("#!/bin/bash\n"));
    for line in [
        "#SBATCH --array=0-3\n",
        "#SBATCH --cpus-per-task=4\n",
        "#SBATCH --job-name=nik-search\n",
        "#SBATCH --output=",
    ] {
        assert!(script.contains(line), "{line:?} missing:\n{script}");
    }
    assert!(script.contains("--shard \"$SLURM_ARRAY_TASK_ID/$shards\""));
    assert!(script.contains("SLURM_ARRAY_TASK_COUNT") && script.contains("SLURM_ARRAY_TASK_MAX"));
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("job.sh");
    std::fs::write(&file, &script).unwrap();
    let check = std::process::Command::new("bash")
        .arg("-n")
        .arg(&file)
        .status()
        .unwrap();
    assert!(check.success(), "bash -n");

    // Run it as a task would: the program sees exactly the arguments.
    let run = |env: &[(&str, &str)]| {
        let mut c = std::process::Command::new("bash");
        c.arg(&file)
            .env_remove("SLURM_ARRAY_TASK_ID")
            .env_remove("SLURM_ARRAY_TASK_COUNT")
            .env_remove("SLURM_ARRAY_TASK_MAX");
        for (k, v) in env {
            c.env(k, v);
        }
        c.output().unwrap()
    };
    let mut expected: Vec<String> = args.clone();
    expected.extend(["--shard".to_string(), "2/4".to_string()]);
    let words = |o: &std::process::Output| -> Vec<String> {
        let s = String::from_utf8(o.stdout.clone()).unwrap();
        s.strip_suffix('\0')
            .unwrap_or(&s)
            .split('\0')
            .map(String::from)
            .collect()
    };
    let o = run(&[
        ("SLURM_ARRAY_TASK_ID", "2"),
        ("SLURM_ARRAY_TASK_COUNT", "4"),
    ]);
    assert!(o.status.success());
    assert_eq!(words(&o), expected);
    assert!(
        o.stderr.is_empty(),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    // Old Slurm: count from TASK_MAX, no note.
    let o = run(&[("SLURM_ARRAY_TASK_ID", "2"), ("SLURM_ARRAY_TASK_MAX", "3")]);
    assert_eq!(words(&o), expected);
    assert!(o.stderr.is_empty());
    // A resubmitted subset keeps the partition of the generated script.
    let o = run(&[
        ("SLURM_ARRAY_TASK_ID", "2"),
        ("SLURM_ARRAY_TASK_COUNT", "1"),
    ]);
    assert_eq!(words(&o), expected);
    assert!(String::from_utf8_lossy(&o.stderr).contains("note"));
    let o = run(&[]);
    assert_eq!(o.status.code(), Some(2));

    assert!(slurm_script(&args, 0, &opts).is_err());
    assert!(slurm_script(&["--shard".into(), "1/2".into()], 2, &opts).is_err());
    assert!(slurm_script(&["--shard=1/2".into()], 2, &opts).is_err());
    let bad = SlurmOptions {
        job_name: "a b".into(),
        ..SlurmOptions::default()
    };
    assert!(slurm_script(&args, 2, &bad).is_err());
    assert_eq!(shell_quote("plain-1.0/x"), "plain-1.0/x");
    assert_eq!(shell_quote("it's"), r"'it'\''s'");
    assert_eq!(shell_quote(""), "''");
}
