//! A search killed with SIGKILL at arbitrary moments loses no finished row
//! and, rerun, ends with exactly one row per run.
//!
//! A kill needs a separate process. This test target has `harness = false`
//! and re-executes its own binary (`current_exe`) with `child DIR` to get
//! one: the child runs the search with a slow fake runner, the parent kills
//! it. So the test needs no other target built (an example binary is built
//! by a plain `cargo test` but not by `cargo test --test sigkill`, and
//! `CARGO_BIN_EXE_*` exists only for `[[bin]]` targets, which would ship a
//! fake tool with the crate).

use std::collections::HashSet;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use nik_search::fake::FakeRunner;
use nik_search::{SearchSpec, TIMING_COLUMN, Table, run_search, table_difference};

fn spec() -> SearchSpec {
    let v = |s: &[&str]| s.iter().map(|x| x.to_string()).collect();
    SearchSpec {
        robot: "sim".into(),
        optimizers: v(&["sgd", "adam", "nadam"]),
        activations: v(&["relu", "tanh"]),
        losses: v(&["mse", "mae"]),
        repeats: 10,
        base_seed: 3,
        epochs: None,
        extra: serde_json::Value::Null,
    }
}

fn runner(sleep_ms: u64) -> FakeRunner {
    FakeRunner {
        sleep: Duration::from_millis(sleep_ms),
        ..FakeRunner::default()
    }
}

fn child(dir: &Path) {
    let r = run_search(&spec(), dir, None, 2, &runner(20), &|_, _| {});
    if let Err(e) = r {
        eprintln!("child: {e}");
        std::process::exit(1);
    }
}

/// Complete rows in the results file now (its last line may be partial).
fn rows_now(file: &Path) -> usize {
    match std::fs::read(file) {
        Ok(b) => b.iter().filter(|&&c| c == b'\n').count().saturating_sub(1),
        Err(_) => 0,
    }
}

fn fail(msg: &str) -> ! {
    eprintln!("sigkill: FAILED: {msg}");
    std::process::exit(1);
}

fn parent() {
    let dir = tempfile::tempdir().unwrap_or_else(|e| fail(&format!("tempdir: {e}")));
    let file = dir.path().join("results.csv");
    let total = spec().runs().len();
    let me = std::env::current_exe().unwrap_or_else(|e| fail(&format!("current_exe: {e}")));
    let mut before: Vec<String> = Vec::new();
    // Kill after a growing number of rows, three times, then let it finish.
    for (attempt, kill_after) in [5usize, 30, 60].into_iter().enumerate() {
        let mut c = Command::new(&me)
            .arg("child")
            .arg(dir.path())
            .stdout(Stdio::null())
            .spawn()
            .unwrap_or_else(|e| fail(&format!("spawn: {e}")));
        let deadline = Instant::now() + Duration::from_secs(60);
        while rows_now(&file) < kill_after {
            if Instant::now() > deadline {
                let _ = c.kill();
                fail("child made no progress in 60 s");
            }
            if let Ok(Some(st)) = c.try_wait() {
                fail(&format!("child exited ({st}) before being killed"));
            }
            std::thread::sleep(Duration::from_millis(1));
        }
        c.kill().unwrap_or_else(|e| fail(&format!("kill: {e}"))); // SIGKILL on Unix
        let _ = c.wait();
        let t = Table::read(&file).unwrap_or_else(|e| fail(&format!("attempt {attempt}: {e}")));
        let keys: Vec<String> = t.rows.iter().map(|r| r.key.clone()).collect();
        let distinct: HashSet<&String> = keys.iter().collect();
        if distinct.len() != keys.len() {
            fail(&format!("attempt {attempt}: duplicated rows"));
        }
        if keys.len() < kill_after || keys.len() >= total {
            fail(&format!(
                "attempt {attempt}: {} rows after a kill at {kill_after}",
                keys.len()
            ));
        }
        // Every row there before this attempt is still there, in place.
        if keys[..before.len()] != before[..] {
            fail(&format!("attempt {attempt}: earlier rows changed"));
        }
        eprintln!(
            "sigkill: attempt {attempt}: killed with {} rows",
            keys.len()
        );
        before = keys;
    }
    let s = run_search(&spec(), dir.path(), None, 2, &runner(0), &|_, _| {})
        .unwrap_or_else(|e| fail(&format!("final run: {e}")));
    if s.skipped != before.len() || s.skipped + s.succeeded != total {
        fail(&format!(
            "final run: skipped {} succeeded {} of {total}, {} rows before",
            s.skipped,
            s.succeeded,
            before.len()
        ));
    }
    let t = Table::read(&file).unwrap_or_else(|e| fail(&e.to_string()));
    let expected = Table {
        paths: FakeRunner::default().paths,
        rows: spec()
            .runs()
            .iter()
            .map(|r| nik_search::Row {
                key: r.key(),
                optimizer: r.optimizer.clone(),
                activation: r.activation.clone(),
                loss: r.loss.clone(),
                repeat: r.repeat,
                seed: r.seed,
                outcome: FakeRunner::default().outcome(r),
            })
            .collect(),
    };
    if let Some(d) = table_difference(&t, &expected, &[TIMING_COLUMN]) {
        fail(&format!("final table: {d}"));
    }
    let text = std::fs::read_to_string(&file).unwrap_or_default();
    if text.lines().count() != total + 1 || !text.ends_with('\n') {
        fail("final file is not header + one line per run");
    }
    eprintln!("sigkill: ok ({total} rows, 3 kills)");
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    match args.get(1).map(String::as_str) {
        Some("child") => child(Path::new(&args[2])),
        // `cargo test -- --list` and filters: report the one test.
        Some("--list") => println!("sigkill: test"),
        _ => parent(),
    }
}
