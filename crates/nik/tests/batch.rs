//! The batch form of `nik ik` (issue 13): `--targets poses.csv --out
//! answers.csv`. Targets are made by `nik fk` from known joints, every
//! answer row is checked by a second `nik fk`, a missed target is a row
//! with `converged = false` (exit 0), and bad input is refused before
//! anything is solved, naming the file, the line and the column, with no
//! output written.

use std::path::{Path, PathBuf};

use predicates::prelude::*;
use serde_json::Value;

mod common;
use common::{angle_between, fk_pose as fk, json_of, nik, repo_file, trained};

fn six_axis() -> String {
    repo_file("robots/six-axis.urdf")
}

fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// A tool pose from `nik fk`: (position, orientation quaternion).
type FkPose = (Vec<f64>, Vec<f64>);

fn row(v: &[f64]) -> String {
    v.iter()
        .map(|x| format!("{x:?}"))
        .collect::<Vec<_>>()
        .join(",")
}

/// A targets file made by `nik fk ROBOT q` for each `q`: position rows, or
/// pose rows with `pose`, with current joints `q + 0.1` with `currents`.
fn targets_file(
    dir: &Path,
    robot: &str,
    joints: &[Vec<f64>],
    pose: bool,
    currents: bool,
) -> (PathBuf, Vec<FkPose>) {
    let n = joints[0].len();
    let mut header = vec!["x,y,z".to_string()];
    if pose {
        header.push("qx,qy,qz,qw".into());
    }
    if currents {
        header.extend((1..=n).map(|k| format!("q{k}_in")));
    }
    let mut text = header.join(",") + "\n";
    let mut poses = Vec::new();
    for q in joints {
        let (p, o) = fk(robot, q);
        let mut values = p.clone();
        if pose {
            values.extend(&o);
        }
        if currents {
            values.extend(q.iter().map(|v| v + 0.1));
        }
        text += &(row(&values) + "\n");
        poses.push((p, o));
    }
    let name = format!("targets-{}-{pose}-{currents}.csv", poses.len());
    let file = dir.join(name);
    std::fs::write(&file, text).unwrap();
    (file, poses)
}

/// One parsed answers row.
struct AnswerRow {
    joints: Vec<f64>,
    residual_m: Option<f64>,
    residual_rad: Option<f64>,
    converged: bool,
    us: f64,
}

fn read_answers(file: &Path, dof: usize) -> Vec<AnswerRow> {
    let text = std::fs::read_to_string(file).unwrap();
    let mut lines = text.lines();
    let mut want: Vec<String> = (1..=dof).map(|k| format!("q{k}")).collect();
    want.extend(["residual_m", "residual_rad", "converged", "us"].map(String::from));
    assert_eq!(lines.next().unwrap(), want.join(","));
    let num = |s: &str| (!s.is_empty()).then(|| s.parse::<f64>().unwrap());
    lines
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            assert_eq!(f.len(), dof + 4, "{l}");
            AnswerRow {
                joints: f[..dof].iter().map(|s| s.parse().unwrap()).collect(),
                residual_m: num(f[dof]),
                residual_rad: num(f[dof + 1]),
                converged: f[dof + 2].parse().unwrap(),
                us: f[dof + 3].parse().unwrap(),
            }
        })
        .collect()
}

/// Runs a batch that must succeed; its summary JSON.
fn batch(robot: &str, targets: &Path, out: &Path, solver: Option<&str>) -> Value {
    let mut cmd = nik();
    cmd.args(["ik", robot, "--targets"])
        .arg(targets)
        .arg("--out")
        .arg(out)
        .arg("--json");
    if let Some(s) = solver {
        cmd.args(["--solver", s]);
    }
    json_of(&mut cmd)
}

fn check_summary(v: &Value, n: usize, solved: usize) {
    assert_eq!(v["n"].as_u64().unwrap() as usize, n, "{v}");
    assert_eq!(v["solved"].as_u64().unwrap() as usize, solved, "{v}");
    let rate = v["success_rate"].as_f64().unwrap();
    assert!((rate - solved as f64 / n as f64).abs() < 1e-12, "{v}");
    let (median, p99) = (
        v["median_us"].as_f64().unwrap(),
        v["p99_us"].as_f64().unwrap(),
    );
    assert!(median >= 0.0 && p99 >= median, "{v}");
}

/// Every answer row reaches its target, checked by `nik fk`.
fn check_rows(robot: &str, rows: &[AnswerRow], poses: &[FkPose], pose: bool) {
    assert_eq!(rows.len(), poses.len());
    for (r, (p, o)) in rows.iter().zip(poses) {
        assert!(r.converged && r.us >= 0.0);
        let (p2, o2) = fk(robot, &r.joints);
        let dp = max_diff(&p2, p);
        assert!(dp < 1e-9, "position off by {dp:e} m");
        assert!(r.residual_m.unwrap() < 1e-9);
        if pose {
            let da = angle_between(&o2, o);
            assert!(da < 1e-8, "orientation off by {da:e} rad");
            assert!(r.residual_rad.unwrap() < 1e-8);
        } else {
            assert!(
                r.residual_rad.is_none(),
                "residual_rad is empty for positions"
            );
        }
    }
}

#[test]
fn position_batches_on_sim_are_fk_consistent_for_every_solver() {
    let dir = tempfile::tempdir().unwrap();
    let joints = vec![
        vec![0.4, 0.9, 1.3],
        vec![-0.3, 0.6, 0.8],
        vec![0.0, 1.0, 1.0],
        vec![0.2, 1.2, 1.6],
    ];
    for currents in [false, true] {
        let (file, poses) = targets_file(dir.path(), "sim", &joints, false, currents);
        for solver in [None, Some("analytic"), Some("dls"), Some("global")] {
            let out = dir
                .path()
                .join(format!("answers-{currents}-{solver:?}.csv"));
            let v = batch("sim", &file, &out, solver);
            check_summary(&v, joints.len(), joints.len());
            assert_eq!(v["success_rate"].as_f64(), Some(1.0));
            check_rows("sim", &read_answers(&out, 3), &poses, false);
        }
    }
}

#[test]
fn pose_batches_on_a_urdf_and_on_sim_are_fk_consistent() {
    let dir = tempfile::tempdir().unwrap();
    let urdf = six_axis();
    let joints = vec![
        vec![0.0, 0.5, 0.5, 0.0, 0.3, 0.0],
        vec![0.7, -0.4, 1.1, -2.0, 1.3, 4.0],
    ];
    for currents in [false, true] {
        let (file, poses) = targets_file(dir.path(), &urdf, &joints, true, currents);
        for solver in [None, Some("global")] {
            let out = dir.path().join(format!("six-{currents}-{solver:?}.csv"));
            let v = batch(&urdf, &file, &out, solver);
            check_summary(&v, 2, 2);
            check_rows(&urdf, &read_answers(&out, 6), &poses, true);
        }
    }
    // Position rows on the URDF chain (dls from its rest pose / from q_in).
    let (file, poses) = targets_file(dir.path(), &urdf, &joints[..1], false, true);
    let out = dir.path().join("six-positions.csv");
    check_summary(&batch(&urdf, &file, &out, None), 1, 1);
    check_rows(&urdf, &read_answers(&out, 6), &poses, false);
    // Pose rows on a DH robot: the pose solvers.
    let sim_joints = vec![vec![0.4, 0.9, 1.3], vec![-0.3, 0.6, 0.8]];
    let (file, poses) = targets_file(dir.path(), "sim", &sim_joints, true, true);
    let out = dir.path().join("sim-poses.csv");
    check_summary(&batch("sim", &file, &out, None), 2, 2);
    check_rows("sim", &read_answers(&out, 3), &poses, true);
    // Without --json: one line with the same numbers.
    let human = nik()
        .args(["ik", "sim", "--targets"])
        .arg(&file)
        .arg("--out")
        .arg(&out)
        .assert()
        .success()
        .get_output()
        .stdout
        .clone();
    let human = String::from_utf8(human).unwrap();
    assert!(human.contains("2 of 2 targets solved"), "{human}");
    assert_eq!(human.lines().count(), 1, "{human}");
}

#[test]
fn an_unreachable_target_is_a_row_not_an_error() {
    let dir = tempfile::tempdir().unwrap();
    let urdf = six_axis();
    let good = [
        vec![0.0, 0.5, 0.5, 0.0, 0.3, 0.0],
        vec![0.7, -0.4, 1.1, -2.0, 1.3, 4.0],
    ];
    let (a, oa) = fk(&urdf, &good[0]);
    let (b, ob) = fk(&urdf, &good[1]);
    // Inside the summed reach but below the floor: out of the arm's reach.
    let text = format!(
        "x,y,z,qx,qy,qz,qw\n{},{}\n0,0,-0.9,0,0,0,1\n{},{}\n",
        row(&a),
        row(&oa),
        row(&b),
        row(&ob)
    );
    let file = dir.path().join("mixed.csv");
    std::fs::write(&file, text).unwrap();
    let out = dir.path().join("mixed-answers.csv");
    let v = batch(&urdf, &file, &out, Some("dls"));
    check_summary(&v, 3, 2);
    let rows = read_answers(&out, 6);
    assert!(rows[0].converged && rows[2].converged);
    assert!(!rows[1].converged, "the unreachable row");
    // Its best joints and residuals are still written.
    assert!(rows[1].residual_m.unwrap() > 1e-3);
    assert!(rows[1].residual_rad.is_some());
    let (p, _) = fk(&urdf, &rows[1].joints);
    let r = (p[0] * p[0] + p[1] * p[1] + (p[2] + 0.9) * (p[2] + 0.9)).sqrt();
    assert!((r - rows[1].residual_m.unwrap()).abs() < 1e-9);
    check_rows(
        &urdf,
        &[rows.into_iter().nth(2).unwrap()],
        &[(b.clone(), ob.clone())],
        true,
    );
}

/// `nik ik ARGS --targets FILE(text) --out OUT` fails naming every part of
/// `message`, and writes no OUT.
fn refused(robot: &str, text: &str, extra: &[&str], message: &[&str]) {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("targets.csv");
    std::fs::write(&file, text).unwrap();
    let out = dir.path().join("answers.csv");
    let assert = nik()
        .args(["ik", robot, "--targets"])
        .arg(&file)
        .arg("--out")
        .arg(&out)
        .args(extra)
        .assert()
        .failure()
        .stdout(predicate::str::is_empty());
    let stderr = String::from_utf8_lossy(&assert.get_output().stderr).into_owned();
    for part in message {
        assert!(stderr.contains(part), "{text:?}: {stderr} (want {part})");
    }
    assert!(!out.exists(), "{text:?}: an output was written");
    assert_eq!(std::fs::read_to_string(&file).unwrap(), text);
}

#[test]
fn bad_input_is_refused_naming_the_file_line_and_column() {
    let file = ["targets.csv"];
    let cases: &[(&str, &[&str])] = &[
        (
            "x,y,z\n0.1,0.2,0.05\n0.1,abc,0.05\n",
            &["line 3, column 2 (`y`)", "\"abc\" is not a number"],
        ),
        ("x,y,z\n0.1,0.2\n", &["line 2, column 3 (`z`)", "missing"]),
        ("x,y\n0.1,0.2\n", &["line 1, column 3 (`z`)", "missing"]),
        (
            "x,y,z,q1_in,q2_in\n0.1,0.2,0.05,0.1,0.2\n",
            &["line 1, column 6 (`q3_in`)", "3 joints"],
        ),
        (
            "x,y,z,q1_in,q2_in,q3_in,q4_in\n0.1,0.2,0.05,0.1,0.2,0.3,0.4\n",
            &["line 1, column 7 (`q4_in`)", "3 joints"],
        ),
        (
            "x,y,z,qx,qy,qz,qw\n0.1,0.2,0.05,0,0,0,1\n0.1,0.2,0.05,0,0,0,0\n",
            &["line 3, column 4 (`qx,qy,qz,qw`)", "quaternion"],
        ),
        (
            "x,y,z\n0.1,0.2,NaN\n",
            &["line 2, column 3 (`z`)", "not a finite number"],
        ),
        (
            "x,y,z,q1_in,q2_in,q3_in\n0.1,0.2,0.05,0.2,1.2,9\n",
            &["line 2, column 6 (`q3_in`)", "outside its limits"],
        ),
        ("x,y,z,w\n0.1,0.2,0.05,1\n", &["line 1, column 4 (`w`)"]),
        ("x,y,z\n", &["line 2", "no targets"]),
        ("", &["line 1", "empty"]),
    ];
    for (text, message) in cases {
        let mut want: Vec<&str> = file.to_vec();
        want.extend(message.iter());
        refused("sim", text, &[], &want);
    }
    // The same file in a URDF batch: its joint count.
    refused(
        &six_axis(),
        "x,y,z,q1_in,q2_in,q3_in\n0.1,0.2,0.05,0.1,0.2,0.3\n",
        &[],
        &["targets.csv", "line 1, column 7 (`q4_in`)", "6 joints"],
    );
    // Pose rows need a pose solver, named.
    refused(
        "sim",
        "x,y,z,qx,qy,qz,qw\n0.1,0.2,0.05,0,0,0,1\n",
        &["--solver", "analytic"],
        &[
            "targets.csv",
            "pose solver",
            "analytic solves for tool positions only",
        ],
    );
}

#[test]
fn flags_and_outputs_are_checked_before_solving() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("targets.csv");
    let text = "x,y,z\n0.1,0.2,0.05\n";
    std::fs::write(&file, text).unwrap();
    // The output may not be the input.
    nik()
        .args(["ik", "sim", "--targets"])
        .arg(&file)
        .arg("--out")
        .arg(&file)
        .assert()
        .failure()
        .stderr(predicate::str::contains("targets.csv").and(predicate::str::contains("input")));
    assert_eq!(std::fs::read_to_string(&file).unwrap(), text);
    // Nor the robot file.
    let robot = dir.path().join("arm.toml");
    std::fs::write(
        &robot,
        std::process::Command::new(common::nik_bin())
            .args(["robot", "show", "sim", "--toml"])
            .output()
            .unwrap()
            .stdout,
    )
    .unwrap();
    let before = std::fs::read(&robot).unwrap();
    nik()
        .arg("ik")
        .arg(&robot)
        .arg("--targets")
        .arg(&file)
        .arg("--out")
        .arg(&robot)
        .assert()
        .failure()
        .stderr(predicate::str::contains("input"));
    assert_eq!(std::fs::read(&robot).unwrap(), before);
    // Nor a directory.
    nik()
        .args(["ik", "sim", "--targets"])
        .arg(&file)
        .arg("--out")
        .arg(dir.path())
        .assert()
        .failure();
    let out = dir.path().join("answers.csv");
    for extra in [
        &["--target", "0.1,0.2,0.05"][..],
        &["--all"],
        &["--current", "0.2,1.2,1.6"],
        &["--orientation", "0,0,0,1"],
    ] {
        nik()
            .args(["ik", "sim", "--targets"])
            .arg(&file)
            .arg("--out")
            .arg(&out)
            .args(extra)
            .assert()
            .failure()
            .stderr(predicate::str::contains("cannot be used with"));
        assert!(!out.exists(), "{extra:?}");
    }
    // --out belongs to --targets, which needs it.
    nik()
        .args(["ik", "sim", "--targets"])
        .arg(&file)
        .assert()
        .failure()
        .stderr(predicate::str::contains("--out"));
    nik()
        .args(["ik", "sim", "--target", "0.1,0.2,0.05", "--out"])
        .arg(&out)
        .assert()
        .failure();
    assert!(!out.exists());
    // A missing targets file names it.
    nik()
        .args(["ik", "sim", "--targets"])
        .arg(dir.path().join("nowhere.csv"))
        .arg("--out")
        .arg(&out)
        .assert()
        .failure()
        .stderr(predicate::str::contains("nowhere.csv"));
    assert!(!out.exists());
}

#[test]
fn network_solvers_answer_batches_and_their_model_is_an_input() {
    let dir = tempfile::tempdir().unwrap();
    let model = trained().2.as_path();
    let joints = vec![
        vec![0.4, 0.9, 1.3],
        vec![-0.3, 0.6, 0.8],
        vec![0.0, 1.0, 1.0],
    ];
    let (file, poses) = targets_file(dir.path(), "sim", &joints, false, true);
    for solver in ["net", "net+refine", "cascade"] {
        let out = dir.path().join(format!("{solver}.csv"));
        let v = json_of(
            nik()
                .args(["ik", "sim", "--model"])
                .arg(model)
                .args(["--solver", solver, "--json", "--targets"])
                .arg(&file)
                .arg("--out")
                .arg(&out),
        );
        assert_eq!(v["n"], 3, "{v}");
        let rows = read_answers(&out, 3);
        for (r, (p, _)) in rows.iter().zip(&poses) {
            // The residual is the answer's own, checked by `nik fk`.
            let (p2, _) = fk("sim", &r.joints);
            let d = p2
                .iter()
                .zip(p)
                .map(|(a, b)| (a - b).powi(2))
                .sum::<f64>()
                .sqrt();
            assert!((d - r.residual_m.unwrap()).abs() < 1e-9, "{solver}");
        }
        if solver == "cascade" {
            check_summary(&v, 3, 3);
        }
    }
    // The model is an input: never an output.
    let before = std::fs::read(model).unwrap();
    nik()
        .args(["ik", "sim", "--model"])
        .arg(model)
        .arg("--targets")
        .arg(&file)
        .arg("--out")
        .arg(model)
        .assert()
        .failure()
        .stderr(predicate::str::contains("input"));
    assert_eq!(std::fs::read(model).unwrap(), before);
    // Pose rows and a network solver: refused, naming it.
    let (poses_file, _) = targets_file(dir.path(), "sim", &joints, true, false);
    nik()
        .args(["ik", "sim", "--model"])
        .arg(model)
        .arg("--targets")
        .arg(&poses_file)
        .arg("--out")
        .arg(dir.path().join("x.csv"))
        .assert()
        .failure()
        .stderr(predicate::str::contains(
            "net solves for tool positions only",
        ));
}

/// Issue 22: `--solver net` called every answer of the star path solved
/// (`success_rate` 1.0) while rows missed by 0.02-0.17 m. Every solver's
/// rows are `converged` exactly when FK (nik-kinematics, in-process) puts
/// the answer within the tolerance asked for, and `solved` counts them.
#[test]
fn a_batch_is_converged_exactly_where_fk_meets_the_tolerance_for_every_solver() {
    let dir = tempfile::tempdir().unwrap();
    let model = trained().2.as_path();
    let star = dir.path().join("star.csv");
    nik()
        .args(["path", "sim", "star", "--out"])
        .arg(&star)
        .assert()
        .success();
    let targets: Vec<[f64; 3]> = std::fs::read_to_string(&star)
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|s| s.parse().unwrap()).collect();
            [v[0], v[1], v[2]]
        })
        .collect();
    let sim = nik_kinematics::preset("sim").unwrap();
    for (solver, tolerance, default) in [
        ("net", None, 1e-3),
        ("net", Some("0.2"), 0.2),
        ("net+refine", None, 1e-10),
        ("cascade", None, 1e-3),
        ("dls", Some("1e-6"), 1e-6),
        ("analytic", None, 1e-10),
    ] {
        let out = dir.path().join(format!("{solver}-{tolerance:?}.csv"));
        let mut cmd = nik();
        cmd.args(["ik", "sim", "--solver", solver, "--json", "--targets"])
            .arg(&star)
            .arg("--out")
            .arg(&out);
        if solver != "dls" && solver != "analytic" {
            cmd.arg("--model").arg(model);
        }
        if let Some(t) = tolerance {
            cmd.args(["--tolerance", t]);
        }
        let v = json_of(&mut cmd);
        let rows = read_answers(&out, 3);
        assert_eq!(rows.len(), targets.len());
        let mut solved = 0;
        for (r, p) in rows.iter().zip(&targets) {
            let miss = nik_kinematics::distance(sim.fk(&r.joints).unwrap(), *p);
            assert!((r.residual_m.unwrap() - miss).abs() < 1e-12, "{solver}");
            assert_eq!(
                r.converged,
                miss <= default,
                "{solver} {tolerance:?}: {miss} m"
            );
            solved += usize::from(r.converged);
        }
        check_summary(&v, targets.len(), solved);
        if solver == "net" && tolerance.is_none() {
            // The small network from home misses most of the star.
            assert!(solved < targets.len(), "{v}");
        }
    }
}
