//! Training, model files, the learned solver and the grid search through
//! the `nik` command, on small data so the suite stays fast.

use std::path::Path;
use std::process::Stdio;
use std::time::{Duration, Instant};

use predicates::prelude::*;
use serde_json::Value;

mod common;
use common::{json_lines_of, nik};

/// A small sim dataset and a model trained on it for a few epochs.
fn small_model(dir: &Path) -> std::path::PathBuf {
    let data = dir.join("small.parquet");
    nik()
        .args(["dataset", "sim", "--grid", "8", "--samples", "3", "--out"])
        .arg(&data)
        .assert()
        .success();
    let model = dir.join("small.nikm");
    nik()
        .args(["train", "sim", "--epochs", "4", "--data"])
        .arg(&data)
        .arg("--out")
        .arg(&model)
        .assert()
        .success();
    model
}

#[test]
fn train_then_use_the_model_everywhere() {
    let dir = tempfile::tempdir().unwrap();
    let model = small_model(dir.path());
    for companion in [
        "small-history.csv",
        "small-training.png",
        "small-training.svg",
    ] {
        assert!(dir.path().join(companion).exists(), "{companion}");
    }
    let history = std::fs::read_to_string(dir.path().join("small-history.csv")).unwrap();
    assert_eq!(history.lines().count(), 1 + 4, "{history}");

    let meta = &json_lines_of(nik().args(["model", "show", "--json"]).arg(&model))[0];
    assert_eq!(meta["layer_sizes"], serde_json::json!([6, 128, 128, 64, 3]));
    assert_eq!(meta["robot"]["name"], "sim");
    assert_eq!(meta["activation"], "swish");

    // The network's answer refined by damped Gauss-Newton reaches the target.
    let target = "0.1,0.25,0.05";
    let v = &json_lines_of(
        nik()
            .args([
                "ik", "sim", "--target", target, "--refine", "30", "--json", "--model",
            ])
            .arg(&model),
    )[0];
    assert!(v["residual_m"].as_f64().unwrap() < 1e-9, "{v}");
    let joints: Vec<f64> = v["joints"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    let robot = nik_kinematics::preset("sim").unwrap();
    let p = robot.fk(&joints).unwrap();
    assert!(nik_kinematics::distance(p, [0.1, 0.25, 0.05]) < 1e-9);

    let rows = json_lines_of(nik().args(["eval", "sim", "--json", "--model"]).arg(&model));
    assert_eq!(rows.len(), 6, "3 paths x (net, net+refine)");
    for r in &rows {
        for key in [
            "robot",
            "path",
            "solver",
            "ise",
            "rmse_mm",
            "mean_mm",
            "max_mm",
            "success_1mm",
            "max_step_rad",
            "us_per_solve",
        ] {
            assert!(r.get(key).is_some(), "{key} missing in {r}");
        }
    }
    let refined: Vec<&Value> = rows
        .iter()
        .filter(|r| r["solver"] == "net+refine")
        .collect();
    let raw: Vec<&Value> = rows.iter().filter(|r| r["solver"] == "net").collect();
    for (a, b) in refined.iter().zip(&raw) {
        assert!(
            a["mean_mm"].as_f64().unwrap() < b["mean_mm"].as_f64().unwrap(),
            "refinement must help: {a} vs {b}"
        );
    }

    let pred = dir.path().join("pred.csv");
    nik()
        .args(["predict"])
        .arg(&model)
        .arg("--data")
        .arg(dir.path().join("small.parquet"))
        .arg("--out")
        .arg(&pred)
        .assert()
        .success();
    let text = std::fs::read_to_string(&pred).unwrap();
    assert!(text.starts_with("x,y,z,q1_in,q2_in,q3_in,q1,q2,q3,q1_pred,q2_pred,q3_pred,err_m\n"));
    assert_eq!(text.lines().count(), 1 + 8 * 8 * 8 * 3);

    let onnx = dir.path().join("small.onnx");
    nik()
        .args(["model", "export"])
        .arg(&model)
        .arg("--onnx")
        .arg(&onnx)
        .assert()
        .success();
    assert!(std::fs::metadata(&onnx).unwrap().len() > 100_000);

    // A model used with a robot of another joint count is refused.
    nik()
        .args(["eval", "robots/four-link.toml", "--model"])
        .arg(&model)
        .current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
        .assert()
        .failure()
        .stderr(predicate::str::contains("3 joints").and(predicate::str::contains("has 4")));
}

#[test]
fn corrupt_and_truncated_model_files_are_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    let model = small_model(dir.path());
    let bytes = std::fs::read(&model).unwrap();
    let truncated = dir.path().join("truncated.nikm");
    std::fs::write(&truncated, &bytes[..bytes.len() / 2]).unwrap();
    nik()
        .args(["model", "show"])
        .arg(&truncated)
        .assert()
        .failure()
        .stderr(predicate::str::contains("truncated.nikm"));
    let garbage = dir.path().join("garbage.nikm");
    std::fs::write(&garbage, b"not a model at all").unwrap();
    nik()
        .args(["ik", "sim", "--target", "0.1,0.2,0.0", "--model"])
        .arg(&garbage)
        .assert()
        .failure()
        .stderr(predicate::str::contains("garbage.nikm"));
}

/// `file`'s bytes with the metadata's `format_version` set to `version`.
fn with_format_version(file: &Path, version: u64) -> Vec<u8> {
    let model = nik_infer::Model::load(file).unwrap();
    let mut meta = serde_json::to_value(&model.meta).unwrap();
    meta["format_version"] = version.into();
    nik_infer::testing::with_metadata(&std::fs::read(file).unwrap(), &meta.to_string())
}

#[test]
fn model_files_say_format_2_read_format_1_and_refuse_a_newer_format_by_name() {
    let dir = tempfile::tempdir().unwrap();
    let robot = nik_kinematics::preset("sim").unwrap();
    let model = nik_infer::testing::random_model(
        &robot,
        &[8],
        nik_infer::Activation::Tanh,
        nik_infer::OutputMode::Residual,
        4,
    );
    let v2 = dir.path().join("v2.nikm");
    model.save(&v2).unwrap();
    let shown = |file: &Path| {
        let out = nik().args(["model", "show"]).arg(file).output().unwrap();
        assert!(out.status.success(), "{out:?}");
        String::from_utf8(out.stdout).unwrap()
    };
    assert!(
        shown(&v2).contains("format 2 written by nik"),
        "{}",
        shown(&v2)
    );
    // A position network is all format 1: labelled so, it loads and exports.
    let v1 = dir.path().join("v1.nikm");
    std::fs::write(&v1, with_format_version(&v2, 1)).unwrap();
    assert!(
        shown(&v1).contains("format 1 written by nik"),
        "{}",
        shown(&v1)
    );
    nik()
        .args(["model", "export"])
        .arg(&v1)
        .arg("--onnx")
        .arg(dir.path().join("v1.onnx"))
        .assert()
        .success();
    // Format 3: refused, naming the file and both formats, by every command.
    let v3 = dir.path().join("v3.nikm");
    std::fs::write(&v3, with_format_version(&v2, 3)).unwrap();
    let refusal = format!(
        "model {} was written by a newer nik (format 3); this nik reads formats 1–2",
        v3.display()
    );
    nik()
        .args(["model", "show"])
        .arg(&v3)
        .assert()
        .code(1)
        .stderr(predicate::str::contains(refusal.as_str()));
    nik()
        .args(["ik", "sim", "--target", "0.1,0.2,0.05", "--model"])
        .arg(&v3)
        .assert()
        .code(1)
        .stderr(predicate::str::contains(refusal.as_str()));
    let onnx = dir.path().join("v3.onnx");
    nik()
        .args(["model", "export"])
        .arg(&v3)
        .arg("--onnx")
        .arg(&onnx)
        .assert()
        .code(1)
        .stderr(predicate::str::contains(refusal.as_str()));
    assert!(!onnx.exists());
}

const SEARCH: &[&str] = &[
    "search",
    "sim",
    "--optimizers",
    "sgd,adam",
    "--activations",
    "relu,tanh",
    "--losses",
    "mse,mae",
    "--repeats",
    "2",
    "--epochs",
    "2",
    "--grid",
    "5",
    "--samples",
    "2",
    "--jobs",
    "1",
];

/// Keys of the finished rows (the reader drops a partly written last line).
fn result_keys(dir: &Path) -> Vec<String> {
    let file = dir.join("results.csv");
    if !file.exists() {
        return Vec::new();
    }
    match nik_search::Table::read(&file) {
        Ok(t) => t.rows.into_iter().map(|r| r.key).collect(),
        Err(_) => Vec::new(),
    }
}

#[test]
fn search_survives_sigkill_resumes_and_matches_an_uninterrupted_run() {
    let dir = tempfile::tempdir().unwrap();
    let killed = dir.path().join("killed");
    let bin = assert_cmd::cargo::cargo_bin("nik");
    let mut child = std::process::Command::new(&bin)
        .args(SEARCH)
        .arg("--out")
        .arg(&killed)
        .env("NIK_LOG", "warn")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let deadline = Instant::now() + Duration::from_secs(300);
    while result_keys(&killed).len() < 3 {
        assert!(Instant::now() < deadline, "search made no progress");
        assert!(
            child.try_wait().unwrap().is_none(),
            "search ended before it could be killed"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    child.kill().unwrap(); // SIGKILL on Unix
    child.wait().unwrap();
    let before = result_keys(&killed);
    assert!(before.len() < 16, "killed too late to test resuming");

    nik()
        .args(SEARCH)
        .arg("--out")
        .arg(&killed)
        .assert()
        .success();
    let mut keys = result_keys(&killed);
    assert_eq!(keys.len(), 16, "{keys:?}");
    assert_eq!(
        &keys[..before.len()],
        &before[..],
        "finished rows must be kept as they were"
    );
    keys.sort();
    keys.dedup();
    assert_eq!(keys.len(), 16, "no run may appear twice");

    // The same search without interruption gives the same table (timings aside).
    let clean = dir.path().join("clean");
    nik()
        .args(SEARCH)
        .arg("--out")
        .arg(&clean)
        .assert()
        .success();
    nik()
        .args(["search", "compare"])
        .arg(killed.join("results.csv"))
        .arg(clean.join("results.csv"))
        .assert()
        .success()
        .stdout(predicate::str::contains("PASS"));

    // A rerun has nothing left to do.
    nik()
        .args(SEARCH)
        .arg("--out")
        .arg(&killed)
        .assert()
        .success();
    assert_eq!(result_keys(&killed).len(), 16);

    nik()
        .args(["search", "report"])
        .arg(&killed)
        .assert()
        .success();
    let summary = std::fs::read_to_string(killed.join("report/summary.md")).unwrap();
    for path in ["circle", "ellipse", "star"] {
        assert!(summary.contains(path), "{summary}");
        // One figure per path, a panel per optimizer.
        assert!(killed.join(format!("report/heatmap-{path}.png")).exists());
    }

    let script = nik()
        .args(["search", "slurm", "--shards", "4"])
        .args(&SEARCH[1..])
        .arg("--out")
        .arg(&killed)
        .assert()
        .success()
        .get_output()
        .stdout
        .clone();
    let script = String::from_utf8(script).unwrap();
    assert!(script.contains("#SBATCH --array=0-3"), "{script}");
    assert!(script.contains("--shard"), "{script}");
}

/// The standard deviation of each network output over a position
/// dataset's rows (a CSV file): the joints (`absolute`) or the joint moves
/// (`residual`).
fn output_spread(csv: &Path, mode: &str) -> Vec<f64> {
    let text = std::fs::read_to_string(csv).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    (1..)
        .map_while(|j| header.contains(&format!("q{j}").as_str()).then_some(j))
        .map(|j| {
            let (q, q_in) = (col(&format!("q{j}")), col(&format!("q{j}_in")));
            let v: Vec<f64> = rows
                .iter()
                .map(|r| match mode {
                    "absolute" => r[q],
                    "residual" => r[q] - r[q_in],
                    other => panic!("output mode {other}"),
                })
                .collect();
            let mean = v.iter().sum::<f64>() / v.len() as f64;
            (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / v.len() as f64).sqrt()
        })
        .collect()
}

#[test]
fn seed_protocol_is_recorded_in_the_model() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("d.csv");
    nik()
        .args(["dataset", "sim", "--grid", "6", "--samples", "2", "--out"])
        .arg(&data)
        .assert()
        .success();
    for (protocol, schedule, output) in [("seed", "constant", "absolute"), ("nik", "", "")] {
        let model = dir.path().join(format!("{protocol}.nikm"));
        nik()
            .args([
                "train",
                "sim",
                "--epochs",
                "2",
                "--protocol",
                protocol,
                "--data",
            ])
            .arg(&data)
            .arg("--out")
            .arg(&model)
            .assert()
            .success();
        let meta = &json_lines_of(nik().args(["model", "show", "--json"]).arg(&model))[0];
        assert_eq!(meta["training"]["protocol"], protocol, "{meta}");
        if protocol == "seed" {
            // SPEC 3.1: constant Keras rate, raw radian outputs.
            assert_eq!(meta["training"]["schedule"], schedule);
            assert_eq!(meta["output_mode"], output);
            assert_eq!(
                meta["normalisation"]["output_std"],
                serde_json::json!([1.0, 1.0, 1.0])
            );
            assert_eq!(
                meta["normalisation"]["output_mean"],
                serde_json::json!([0.0, 0.0, 0.0])
            );
        } else {
            // nik's protocol scales each output by its spread in the
            // data: the spread of the joint moves (or joints) the dataset
            // holds, recomputed here from the file (the training split is
            // 90 % of the rows, so within a few per cent of all of them).
            let want = output_spread(&data, meta["output_mode"].as_str().unwrap());
            let got: Vec<f64> = meta["normalisation"]["output_std"]
                .as_array()
                .unwrap()
                .iter()
                .map(|v| v.as_f64().unwrap())
                .collect();
            assert_eq!(got.len(), want.len(), "{meta}");
            for (g, w) in got.iter().zip(&want) {
                assert!(
                    (g / w - 1.0).abs() < 0.05,
                    "output_std {got:?}, data {want:?}"
                );
            }
        }
        nik()
            .args(["model", "show"])
            .arg(&model)
            .assert()
            .success()
            .stdout(predicate::str::contains(format!("protocol {protocol}")));
    }
}

/// A one-configuration search small enough for a few seconds.
const TINY_SEARCH: [&str; 14] = [
    "search",
    "sim",
    "--optimizers",
    "adam",
    "--activations",
    "tanh",
    "--losses",
    "mse",
    "--repeats",
    "1",
    "--epochs",
    "1",
    "--grid",
    "5",
];

/// Every file under `dir` with its length and modification time: equal
/// snapshots mean nothing was written, not even rewritten in place.
fn snapshot(dir: &Path) -> Vec<(std::path::PathBuf, u64, std::time::SystemTime)> {
    let mut out = Vec::new();
    let mut todo = vec![dir.to_path_buf()];
    while let Some(d) = todo.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let e = e.unwrap();
            let m = e.metadata().unwrap();
            if m.is_dir() {
                todo.push(e.path());
            } else {
                out.push((e.path(), m.len(), m.modified().unwrap()));
            }
        }
    }
    out.sort();
    out
}

#[test]
fn a_search_is_never_resumed_under_other_settings() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("s");
    nik()
        .args(TINY_SEARCH)
        .args(["--protocol", "seed", "--out"])
        .arg(&out)
        .assert()
        .success();
    let spec: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("search.json")).unwrap()).unwrap();
    assert_eq!(spec["extra"]["protocol"], "seed");
    assert_eq!(spec["extra"]["training"]["schedule"], "constant");
    let results = std::fs::read(out.join("results.csv")).unwrap();
    for (flag, value, field) in [
        ("--protocol", "nik", "extra.protocol"),
        ("--lr", "0.01", "extra.training.lr"),
        ("--batch", "100", "extra.training.batch"),
        ("--hidden", "32,32", "extra.training.hidden"),
        ("--min-delta", "0", "extra.training.min_delta"),
    ] {
        let mut args = vec!["--protocol", "seed"];
        if flag == "--protocol" {
            args = vec![];
        }
        let before = snapshot(&out);
        nik()
            .args(TINY_SEARCH)
            .args(&args)
            .args([flag, value, "--out"])
            .arg(&out)
            .env("NIK_LOG", "info")
            .assert()
            .failure()
            .stderr(predicate::str::contains(field))
            .stderr(predicate::str::contains("search.json"))
            // Refused before the runs are counted, let alone trained.
            .stderr(predicate::str::contains("todo=").not())
            .stderr(predicate::str::contains("run finished").not());
        // Nothing in the folder was written, not even rewritten in place.
        assert_eq!(snapshot(&out), before, "{flag}");
        assert_eq!(std::fs::read(out.join("results.csv")).unwrap(), results);
    }
    // The same settings resume (nothing left to do).
    nik()
        .args(TINY_SEARCH)
        .args(["--protocol", "seed", "--out"])
        .arg(&out)
        .assert()
        .success();
}

#[test]
fn unknown_grid_names_fail_at_once_and_write_nothing() {
    let dir = tempfile::tempdir().unwrap();
    for (flag, value, hint) in [
        ("--optimizers", "adam,adamw", "sgd, rmsprop, adam, nadam"),
        ("--activations", "gelu", "relu"),
        ("--losses", "logcosh", "log_cosh"),
        ("--protocol", "keras", "seed"),
    ] {
        let out = dir.path().join(flag.trim_start_matches('-'));
        // Exit code 2: refused while the arguments are parsed, before any
        // work (and without a word on stdout).
        nik()
            .args(["search", "sim", flag, value, "--out"])
            .arg(&out)
            .assert()
            .code(2)
            .stdout("")
            .stderr(predicate::str::contains(
                value.split(',').next_back().unwrap(),
            ))
            .stderr(predicate::str::contains(hint));
        assert!(!out.exists(), "{flag}: wrote {}", out.display());
    }
}
