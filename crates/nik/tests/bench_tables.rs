//! docs/BENCHMARKS.md's generated tables cannot drift from the results
//! files committed under docs/bench/: `scripts/bench-tables.py --check`
//! regenerates every marked block and fails on a difference. One test runs
//! it on the repository as it is; the other shows it can fail: on a copy
//! of the docs, a number in a generated table changed by hand is caught
//! and named.
//!
//! The generator is Python's standard library only; `PYTHON` picks the
//! interpreter (default `python3`).

use std::path::{Path, PathBuf};

use assert_cmd::Command;

/// The workspace root (the generator's default `--root`).
fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .canonicalize()
        .unwrap()
}

fn tables() -> Command {
    let python = std::env::var("PYTHON").unwrap_or_else(|_| "python3".into());
    let mut cmd = Command::new(python);
    cmd.arg(root().join("scripts/bench-tables.py"))
        .current_dir(root());
    cmd
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for entry in std::fs::read_dir(from).unwrap() {
        let entry = entry.unwrap();
        let target = to.join(entry.file_name());
        if entry.file_type().unwrap().is_dir() {
            copy_dir(&entry.path(), &target);
        } else {
            std::fs::copy(entry.path(), &target).unwrap();
        }
    }
}

/// A results file of scripts/bench-pose-ik.sh's format, small and made up
/// (for a copy of the docs with no real sitting yet).
fn made_up_sitting() -> serde_json::Value {
    let run = |solver: &str, mode: &str, tol: (f64, f64), solved: u32, extra: serde_json::Value| {
        let mut r = serde_json::json!({
            "arm": "so100", "solver": solver, "mode": mode, "n": 200,
            "tol_m": tol.0, "tol_rad": tol.1, "budget_us": 5000.0,
            "solved_in_budget": solved, "solved_any_time": solved + 1, "over_budget": 1,
            "median_us": 12.5, "p99_us": 140.25, "max_us": 6000.0,
            "claimed_n": 200, "claimed_disagree": 0,
            "seeds": 2, "seed_rate_min": 0.98, "seed_rate_max": 0.995,
        });
        r.as_object_mut()
            .unwrap()
            .extend(extra.as_object().unwrap().clone());
        r
    };
    let none = serde_json::json!({});
    let fine = serde_json::json!({"solved_in_budget_1e-6": 199});
    let (cold, warm) = ((1e-5, 1e-4), (1e-9, 1e-9));
    serde_json::json!({
        "format": "nik-bench-pose-ik/1",
        "sitting": {
            "started_utc": "2000-01-01T00:00:00+00:00",
            "finished_utc": "2000-01-01T00:01:00+00:00",
            "command": "scripts/bench-pose-ik.sh --n 100",
            "rerun": "scripts/bench-pose-ik.sh --n 100 --seeds 7,8",
            "git_commit": "0123456789abcdef", "git_dirty": false, "git_dirty_files": [],
            "seeds": [7, 8], "tuning_seed": 1, "seeds_from": "given",
            "n_per_seed": 100, "slow_n_per_seed": 10, "budget_us": 5000.0,
            "models_dir": "/models", "arms_without_model": [],
        },
        "machine": {
            "cpu_model": "Test CPU", "cpus": 2, "avx512f": false, "avx2": true, "fma": true,
            "loadavg_start": [0.1, 0.1, 0.1],
            "nik_kernels": {"pose_csv": "f64 scalar", "pose_model_csv": "avx2"},
        },
        "versions": {"python": "3.11.7", "rustc": "rustc 1.95.0", "pytracik": "0.0.3"},
        "arms": {"so100": {"urdf": "so100.urdf", "tip": "gripper", "joints": 5, "model": "so100.nikm"}},
        "skipped_arms": {},
        "asked": {"trac-ik cold": "epsilon 5.774e-06 per twist axis"},
        "pooled": [
            run("nik-global", "cold", cold, 199, none.clone()),
            run("trac-ik", "cold", cold, 190, serde_json::json!({"epsilon": 5.77e-6})),
            run("nik-cold", "cold", cold, 198, serde_json::json!({"table_share": 0.97})),
            run("nik-pose-dls", "warm", warm, 200, fine.clone()),
            run("trac-ik", "warm", warm, 120, fine.clone()),
            run("nik-net+refine", "warm", warm, 200, fine),
            run("nik-net", "warm", (1e-3, 0.5f64.to_radians()), 180, serde_json::json!({
                "mean_mm": 0.3, "max_mm": 5.5, "mean_deg": 0.14, "max_deg": 3.0, "kernel": "avx2"
            })),
        ],
        "runs": [],
    })
}

#[test]
fn benchmarks_md_generated_tables_match_the_committed_results() {
    tables().arg("--check").assert().success();
}

#[test]
fn check_names_a_number_changed_by_hand_in_a_generated_table() {
    let dir = tempfile::tempdir().unwrap();
    let docs = dir.path().join("docs");
    std::fs::create_dir_all(&docs).unwrap();
    let doc = docs.join("BENCHMARKS.md");
    std::fs::copy(root().join("docs/BENCHMARKS.md"), &doc).unwrap();
    let bench = root().join("docs/bench");
    if bench.is_dir() {
        copy_dir(&bench, &docs.join("bench"));
    }
    let pose_ik = docs.join("bench/pose-ik");
    std::fs::create_dir_all(&pose_ik).unwrap();
    let has_results = std::fs::read_dir(&pose_ik)
        .unwrap()
        .any(|e| e.unwrap().path().extension().is_some_and(|x| x == "json"));
    if !has_results {
        std::fs::write(
            pose_ik.join("2000-01-01T00-00-00Z.json"),
            serde_json::to_string_pretty(&made_up_sitting()).unwrap(),
        )
        .unwrap();
    }
    let root_arg = dir.path().to_str().unwrap();
    tables().args(["--root", root_arg]).assert().success();
    tables()
        .args(["--root", root_arg, "--check"])
        .assert()
        .success();

    // One number of the first generated table, changed by hand: its first
    // percentage's last digit.
    let text = std::fs::read_to_string(&doc).unwrap();
    let begin = "<!-- generated by scripts/bench-tables.py: pose-ik; do not edit -->";
    let start = text.find(begin).expect("a pose-ik block");
    let lines: Vec<&str> = text[start..].lines().collect();
    let row = lines
        .iter()
        .find(|l| l.starts_with("| ") && l.contains(" % |"))
        .expect("a table row with a percentage in the pose-ik block");
    let at = row.find(" % |").unwrap() - 1;
    let digit = row.as_bytes()[at] - b'0';
    let changed = format!("{}{}{}", &row[..at], (digit + 1) % 10, &row[at + 1..]);
    let at = start + text[start..].find(row).unwrap();
    let tampered = format!("{}{changed}{}", &text[..at], &text[at + row.len()..]);
    std::fs::write(&doc, tampered).unwrap();

    let out = tables()
        .args(["--root", root_arg, "--check"])
        .assert()
        .failure()
        .get_output()
        .stdout
        .clone();
    let out = String::from_utf8(out).unwrap();
    assert!(
        out.contains("section 'pose-ik'"),
        "the section is named:\n{out}"
    );
    assert!(
        out.contains(&format!("-{changed}")),
        "the changed line is shown as committed:\n{out}"
    );
    assert!(
        out.contains(&format!("+{row}")),
        "the regenerated line is shown:\n{out}"
    );
}
