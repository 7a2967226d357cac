//! Running a search: the oracle written, resume, failures retried, partial
//! lines rerun and concurrent jobs.

use super::*;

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
