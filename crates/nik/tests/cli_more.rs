//! More of the `nik` command as a user runs it: the demo, `eval --out`,
//! solver lists, `dataset --random`, the training flags, and a sharded
//! search merged outside Slurm. Outputs are checked against independent
//! oracles (the library's FK and closed form, the files read back), not
//! only for existing.

use std::path::Path;

use predicates::prelude::*;
use serde_json::Value;

mod common;
use common::{json_lines, nik, stdout_of, trained};

fn big_file(p: &Path) {
    let len = std::fs::metadata(p)
        .unwrap_or_else(|e| panic!("{}: {e}", p.display()))
        .len();
    assert!(len > 500, "{} has {len} bytes", p.display());
}

/// Every number in a metrics row is finite, and the rates are rates.
fn check_metrics_row(v: &Value) {
    for key in [
        "ise",
        "rmse_mm",
        "mean_mm",
        "max_mm",
        "success_1mm",
        "success_0_01mm",
        "max_step_rad",
        "us_per_solve",
    ] {
        let x = v[key]
            .as_f64()
            .unwrap_or_else(|| panic!("{key} is not a number: {v}"));
        assert!(x.is_finite() && x >= 0.0, "{key} = {x}: {v}");
    }
    for key in ["success_1mm", "success_0_01mm"] {
        assert!(v[key].as_f64().unwrap() <= 1.0, "{v}");
    }
    assert!(v["mean_mm"].as_f64().unwrap() <= v["max_mm"].as_f64().unwrap() + 1e-12);
    assert!(v["failures"].as_u64().is_some(), "{v}");
}

#[test]
fn demo_writes_every_file_and_its_report() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("demo");
    let stdout = stdout_of(
        nik()
            .args(["demo", "--grid", "6", "--epochs", "2", "-q", "--out"])
            .arg(&out),
    );
    assert!(stdout.contains("results in"), "{stdout}");
    // The dataset: SPEC 2 shape for grid 6 (5 samples a point), and its
    // positions are the FK of its targets.
    let data = nik_data::read(&out.join("dataset.parquet")).unwrap();
    assert_eq!(data.rows(), 6 * 6 * 6 * 5);
    let robot = nik_kinematics::preset("sim").unwrap();
    for i in (0..data.rows()).step_by(97) {
        let p = robot.fk(data.targets(i)).unwrap();
        let r = data.row(i);
        assert!(
            nik_kinematics::distance(p, [r[0], r[1], r[2]]) < 1e-12,
            "row {i}"
        );
    }
    // The model: for the sim arm, trained 2 epochs.
    let model = nik_infer::Model::load(&out.join("model.nikm")).unwrap();
    assert_eq!(model.robot(), &robot);
    assert_eq!(model.meta.metrics.as_ref().unwrap().epochs_run, 2);
    let history = std::fs::read_to_string(out.join("model-history.csv")).unwrap();
    assert_eq!(history.lines().count(), 3, "{history}");
    // The metrics: 3 paths x (net, net+refine, analytic), all finite; the
    // exact solver tracks every path.
    let metrics: Vec<Value> =
        serde_json::from_str(&std::fs::read_to_string(out.join("metrics.json")).unwrap()).unwrap();
    assert_eq!(metrics.len(), 9);
    for row in &metrics {
        check_metrics_row(row);
        if row["solver"] == "analytic" {
            assert!(row["max_mm"].as_f64().unwrap() < 1e-6, "{row}");
            assert_eq!(row["failures"], 0, "{row}");
        }
    }
    // The report names what the run did and every picture it shows exists.
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    for needle in [
        "## 1. Dataset",
        "1080 rows",
        "## 2. Training",
        "2 epochs run",
        "## 3. Tracking",
        "Total time",
    ] {
        assert!(
            report.contains(needle),
            "no `{needle}` in report.md:\n{report}"
        );
    }
    let mut pictures = 0;
    for part in report.split("](").skip(1) {
        let name = &part[..part.find(')').unwrap()];
        big_file(&out.join(name));
        pictures += 1;
    }
    assert!(pictures >= 8, "{pictures} pictures in report.md");
    // The 3-D view of the star, every solver side by side (issue 26).
    let view = std::fs::read_to_string(out.join("view.html")).unwrap();
    assert!(
        view.contains("· star · net, net+refine, "),
        "{}",
        view.chars().take(400).collect::<String>()
    );
    for name in [
        "workspace.png",
        "workspace.svg",
        "model-training.png",
        "model-training.svg",
    ] {
        big_file(&out.join(name));
    }
    // The table on stdout is the metrics table.
    for path in ["circle", "ellipse", "star"] {
        assert!(stdout.contains(path), "{stdout}");
    }
}

#[test]
fn eval_out_draws_every_path_and_solver_and_matches_its_json() {
    let (_, _, model) = trained();
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("eval");
    let stdout = stdout_of(
        nik()
            .args(["eval", "sim", "--model"])
            .arg(model)
            .args(["--solver", "net,net+refine,dls,analytic", "--json", "--out"])
            .arg(&out),
    );
    let lines = json_lines(&stdout);
    assert_eq!(lines.len(), 12, "{stdout}");
    let file: Vec<Value> =
        serde_json::from_str(&std::fs::read_to_string(out.join("metrics.json")).unwrap()).unwrap();
    assert_eq!(file.len(), 12);
    for (a, b) in lines.iter().zip(&file) {
        check_metrics_row(a);
        for key in ["robot", "path", "solver", "ise", "max_mm", "failures"] {
            assert_eq!(a[key], b[key], "{key}: stdout {a} vs file {b}");
        }
        if a["solver"] == "analytic" || a["solver"] == "dls" {
            assert!(a["ise"].as_f64().unwrap() < 1e-18, "{a}");
        }
    }
    for path in ["circle", "ellipse", "star"] {
        for ext in ["png", "svg"] {
            big_file(&out.join(format!("error-{path}.{ext}")));
            for solver in ["net", "net+refine", "dls", "analytic"] {
                big_file(&out.join(format!("track-{path}-{}.{ext}", solver.replace('+', "-"))));
            }
        }
    }
}

#[test]
fn solver_lists_pick_the_rows_and_bad_ones_are_refused() {
    let (_, _, model) = trained();
    let solvers_of = |args: &[&str]| -> Vec<(String, String)> {
        let text = stdout_of(nik().args(["eval", "sim", "--json"]).args(args));
        json_lines(&text)
            .iter()
            .map(|v| {
                (
                    v["path"].as_str().unwrap().to_string(),
                    v["solver"].as_str().unwrap().to_string(),
                )
            })
            .collect()
    };
    let m = model.to_str().unwrap();
    // Order of the list, for every path in turn.
    let rows = solvers_of(&["--solver", "dls,analytic", "--path", "star"]);
    assert_eq!(
        rows,
        vec![
            ("star".to_string(), "dls".to_string()),
            ("star".into(), "analytic".into())
        ]
    );
    let rows = solvers_of(&["--model", m, "--solver", "net+refine", "--path", "all"]);
    let paths: Vec<&str> = rows.iter().map(|(p, _)| p.as_str()).collect();
    assert_eq!(paths, ["circle", "ellipse", "star"]);
    assert!(rows.iter().all(|(_, s)| s == "net+refine"));
    // Defaults: the exact solver without a model, the network with one.
    let rows = solvers_of(&["--path", "circle"]);
    assert_eq!(rows, vec![("circle".to_string(), "analytic".to_string())]);
    let rows = solvers_of(&["--model", m, "--path", "circle"]);
    let names: Vec<&str> = rows.iter().map(|(_, s)| s.as_str()).collect();
    assert_eq!(names, ["net", "net+refine"]);
    // Refusals name the culprit.
    nik()
        .args(["eval", "sim", "--solver", "dls,bogus"])
        .assert()
        .failure()
        .stderr(predicate::str::contains("bogus"));
    nik()
        .args(["eval", "sim", "--solver", "net"])
        .assert()
        .failure()
        .stderr(predicate::str::contains("--model"));
    nik()
        .args(["eval", "sim", "--solver="])
        .assert()
        .failure()
        .stderr(predicate::str::contains("error"));
    // The 4-joint arm has no closed form.
    let four = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots/four-link.toml");
    nik()
        .arg("eval")
        .arg(&four)
        .args(["--solver", "analytic"])
        .assert()
        .failure()
        .stderr(predicate::str::contains("analytic"));
}

#[test]
fn dataset_random_draws_targets_inside_the_limits_with_their_fk() {
    let dir = tempfile::tempdir().unwrap();
    let arm = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots/four-link.toml");
    let robot = nik_kinematics::Robot::from_file(&arm).unwrap();
    let run = |name: &str, seed: &str| {
        let p = dir.path().join(name);
        nik()
            .arg("dataset")
            .arg(&arm)
            .args([
                "--random",
                "50",
                "--samples",
                "2",
                "--eps",
                "0.1",
                "--seed",
                seed,
                "--out",
            ])
            .arg(&p)
            .assert()
            .success();
        p
    };
    let a = run("a.csv", "3");
    let b = run("b.csv", "3");
    let c = run("c.csv", "4");
    assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
    assert_ne!(std::fs::read(&a).unwrap(), std::fs::read(&c).unwrap());
    let d = nik_data::read(&a).unwrap();
    assert_eq!((d.rows(), d.dof()), (100, 4));
    let mut distinct = std::collections::BTreeSet::new();
    for i in 0..d.rows() {
        let q = d.targets(i);
        assert!(robot.within_limits(q, 0.0), "row {i}: {q:?}");
        let p = robot.fk(q).unwrap();
        let r = d.row(i);
        assert!(nik_kinematics::distance(p, [r[0], r[1], r[2]]) < 1e-12);
        for (qi, qt) in d.inputs(i).iter().zip(q) {
            assert!(
                (qi - qt).abs() <= 0.05 + 1e-12,
                "row {i}: q_in {qi} vs q {qt}"
            );
        }
        distinct.insert(q.iter().map(|v| v.to_bits()).collect::<Vec<_>>());
    }
    // 50 targets, each with 2 perturbed inputs.
    assert_eq!(distinct.len(), 50);
    nik()
        .args(["dataset", "sim", "--random", "5", "--grid", "4", "--out"])
        .arg(dir.path().join("x.csv"))
        .assert()
        .failure()
        .stderr(predicate::str::contains("--grid"));
    nik()
        .args(["dataset", "sim", "--random", "0", "--out"])
        .arg(dir.path().join("zero.csv"))
        .assert()
        .failure()
        .stderr(predicate::str::contains("error"));
    assert!(!dir.path().join("x.csv").exists() && !dir.path().join("zero.csv").exists());
}

#[test]
fn training_flags_reach_the_model_and_its_history() {
    let (_, data, _) = trained();
    let dir = tempfile::tempdir().unwrap();
    let model = dir.path().join("t.nikm");
    nik()
        .args(["train", "sim", "-q", "--data"])
        .arg(data)
        .arg("--out")
        .arg(&model)
        .args([
            "--optimizer",
            "nadam",
            "--activation",
            "tanh",
            "--loss",
            "huber",
            "--schedule",
            "cosine",
            "--lr",
            "0.002",
            "--epochs",
            "3",
            "--batch",
            "100",
            "--patience",
            "5",
            "--min-delta",
            "0.001",
            "--hidden",
            "16,8",
            "--output-mode",
            "absolute",
            "--seed",
            "9",
        ])
        .assert()
        .success();
    let v: Value = serde_json::from_str(&stdout_of(
        nik().args(["model", "show", "--json"]).arg(&model),
    ))
    .unwrap();
    let t = &v["training"];
    for (key, want) in [
        ("optimizer", Value::from("nadam")),
        ("activation", "tanh".into()),
        ("loss", "huber".into()),
        ("schedule", "cosine".into()),
        ("lr", 0.002.into()),
        ("epochs", 3.into()),
        ("batch", 100.into()),
        ("patience", 5.into()),
        ("min_delta", 0.001.into()),
        ("hidden", serde_json::json!([16, 8])),
        ("output_mode", "absolute".into()),
        ("seed", 9.into()),
    ] {
        assert_eq!(t[key], want, "training.{key}: {t}");
    }
    assert_eq!(v["layer_sizes"], serde_json::json!([6, 16, 8, 3]));
    assert_eq!(v["activation"], "tanh");
    assert_eq!(v["output_mode"], "absolute");
    assert_eq!(v["seed"], 9);
    // The cosine schedule over 3 epochs: the rate falls every epoch.
    let history = std::fs::read_to_string(dir.path().join("t-history.csv")).unwrap();
    let lrs: Vec<f64> = history
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(4).unwrap().parse().unwrap())
        .collect();
    assert_eq!(lrs.len(), 3, "{history}");
    assert!(lrs.windows(2).all(|w| w[1] < w[0]), "{lrs:?}");
    assert!(lrs[0] <= 0.002, "{lrs:?}");
    // The seed protocol: Keras's constant rate, absolute outputs.
    let seed_model = dir.path().join("s.nikm");
    nik()
        .args([
            "train",
            "sim",
            "-q",
            "--protocol",
            "seed",
            "--epochs",
            "1",
            "--hidden",
            "8",
            "--data",
        ])
        .arg(data)
        .arg("--out")
        .arg(&seed_model)
        .assert()
        .success();
    let s: Value = serde_json::from_str(&stdout_of(
        nik().args(["model", "show", "--json"]).arg(&seed_model),
    ))
    .unwrap();
    assert_eq!(s["training"]["protocol"], "seed");
    assert_eq!(s["training"]["schedule"], "constant");
    assert_eq!(s["output_mode"], "absolute");
    // Refusals before any work, nothing written.
    for (flag, value) in [
        ("--optimizer", "lion"),
        ("--schedule", "warp"),
        ("--loss", "l3"),
        ("--output-mode", "sideways"),
        ("--lr", "-1"),
    ] {
        let out = dir.path().join("refused.nikm");
        nik()
            .args(["train", "sim", "--epochs", "1", "--data"])
            .arg(data)
            .arg("--out")
            .arg(&out)
            .args([flag, value])
            .assert()
            .failure()
            .stderr(predicate::str::contains("error"));
        assert!(!out.exists(), "{flag} {value} left a model");
    }
}

#[test]
fn a_sharded_search_merges_to_the_single_run() {
    let dir = tempfile::tempdir().unwrap();
    let args = [
        "sim",
        "--optimizers",
        "adam",
        "--activations",
        "relu",
        "--losses",
        "mse,mae",
        "--repeats",
        "2",
        "--epochs",
        "1",
        "--grid",
        "4",
        "--samples",
        "1",
        "-q",
    ];
    let single = dir.path().join("single");
    let sharded = dir.path().join("sharded");
    nik()
        .arg("search")
        .args(args)
        .arg("--out")
        .arg(&single)
        .assert()
        .success();
    for shard in ["0/2", "1/2"] {
        nik()
            .arg("search")
            .args(args)
            .arg("--out")
            .arg(&sharded)
            .args(["--shard", shard])
            .assert()
            .success();
    }
    let rows = |p: &Path| std::fs::read_to_string(p).unwrap().lines().count() - 1;
    let (a, b) = (
        rows(&sharded.join("results-shard-0-of-2.csv")),
        rows(&sharded.join("results-shard-1-of-2.csv")),
    );
    assert_eq!(a + b, 4, "shards hold {a} + {b} runs");
    assert!(a > 0 && b > 0, "{a} / {b}");
    nik()
        .args(["search", "merge"])
        .arg(&sharded)
        .assert()
        .success();
    let merged = sharded.join("merged.csv");
    assert_eq!(rows(&merged), 4);
    nik()
        .args(["search", "compare"])
        .arg(&merged)
        .arg(single.join("results.csv"))
        .assert()
        .success();
    // Bad shards are refused.
    for bad in ["2/2", "0/0", "1", "a/b"] {
        nik()
            .arg("search")
            .args(args)
            .arg("--out")
            .arg(dir.path().join("bad"))
            .args(["--shard", bad])
            .assert()
            .failure()
            .stderr(predicate::str::contains("shard"));
    }
}

#[test]
fn cascade_is_a_solver_of_ik_and_eval_and_answers_where_a_weak_network_misses() {
    // The 5-epoch model misses the paths by millimetres; the cascade (what
    // the ROS 2 node runs) falls back where it must and never fails.
    let (_, _, model) = trained();
    let stdout = stdout_of(nik().args(["eval", "sim", "--model"]).arg(model).args([
        "--solver",
        "net,cascade",
        "--path",
        "star",
        "--json",
    ]));
    let lines = json_lines(&stdout);
    assert_eq!(lines.len(), 2, "{stdout}");
    let (net, cascade) = (&lines[0], &lines[1]);
    assert_eq!(cascade["solver"], "cascade");
    check_metrics_row(cascade);
    assert!(net["max_mm"].as_f64().unwrap() > 1.0, "{net}");
    assert_eq!(cascade["failures"], 0, "{cascade}");
    assert!(cascade["max_mm"].as_f64().unwrap() <= 1.0, "{cascade}");
    // One target far from home: answered within the cascade's 1 mm,
    // the residual recomputed here by FK.
    let q_far = [0.9, 0.8, 2.0];
    let fk = stdout_of(nik().args(["fk", "sim", "0.9", "0.8", "2.0", "--json"]));
    let p: Value = serde_json::from_str(&fk).unwrap();
    let target: Vec<f64> = (0..3).map(|i| p["position"][i].as_f64().unwrap()).collect();
    let arg = format!("{},{},{}", target[0], target[1], target[2]);
    let answer: Value = serde_json::from_str(&stdout_of(
        nik()
            .args([
                "ik", "sim", "--solver", "cascade", "--json", "--target", &arg, "--model",
            ])
            .arg(model),
    ))
    .unwrap();
    let q: Vec<String> = (0..3)
        .map(|i| answer["joints"][i].as_f64().unwrap().to_string())
        .collect();
    let reached: Value =
        serde_json::from_str(&stdout_of(nik().args(["fk", "sim", "--json"]).args(&q))).unwrap();
    let miss: f64 = (0..3)
        .map(|i| (reached["position"][i].as_f64().unwrap() - target[i]).powi(2))
        .sum::<f64>()
        .sqrt();
    assert!(miss <= 1e-3, "cascade misses {q_far:?}'s point by {miss} m");
    assert!((answer["residual_m"].as_f64().unwrap() - miss).abs() < 1e-9);
    // Listed in both commands' help; refused without a model.
    for cmd in ["ik", "eval"] {
        let help = stdout_of(nik().args([cmd, "--help"]));
        assert!(help.contains("cascade"), "{cmd} --help: {help}");
    }
    nik()
        .args(["ik", "sim", "--solver", "cascade", "--target", &arg])
        .assert()
        .failure()
        .stderr(predicates::str::contains("--solver cascade needs --model"));
}

/// NIK_KERNEL is refused by the CLI with its value, before any work: an
/// unknown name always, a kernel the CPU lacks where it lacks it (forcing
/// it would die by SIGILL), and a kernel it has is honoured.
#[test]
fn a_bad_nik_kernel_is_an_error_not_a_panic() {
    nik()
        .args(["fk", "sim", "--", "0", "0", "0"])
        .env("NIK_KERNEL", "avx3")
        .assert()
        .code(1)
        .stderr(predicate::str::contains(
            "NIK_KERNEL=\"avx3\" is not a kernel",
        ))
        .stderr(predicate::str::contains("panicked").not());
    let has_avx512 = std::arch::is_x86_feature_detected!("avx512f");
    let forced = nik()
        .args(["fk", "sim", "--", "0", "0", "0"])
        .env("NIK_KERNEL", "avx512")
        .assert();
    if has_avx512 {
        forced.success();
    } else {
        forced
            .code(1)
            .stderr(predicate::str::contains("this CPU lacks avx512f"))
            .stderr(predicate::str::contains("panicked").not());
    }
    nik()
        .args(["fk", "sim", "--", "0", "0", "0"])
        .env("NIK_KERNEL", "scalar")
        .assert()
        .success();
}
