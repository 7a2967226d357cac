//! The report's heatmaps and best configs, and the Slurm script.

use super::*;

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
