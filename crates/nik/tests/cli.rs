//! The `nik` command as a user runs it: outputs checked against the
//! library's oracles, and bad input checked for a clear message, a non-zero
//! exit and no output file.

use std::path::{Path, PathBuf};

use predicates::prelude::*;
use serde_json::Value;

mod common;
use common::{json_of, nik, repo_file};

fn vec_of(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

#[test]
fn fk_takes_negative_joints_and_matches_the_spec_equations() {
    let v = json_of(nik().args(["fk", "sim", "-0.5", "1", "1", "--json"]));
    let p = vec_of(&v["position"]);
    // SPEC 1.1
    let (a, b) = (1.0f64, 1.0 + std::f64::consts::PI - 1.0);
    let x = 0.25 * a.cos() + 0.2 * b.cos();
    let r = 0.25 * a.sin() + 0.2 * b.sin();
    let want = [x, r * (-0.5f64).cos(), r * (-0.5f64).sin()];
    for i in 0..3 {
        assert!((p[i] - want[i]).abs() < 1e-12, "{p:?} vs {want:?}");
    }
    let deg = json_of(nik().args([
        "fk",
        "sim",
        "--deg",
        "--json",
        "--",
        "-28.64788975654116",
        "57.29577951308232",
        "57.29577951308232",
    ]));
    let pd = vec_of(&deg["position"]);
    for i in 0..3 {
        assert!((pd[i] - want[i]).abs() < 1e-12);
    }
}

#[test]
fn ik_round_trips_through_fk_for_every_solver() {
    let q = [0.3, 1.1, 1.9];
    let p = vec_of(&json_of(nik().args(["fk", "sim", "0.3", "1.1", "1.9", "--json"]))["position"]);
    let target = format!("{},{},{}", p[0], p[1], p[2]);
    for solver in ["analytic", "dls"] {
        let v = json_of(nik().args([
            "ik",
            "sim",
            "--target",
            &target,
            "--current",
            "0.25,1.15,1.85",
            "--solver",
            solver,
            "--json",
        ]));
        let joints = vec_of(&v["joints"]);
        assert!(v["residual_m"].as_f64().unwrap() < 1e-9, "{solver}: {v}");
        for i in 0..3 {
            assert!((joints[i] - q[i]).abs() < 1e-6, "{solver}: {joints:?}");
        }
    }
    let all = json_of(nik().args(["ik", "real", "--target", "0.1,-0.05,0.2", "--all", "--json"]));
    let sols = all["solutions"].as_array().unwrap();
    assert!(!sols.is_empty());
    for s in sols {
        let s = vec_of(s);
        let args: Vec<String> = s.iter().map(|v| v.to_string()).collect();
        let mut cmd = nik();
        cmd.args(["fk", "real", "--json", "--"]).args(&args);
        let back = vec_of(&json_of(&mut cmd)["position"]);
        let err =
            ((back[0] - 0.1).powi(2) + (back[1] + 0.05).powi(2) + (back[2] - 0.2).powi(2)).sqrt();
        assert!(err < 1e-12, "{s:?} misses by {err}");
    }
}

#[test]
fn ik_refuses_unreachable_and_non_finite_targets() {
    nik()
        .args(["ik", "sim", "--target", "0,1,0"])
        .assert()
        .failure()
        .stderr(predicate::str::contains("unreachable").and(predicate::str::contains("0.55")));
    nik()
        .args(["ik", "sim", "--target", "0,1,0", "--solver", "dls"])
        .assert()
        .failure()
        .stderr(predicate::str::contains("did not converge"));
    nik()
        .args(["ik", "sim", "--target", "nan,0.2,0"])
        .assert()
        .failure()
        .stderr(predicate::str::contains("not a finite number"));
    nik()
        .args(["ik", "sim", "--target", "0,0.3"])
        .assert()
        .failure()
        .stderr(predicate::str::contains("three comma-separated"));
}

#[test]
fn wrong_joint_counts_and_unknown_robots_are_clear_errors() {
    nik()
        .args(["fk", "sim", "0.1", "0.2"])
        .assert()
        .failure()
        .stderr(predicate::str::contains("has 3 joints").and(predicate::str::contains("got 2")));
    nik()
        .args(["ik", "sim", "--target", "0,0.3,0", "--current", "0,1"])
        .assert()
        .failure()
        .stderr(predicate::str::contains("--current"));
    nik().args(["fk", "nosuch", "0"]).assert().failure().stderr(
        predicate::str::contains("unknown robot `nosuch`")
            .and(predicate::str::contains("sim, real")),
    );
}

#[test]
fn a_malformed_robot_file_names_the_file_and_field() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(repo_file("robots/desk-arm.toml")).unwrap();
    let cases = [
        ("missing.toml", text.replacen("d = 0.12\n", "", 1), "`d`"),
        (
            "extra.toml",
            text.replacen("d = 0.12\n", "d = 0.12\nmass = 1\n", 1),
            "mass",
        ),
        (
            "nan.toml",
            text.replacen("a = 0.22", "a = nan", 1),
            "joint[2].a",
        ),
        (
            "minmax.toml",
            text.replacen("min = -0.2\nmax = 2.8", "min = 2.8\nmax = -0.2", 1),
            "joint[2].min",
        ),
    ];
    for (name, body, field) in cases {
        let path = dir.path().join(name);
        std::fs::write(&path, body).unwrap();
        nik()
            .args(["robot", "show", path.to_str().unwrap()])
            .assert()
            .failure()
            .stderr(predicate::str::contains(name).and(predicate::str::contains(field)));
    }
}

#[test]
fn robot_list_and_show() {
    nik()
        .args(["robot", "list"])
        .assert()
        .success()
        .stdout(predicate::str::contains("sim").and(predicate::str::contains("real")));
    nik()
        .args(["robot", "show", "real"])
        .assert()
        .success()
        .stdout(predicate::str::contains("analytic"));
    let toml = nik()
        .args(["robot", "show", "sim", "--toml"])
        .assert()
        .success()
        .get_output()
        .stdout
        .clone();
    let robot = nik_kinematics::Robot::from_toml_str(std::str::from_utf8(&toml).unwrap(), "stdout")
        .unwrap();
    assert_eq!(robot, nik_kinematics::preset("sim").unwrap());
}

fn rows_of(path: &Path) -> nik_data::Dataset {
    nik_data::read(path).unwrap()
}

#[test]
fn dataset_is_reproducible_across_thread_counts_and_formats() {
    let dir = tempfile::tempdir().unwrap();
    let one = dir.path().join("one.parquet");
    let two = dir.path().join("two.parquet");
    let csv = dir.path().join("d.csv");
    let args = [
        "dataset",
        "sim",
        "--grid",
        "6",
        "--samples",
        "2",
        "--seed",
        "7",
        "--out",
    ];
    nik()
        .args(["--threads", "1"])
        .args(args)
        .arg(&one)
        .assert()
        .success();
    nik()
        .args(["--threads", "2"])
        .args(args)
        .arg(&two)
        .assert()
        .success();
    nik().args(args).arg(&csv).assert().success();
    assert_eq!(std::fs::read(&one).unwrap(), std::fs::read(&two).unwrap());
    let d = rows_of(&one);
    assert_eq!(d.rows(), 6 * 6 * 6 * 2);
    assert_eq!(d.values(), rows_of(&csv).values());
}

#[test]
fn unwritable_outputs_fail_without_leaving_files() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("no/such/dir/d.parquet");
    nik()
        .args(["dataset", "sim", "--grid", "3", "--out"])
        .arg(&missing)
        .assert()
        .failure()
        .stderr(predicate::str::contains("d.parquet"));
    let bad_ext = dir.path().join("d.xlsx");
    nik()
        .args(["dataset", "sim", "--grid", "3", "--out"])
        .arg(&bad_ext)
        .assert()
        .failure();
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
}

fn assert_pictures(dir: &Path) {
    for ext in ["png", "svg"] {
        let p: PathBuf = dir.join(format!("workspace.{ext}"));
        assert!(
            std::fs::metadata(&p)
                .map(|m| m.len() > 1000)
                .unwrap_or(false),
            "{}",
            p.display()
        );
    }
}

#[test]
fn an_unfamiliar_arm_works_end_to_end() {
    let arm = repo_file("robots/desk-arm.toml");
    let p = vec_of(&json_of(nik().args(["fk", &arm, "0.4", "1.0", "-1.1", "--json"]))["position"]);
    let target = format!("{},{},{}", p[0], p[1], p[2]);
    let v = json_of(nik().args(["ik", &arm, "--target", &target, "--solver", "dls", "--json"]));
    assert!(v["residual_m"].as_f64().unwrap() < 1e-9);
    // Not only the solver's word: FK of the answer hits the target.
    let q: Vec<String> = vec_of(&v["joints"]).iter().map(|x| x.to_string()).collect();
    let mut fk = nik();
    fk.args(["fk", &arm, "--json", "--"]).args(&q);
    let back = vec_of(&json_of(&mut fk)["position"]);
    let miss =
        ((back[0] - p[0]).powi(2) + (back[1] - p[1]).powi(2) + (back[2] - p[2]).powi(2)).sqrt();
    assert!(miss < 1e-9, "dls answer {q:?} misses by {miss} m");
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("desk.parquet");
    nik()
        .args(["dataset", &arm, "--grid", "5", "--samples", "2", "--out"])
        .arg(&data)
        .assert()
        .success();
    assert_eq!(rows_of(&data).rows(), 250);
    let pics = dir.path().join("pics");
    nik()
        .args(["plot", "workspace", &arm, "--grid", "8", "--out"])
        .arg(&pics)
        .assert()
        .success();
    assert_pictures(&pics);
    let pics2 = dir.path().join("pics2");
    nik()
        .args(["plot", "workspace"])
        .arg(&data)
        .args(["--robot", &arm, "--out"])
        .arg(&pics2)
        .assert()
        .success();
    assert_pictures(&pics2);

    let four = repo_file("robots/four-link.toml");
    let p = vec_of(
        &json_of(nik().args(["fk", &four, "0.2", "0.9", "-1.0", "0.3", "--json"]))["position"],
    );
    let target = format!("{},{},{}", p[0], p[1], p[2]);
    let v = json_of(nik().args(["ik", &four, "--target", &target, "--json"]));
    assert!(v["residual_m"].as_f64().unwrap() < 1e-9);
    let q: Vec<String> = vec_of(&v["joints"]).iter().map(|x| x.to_string()).collect();
    let mut fk = nik();
    fk.args(["fk", &four, "--json", "--"]).args(&q);
    let back = vec_of(&json_of(&mut fk)["position"]);
    let miss =
        ((back[0] - p[0]).powi(2) + (back[1] - p[1]).powi(2) + (back[2] - p[2]).powi(2)).sqrt();
    assert!(
        miss < 1e-9,
        "dls answer {q:?} on the 4-joint arm misses by {miss} m"
    );
    nik()
        .args(["ik", &four, "--target", &target, "--solver", "analytic"])
        .assert()
        .failure()
        .stderr(predicate::str::contains("3 joints"));
}

#[test]
fn a_csv_path_round_trips_through_path_and_eval() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("star.csv");
    nik()
        .args(["path", "real", "star", "--out"])
        .arg(&csv)
        .assert()
        .success();
    let text = std::fs::read_to_string(&csv).unwrap();
    assert!(text.starts_with("x,y,z\n"));
    assert_eq!(text.lines().count(), 401);
    let from_file = json_of(
        nik()
            .args(["eval", "real", "--solver", "analytic", "--json", "--path"])
            .arg(&csv),
    );
    let builtin = json_of(nik().args([
        "eval", "real", "--solver", "analytic", "--json", "--path", "star",
    ]));
    for key in ["ise", "max_mm", "max_step_rad"] {
        assert_eq!(from_file[key], builtin[key], "{key}");
    }
    assert!(from_file["ise"].as_f64().unwrap() < 1e-20);
    let bad = dir.path().join("bad.csv");
    std::fs::write(&bad, "x,y,z\n0.1,0.2\n").unwrap();
    nik()
        .args(["eval", "real", "--path"])
        .arg(&bad)
        .assert()
        .failure()
        .stderr(predicate::str::contains("bad.csv"));
}
