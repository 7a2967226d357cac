//! Merging shards, duplicates and conflicts, and a different search in the
//! same directory.

use super::*;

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
