//! Issue 11's and issue 22's findings through the `nik` command: no user
//! file lost or damaged, no absurd input accepted, no misleading message,
//! no answer called solved that misses. Each test is named after its
//! finding.
//!
//! Over 600 lines on purpose: one test per hardening finding, named after it,
//! so the list reads as the checklist.

use std::fs;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use nik_infer::{Activation, ColdStartMeta, OutputMode, SolverKind, Target};
use nik_kinematics::{Pose, Robot, distance, transform::angle_between};
use predicates::prelude::*;
use serde_json::Value;

mod common;
use common::{json_of, mkfifo, nik, repo_file};

fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

/// A small sim model (grid 6, two epochs), trained once per test process.
fn sim_model() -> &'static Path {
    static MODEL: OnceLock<PathBuf> = OnceLock::new();
    MODEL.get_or_init(|| {
        let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
            .join(format!("hardening-{}", std::process::id()));
        fs::create_dir_all(&dir).unwrap();
        let data = dir.join("small.parquet");
        nik()
            .args(["dataset", "sim", "--grid", "6", "--samples", "2", "--out"])
            .arg(&data)
            .assert()
            .success();
        let model = dir.join("small.nikm");
        nik()
            .args(["train", "sim", "--epochs", "2", "--data"])
            .arg(&data)
            .arg("--out")
            .arg(&model)
            .assert()
            .success();
        model
    })
}

/// A small sim dataset in `dir`.
fn small_data(dir: &Path, name: &str) -> PathBuf {
    let data = dir.join(name);
    nik()
        .args(["dataset", "sim", "--grid", "5", "--samples", "1", "--out"])
        .arg(&data)
        .assert()
        .success();
    data
}

// ---------------------------------------------------------------------
// Data loss and damage

#[cfg(unix)]
#[test]
fn out_that_is_a_fifo_is_refused_not_replaced() {
    use std::os::unix::fs::FileTypeExt;
    let dir = tempfile::tempdir().unwrap();
    let fifo = dir.path().join("out.onnx");
    mkfifo(&fifo);
    nik()
        .args(["model", "export"])
        .arg(sim_model())
        .arg("--onnx")
        .arg(&fifo)
        .assert()
        .failure()
        .stderr(predicate::str::contains("FIFO").and(predicate::str::contains("out.onnx")));
    let csv = dir.path().join("d.csv");
    mkfifo(&csv);
    nik()
        .args(["dataset", "sim", "--grid", "3", "--out"])
        .arg(&csv)
        .assert()
        .failure()
        .stderr(predicate::str::contains("FIFO"));
    nik()
        .args(["path", "sim", "circle", "--out"])
        .arg(&csv)
        .assert()
        .failure()
        .stderr(predicate::str::contains("FIFO"));
    for p in [&fifo, &csv] {
        assert!(fs::symlink_metadata(p).unwrap().file_type().is_fifo());
    }
    assert_eq!(names(dir.path()), ["d.csv", "out.onnx"]);
}

#[cfg(unix)]
#[test]
fn out_that_is_a_symlink_replaces_its_target_and_stays_a_link() {
    let dir = tempfile::tempdir().unwrap();
    let real = dir.path().join("v1.csv");
    fs::write(&real, "old").unwrap();
    let link = dir.path().join("latest.csv");
    std::os::unix::fs::symlink(&real, &link).unwrap();
    nik()
        .args(["path", "sim", "star", "--out"])
        .arg(&link)
        .assert()
        .success();
    assert!(
        fs::symlink_metadata(&link)
            .unwrap()
            .file_type()
            .is_symlink()
    );
    assert!(fs::read_to_string(&real).unwrap().starts_with("x,y,z\n"));
    // A dangling link is refused: nik creates no file the user did not name.
    let dangling = dir.path().join("dangling.csv");
    std::os::unix::fs::symlink(dir.path().join("nowhere.csv"), &dangling).unwrap();
    nik()
        .args(["path", "sim", "star", "--out"])
        .arg(&dangling)
        .assert()
        .failure()
        .stderr(predicate::str::contains("does not exist"));
    assert!(!dir.path().join("nowhere.csv").exists());
}

#[test]
fn train_out_equal_to_data_is_refused_and_the_data_kept() {
    let dir = tempfile::tempdir().unwrap();
    let data = small_data(dir.path(), "X.csv");
    let before = fs::read(&data).unwrap();
    nik()
        .args(["train", "sim", "--epochs", "1", "--data"])
        .arg(&data)
        .arg("--out")
        .arg(&data)
        .assert()
        .failure()
        .stderr(predicate::str::contains("it is the input"));
    // The data as a companion of the model (`m-history.csv`) is refused too.
    let companion = small_data(dir.path(), "m-history.csv");
    nik()
        .args(["train", "sim", "--epochs", "1", "--data"])
        .arg(&companion)
        .arg("--out")
        .arg(dir.path().join("m.nikm"))
        .assert()
        .failure()
        .stderr(predicate::str::contains("it is the input"));
    assert_eq!(fs::read(&data).unwrap(), before);
    assert_eq!(names(dir.path()), ["X.csv", "m-history.csv"]);
}

#[test]
fn train_leaves_no_model_when_a_later_output_fails() {
    let dir = tempfile::tempdir().unwrap();
    let data = small_data(dir.path(), "d.parquet");
    // The training picture cannot be written: a directory has its name.
    fs::create_dir(dir.path().join("m-training.png")).unwrap();
    nik()
        .args(["train", "sim", "--epochs", "1", "--data"])
        .arg(&data)
        .arg("--out")
        .arg(dir.path().join("m.nikm"))
        .assert()
        .failure()
        .stderr(predicate::str::contains("m-training.png"));
    assert_eq!(names(dir.path()), ["d.parquet", "m-training.png"]);
}

#[test]
fn eval_out_leaves_nothing_when_a_later_picture_fails() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("eval");
    fs::create_dir(&out).unwrap();
    // The last picture of the circle cannot be written.
    fs::create_dir(out.join("error-circle.svg")).unwrap();
    nik()
        .args([
            "eval", "sim", "--path", "circle", "--solver", "analytic", "--out",
        ])
        .arg(&out)
        .assert()
        .failure()
        .stderr(predicate::str::contains("error-circle.svg"));
    assert_eq!(names(&out), ["error-circle.svg"]);
    // A folder eval created is gone again after a failure.
    let fresh = dir.path().join("fresh/deeper");
    nik()
        .args([
            "eval", "sim", "--path", "circle", "--solver", "net", "--out",
        ])
        .arg(&fresh)
        .assert()
        .failure();
    assert_eq!(names(dir.path()), ["eval"]);
}

#[test]
fn eval_out_writes_every_picture_and_metrics() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("eval");
    nik()
        .args([
            "eval",
            "sim",
            "--path",
            "star",
            "--solver",
            "analytic,dls",
            "--out",
        ])
        .arg(&out)
        .assert()
        .success();
    assert_eq!(
        names(&out),
        [
            "error-star.png",
            "error-star.svg",
            "metrics.json",
            "track-star-analytic.png",
            "track-star-analytic.svg",
            "track-star-dls.png",
            "track-star-dls.svg",
        ]
    );
}

#[test]
fn demo_leaves_no_partial_results_when_a_step_fails() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("demo");
    fs::create_dir(&out).unwrap();
    // The very last output, the report, cannot be written.
    fs::create_dir(out.join("report.md")).unwrap();
    nik()
        .args(["demo", "--grid", "5", "--epochs", "1", "--out"])
        .arg(&out)
        .assert()
        .failure()
        .stderr(predicate::str::contains("report.md"));
    assert_eq!(names(&out), ["report.md"]);
}

// ---------------------------------------------------------------------
// Absurd input accepted with exit 0

#[test]
fn ik_model_target_1e308_is_refused() {
    nik()
        .args(["ik", "sim", "--json", "--target", "1e308,0,0", "--model"])
        .arg(sim_model())
        .assert()
        .failure()
        .stdout(predicate::str::is_empty())
        .stderr(predicate::str::contains("unreachable"));
}

#[test]
fn ik_model_target_17_m_away_is_an_error_not_a_warning() {
    nik()
        .args(["ik", "sim", "--json", "--target", "17,0,0", "--model"])
        .arg(sim_model())
        .assert()
        .failure()
        .stdout(predicate::str::is_empty())
        .stderr(
            predicate::str::contains("17.0000 m from the base")
                .and(predicate::str::contains("reach 0.4500 m")),
        );
}

#[test]
fn ik_tolerance_inf_is_refused() {
    for tol in ["inf", "0", "-1", "NaN"] {
        nik()
            .args(["ik", "sim", "--solver", "dls", "--target", "0.1,0.2,0.05"])
            .arg(format!("--tolerance={tol}"))
            .assert()
            .failure()
            .stdout(predicate::str::is_empty())
            .stderr(predicate::str::contains("tolerance"));
    }
}

#[test]
fn ik_current_far_outside_the_limits_is_refused() {
    for solver in ["analytic", "dls"] {
        for current in ["100,100,100", "0,1,3"] {
            nik()
                .args(["ik", "sim", "--target", "0.1,0.2,0.05", "--solver", solver])
                .args(["--current", current])
                .assert()
                .failure()
                .stdout(predicate::str::is_empty())
                .stderr(predicate::str::contains("--current"));
        }
    }
}

#[test]
fn a_model_for_another_arm_is_refused_unless_allowed() {
    let desk = repo_file("robots/desk-arm.toml");
    // A point desk-arm reaches, from its home.
    let target = json_of(nik().args(["fk", &desk, "--json", "--", "0.2", "0.9", "-1.1"]));
    let t: Vec<String> = target["position"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.to_string())
        .collect();
    let t = t.join(",");
    nik()
        .args(["ik", &desk, "--target", &t, "--model"])
        .arg(sim_model())
        .assert()
        .failure()
        .stderr(
            predicate::str::contains("--allow-other-robot")
                .and(predicate::str::contains("geometry")),
        );
    nik()
        .args(["eval", &desk, "--path", "circle", "--model"])
        .arg(sim_model())
        .assert()
        .failure()
        .stderr(predicate::str::contains("--allow-other-robot"));
    // Allowed: the residual is measured on desk-arm, the requested robot.
    let answer = json_of(
        nik()
            .args([
                "ik",
                &desk,
                "--target",
                &t,
                "--refine",
                "--json",
                "--allow-other-robot",
                // Another arm's network misses: accept any answer to
                // compare its residual (a miss is an error, issue 22).
                "--tolerance",
                "1",
            ])
            .arg("--model")
            .arg(sim_model()),
    );
    let q: Vec<String> = answer["joints"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.to_string())
        .collect();
    let mut fk = nik();
    fk.args(["fk", &desk, "--json", "--"]).args(&q);
    let p = json_of(&mut fk)["position"].clone();
    let p: Vec<f64> = p
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    let want: Vec<f64> = target["position"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    let on_desk = (0..3).map(|i| (p[i] - want[i]).powi(2)).sum::<f64>().sqrt();
    let reported = answer["residual_m"].as_f64().unwrap();
    assert!(
        (reported - on_desk).abs() < 1e-9,
        "residual {reported} reported, {on_desk} on desk-arm"
    );
}

#[test]
fn eval_path_file_with_1e308_points_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("far.csv");
    fs::write(&file, "x,y,z\n0,0.3,0\n1e308,0,0\n").unwrap();
    nik()
        .args(["eval", "sim", "--solver", "analytic", "--json", "--path"])
        .arg(&file)
        .assert()
        .failure()
        .stdout(predicate::str::is_empty())
        .stderr(predicate::str::contains("far.csv").and(predicate::str::contains("line 3")));
}

#[test]
fn eval_dls_counts_an_unreachable_point_as_a_failure() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("circle.csv");
    nik()
        .args(["path", "sim", "circle", "--out"])
        .arg(&file)
        .assert()
        .success();
    let text = fs::read_to_string(&file).unwrap();
    let mut lines: Vec<&str> = text.lines().collect();
    lines[200] = "8,0,0"; // 8 m from a 0.45 m arm
    fs::write(&file, lines.join("\n") + "\n").unwrap();
    for solver in ["dls", "analytic"] {
        let m = json_of(
            nik()
                .args(["eval", "sim", "--json", "--solver", solver, "--path"])
                .arg(&file),
        );
        assert_eq!(m["failures"].as_u64(), Some(1), "{solver}: {m}");
        assert!(m["max_mm"].as_f64().unwrap() > 7000.0, "{solver}: {m}");
    }
}

#[test]
fn predict_on_a_header_only_file_fails() {
    let dir = tempfile::tempdir().unwrap();
    let empty = dir.path().join("empty.csv");
    fs::write(&empty, "x,y,z,q1_in,q2_in,q3_in,q1,q2,q3\n").unwrap();
    let out = dir.path().join("p.csv");
    nik()
        .arg("predict")
        .arg(sim_model())
        .arg("--data")
        .arg(&empty)
        .arg("--out")
        .arg(&out)
        .assert()
        .failure()
        .stderr(
            predicate::str::contains("no rows").and(predicate::str::contains("0.0000 mm").not()),
        );
    assert!(!out.exists());
}

#[test]
fn predict_rows_with_1e308_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let far = dir.path().join("far.csv");
    fs::write(
        &far,
        "x,y,z,q1_in,q2_in,q3_in,q1,q2,q3\n1e308,0,0,0,1.5,1.5,0,1.5,1.5\n",
    )
    .unwrap();
    let out = dir.path().join("p.csv");
    nik()
        .arg("predict")
        .arg(sim_model())
        .arg("--data")
        .arg(&far)
        .arg("--out")
        .arg(&out)
        .assert()
        .failure()
        .stderr(predicate::str::contains("implausible").and(predicate::str::contains("`x`")));
    assert!(!out.exists());
}

fn sim_file_with(dir: &Path, edit: &str, with: &str) -> PathBuf {
    let text = String::from_utf8(
        nik()
            .args(["robot", "show", "sim", "--toml"])
            .assert()
            .success()
            .get_output()
            .stdout
            .clone(),
    )
    .unwrap();
    assert!(text.contains(edit), "{text}");
    let file = dir.join("odd.toml");
    fs::write(&file, text.replacen(edit, with, 1)).unwrap();
    file
}

#[test]
fn robot_file_with_1e308_link_length_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let file = sim_file_with(dir.path(), "a = 0.25", "a = 1e308");
    nik()
        .args(["fk"])
        .arg(&file)
        .args(["0", "1.5", "1.5"])
        .assert()
        .failure()
        .stdout(predicate::str::is_empty())
        .stderr(predicate::str::contains("joint[2].a").and(predicate::str::contains("odd.toml")));
}

#[test]
fn robot_file_with_1e308_limits_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let file = sim_file_with(dir.path(), "min = -1.5707963267948966", "min = -1e308");
    nik()
        .args(["robot", "show"])
        .arg(&file)
        .assert()
        .failure()
        .stdout(predicate::str::is_empty())
        .stderr(predicate::str::contains("joint[1].min").and(predicate::str::contains("4π")));
}

#[test]
fn dataset_eps_1e308_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("d.csv");
    nik()
        .args(["dataset", "sim", "--grid", "3", "--eps", "1e308", "--out"])
        .arg(&out)
        .assert()
        .failure()
        .stderr(predicate::str::contains("eps").and(predicate::str::contains("2π")));
    assert!(!out.exists());
}

// ---------------------------------------------------------------------
// Messages that mislead

fn five_joint_arm(dir: &Path) -> PathBuf {
    let mut text = String::from("name = \"five\"\nhome = [0.0, 0.0, 0.0, 0.0, 0.0]\n");
    for _ in 0..5 {
        text.push_str(
            "[[joint]]\na = 0.1\nalpha = 1.5707963267948966\nd = 0.0\noffset = 0.0\nmin = -1.0\nmax = 1.0\n",
        );
    }
    let file = dir.join("five.toml");
    fs::write(&file, text).unwrap();
    file
}

#[test]
fn plot_workspace_of_a_5_joint_arm_refuses_with_the_figure_and_offers_random() {
    let dir = tempfile::tempdir().unwrap();
    let arm = five_joint_arm(dir.path());
    let out = dir.path().join("pictures");
    nik()
        .args(["plot", "workspace"])
        .arg(&arm)
        .arg("--out")
        .arg(&out)
        .assert()
        .failure()
        .stderr(
            predicate::str::contains("24300000 points")
                .and(predicate::str::contains("GiB"))
                .and(predicate::str::contains("--random")),
        );
    assert!(!out.exists());
    // The offered sampling exists and works.
    nik()
        .args(["plot", "workspace"])
        .arg(&arm)
        .args(["--random", "5000", "--out"])
        .arg(&out)
        .assert()
        .success();
    assert_eq!(names(&out), ["workspace.png", "workspace.svg"]);
}

#[test]
fn predict_names_no_1_joint_dataset() {
    let dir = tempfile::tempdir().unwrap();
    let xyz = dir.path().join("xyz.csv");
    fs::write(&xyz, "x,y,z\n0.1,0.2,0.0\n").unwrap();
    nik()
        .arg("predict")
        .arg(sim_model())
        .arg("--data")
        .arg(&xyz)
        .arg("--out")
        .arg(dir.path().join("p.csv"))
        .assert()
        .failure()
        .stderr(
            predicate::str::contains("1-joint")
                .not()
                .and(predicate::str::contains("3 + 2n")),
        );
}

#[test]
fn dataset_out_directory_says_directory_not_extension() {
    let dir = tempfile::tempdir().unwrap();
    nik()
        .args(["dataset", "sim", "--grid", "3", "--out"])
        .arg(dir.path())
        .assert()
        .failure()
        .stderr(
            predicate::str::contains("is a directory")
                .and(predicate::str::contains("extension").not()),
        );
    assert!(names(dir.path()).is_empty());
}

/// Found by the long CLI fuzz run: SGD under the one-cycle peak diverged to
/// NaN and the command still wrote the (348 rad) model and exited 0. (nik's
/// protocol now clips SGD's gradient, so the divergence is provoked under
/// the seed's protocol, unclipped, with a learning rate far too large.)
#[test]
fn a_training_that_diverges_fails_and_writes_no_model() {
    let dir = tempfile::tempdir().unwrap();
    // Two rows per grid point: the data this divergence was found on.
    let data = dir.path().join("d.parquet");
    nik()
        .args(["dataset", "sim", "--grid", "5", "--samples", "2", "--out"])
        .arg(&data)
        .assert()
        .success();
    let model = dir.path().join("out.nikm");
    nik()
        .args([
            "train",
            "sim",
            "--epochs",
            "2",
            "--hidden=8",
            "--batch",
            "64",
        ])
        .args([
            "--optimizer",
            "sgd",
            "--protocol",
            "seed",
            "--lr",
            "1000",
            "--data",
        ])
        .arg(&data)
        .arg("--out")
        .arg(&model)
        .assert()
        .failure()
        .stderr(predicates::str::contains("diverged"));
    assert!(!model.exists());
    assert!(!dir.path().join("out-history.csv").exists());
}

/// Found by the long CLI fuzz run of 2026-12-15: the CPU engine sized its
/// buffers by `--batch`, so `--batch 1000000000` aborted on a 12 GB
/// allocation. A batch beyond the training rows is one batch of all of
/// them.
#[test]
fn a_batch_larger_than_the_data_is_one_batch_not_an_abort() {
    let dir = tempfile::tempdir().unwrap();
    let data = small_data(dir.path(), "d.parquet");
    let model = dir.path().join("out.nikm");
    nik()
        .args(["train", "sim", "--epochs", "2", "--hidden=8"])
        .args(["--batch", "1000000000", "--data"])
        .arg(&data)
        .arg("--out")
        .arg(&model)
        .assert()
        .success();
    let show = nik()
        .args(["model", "show", "--json"])
        .arg(&model)
        .output()
        .unwrap();
    let meta: Value = serde_json::from_slice(&show.stdout).unwrap();
    assert_eq!(meta["metrics"]["epochs_run"], 2, "{meta}");
    assert_eq!(meta["training"]["batch"], 1_000_000_000u64, "{meta}");
}

// ---------------------------------------------------------------------
// Issue 22: hardening, round two. Answers are judged by FK in-process
// (nik-kinematics), an oracle independent of the command's own report.

fn six_axis_file() -> String {
    repo_file("robots/six-axis.urdf")
}

fn six_axis_robot() -> Robot {
    Robot::from_urdf_file(Path::new(&six_axis_file()), None, None).unwrap()
}

/// `lo + (hi - lo) * t` for each joint of `robot`, `t` in [0, 1].
fn inside(robot: &Robot, t: &[f64]) -> Vec<f64> {
    robot
        .limits()
        .zip(t)
        .map(|((lo, hi), t)| lo + (hi - lo) * t)
        .collect()
}

/// A pose network for six-axis in `dir/name`: `standing` answers the
/// current joints (right exactly where they already are), else random
/// weights (far off nearly everywhere); with `table` cold-start rows
/// inside the limits (none for 0).
fn pose_model(dir: &Path, name: &str, standing: bool, table: usize) -> PathBuf {
    let robot = six_axis_robot();
    let mut m = nik_infer::testing::random_model_for(
        &robot,
        Target::Pose,
        &[16],
        Activation::Tanh,
        OutputMode::Residual,
        7,
    );
    if standing {
        let last = m.layers.last_mut().unwrap();
        last.weight.fill(0.0);
        last.bias.fill(0.0);
        m.meta.normalisation.output_mean.fill(0.0);
    }
    if table > 0 {
        m.meta.cold_start = Some(ColdStartMeta {
            rows: table,
            seed: 0,
            held_out_success: 0.5,
        });
        let mut joints = Vec::new();
        for k in 0..table {
            let t: Vec<f64> = (0..robot.dof())
                .map(|j| ((k * 7 + j * 3) % 11) as f64 / 10.0)
                .collect();
            joints.extend(inside(&robot, &t).iter().map(|&v| v as f32));
        }
        m.cold_start_joints = Some(joints);
    }
    let path = dir.join(name);
    m.save(&path).unwrap();
    path
}

/// FK's position and orientation errors of `q` from `(p, quaternion)`.
fn pose_miss(robot: &Robot, q: &[f64], p: &[f64], o: &[f64]) -> (f64, f64) {
    let target = Pose::from_quaternion([p[0], p[1], p[2]], [o[0], o[1], o[2], o[3]]).unwrap();
    let reached = robot.fk_pose(q).unwrap();
    (
        distance(reached.translation, target.translation),
        angle_between(&target.rotation, &reached.rotation),
    )
}

/// An answers CSV: (joints, residual_m, residual_rad, converged) per row.
type Row = (Vec<f64>, Option<f64>, Option<f64>, bool);

fn answers(file: &Path, dof: usize) -> Vec<Row> {
    let text = fs::read_to_string(file).unwrap();
    let num = |s: &str| (!s.is_empty()).then(|| s.parse::<f64>().unwrap());
    text.lines()
        .skip(1)
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            (
                f[..dof].iter().map(|s| s.parse().unwrap()).collect(),
                num(f[dof]),
                num(f[dof + 1]),
                f[dof + 2].parse().unwrap(),
            )
        })
        .collect()
}

fn csv_of(v: &[f64]) -> String {
    v.iter()
        .map(|x| format!("{x:?}"))
        .collect::<Vec<_>>()
        .join(",")
}

/// Found in issue 22: a batch with `--solver net` of a pose network said
/// `converged=true` on every row, 0.13-0.84 m and 1.2-3.0 rad off.
#[test]
fn a_pose_network_batch_calls_only_answers_within_the_tolerances_converged() {
    let dir = tempfile::tempdir().unwrap();
    let robot = six_axis_robot();
    let urdf = six_axis_file();
    let model = pose_model(dir.path(), "standing.nikm", true, 0);
    // Each target twice: from its own joints (the standing network is
    // right there) and from 0.3 rad away (it answers the start: a miss).
    let mut text = "x,y,z,qx,qy,qz,qw,q1_in,q2_in,q3_in,q4_in,q5_in,q6_in\n".to_string();
    let mut targets = Vec::new();
    for t in [
        [0.5, 0.4, 0.6, 0.5, 0.3, 0.5],
        [0.3, 0.7, 0.2, 0.6, 0.6, 0.4],
    ] {
        let q = inside(&robot, &t);
        let pose = robot.fk_pose(&q).unwrap();
        let (p, o) = (pose.translation.to_vec(), pose.quaternion().to_vec());
        for offset in [0.0, 0.3] {
            let mut start: Vec<f64> = q.iter().map(|v| v + offset).collect();
            robot.clamp(&mut start);
            text += &format!("{},{},{}\n", csv_of(&p), csv_of(&o), csv_of(&start));
            targets.push((p.clone(), o.clone(), offset == 0.0));
        }
    }
    let file = dir.path().join("poses.csv");
    fs::write(&file, text).unwrap();
    for (solver, tol_m, tol_rad) in [
        ("net", 1e-3, 1e-2),
        ("net+refine", 1e-10, 1e-10),
        ("cascade", 1e-10, 1e-10),
    ] {
        let out = dir.path().join(format!("{solver}.csv"));
        let summary = json_of(
            nik()
                .args(["ik", &urdf, "--model"])
                .arg(&model)
                .args(["--solver", solver, "--json", "--targets"])
                .arg(&file)
                .arg("--out")
                .arg(&out),
        );
        let rows = answers(&out, 6);
        assert_eq!(rows.len(), targets.len());
        let mut solved = 0;
        for ((q, m, rad, converged), (p, o, at_start)) in rows.iter().zip(&targets) {
            let (fk_m, fk_rad) = pose_miss(&robot, q, p, o);
            assert!((m.unwrap() - fk_m).abs() < 1e-12 && (rad.unwrap() - fk_rad).abs() < 1e-12);
            let within = fk_m <= tol_m && fk_rad <= tol_rad;
            assert_eq!(*converged, within, "{solver}: {fk_m} m, {fk_rad} rad");
            if solver == "net" {
                assert_eq!(*converged, *at_start, "{solver}: {fk_m} m, {fk_rad} rad");
            }
            solved += usize::from(*converged);
        }
        assert_eq!(summary["solved"], solved, "{solver}: {summary}");
    }
}

/// Found in issue 22: single `--solver net+refine` with a pose model
/// exited 0 on a miss where every other solver exited 1.
#[test]
fn every_solver_s_single_form_fails_on_a_miss_with_one_message_shape() {
    let dir = tempfile::tempdir().unwrap();
    let urdf = six_axis_file();
    let model = pose_model(dir.path(), "standing.nikm", true, 64);
    // Inside the summed reach, out of the arm's reach with this orientation.
    let unreachable = ["--target", "0,0,-0.9", "--orientation", "0,0,0,1"];
    for solver in ["dls", "global", "cold", "net", "net+refine", "cascade"] {
        let mut cmd = nik();
        cmd.args(["ik", &urdf, "--solver", solver, "--json"])
            .args(unreachable);
        if solver != "dls" && solver != "global" {
            cmd.arg("--model").arg(&model);
        }
        cmd.assert()
            .failure()
            .stdout(predicate::str::is_empty())
            .stderr(
                predicate::str::contains(" did not converge: best position error residual_m = ")
                    .and(predicate::str::contains(
                        "and orientation error residual_rad = ",
                    ))
                    .and(predicate::str::contains("(tolerances ")),
            );
    }
    // A position network alone, far from its start: a miss, in the same
    // words, unless the tolerance asked for covers it.
    let far = ["ik", "sim", "--target", "0.1,-0.2,0.25", "--solver", "net"];
    nik()
        .args(far)
        .arg("--model")
        .arg(sim_model())
        .assert()
        .failure()
        .stderr(
            predicate::str::contains("net did not converge: best position error residual_m = ")
                .and(predicate::str::contains("(tolerance 1.0e-3 m)")),
        );
    let v = json_of(
        nik()
            .args(far)
            .args(["--json", "--tolerance", "1", "--model"])
            .arg(sim_model()),
    );
    let q: Vec<f64> = v["joints"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    let sim = nik_kinematics::preset("sim").unwrap();
    let miss = distance(sim.fk(&q).unwrap(), [0.1, -0.2, 0.25]);
    assert!(miss > 1e-3 && (miss - v["residual_m"].as_f64().unwrap()).abs() < 1e-12);
}

/// Found in issue 22: `nik predict` panicked on any pose model (a 22-value
/// row assert in the network's batch pass).
#[test]
fn predict_with_a_pose_model_answers_pose_rows_and_refuses_position_rows() {
    let dir = tempfile::tempdir().unwrap();
    let robot = six_axis_robot();
    let urdf = six_axis_file();
    let model = pose_model(dir.path(), "random.nikm", false, 0);
    let poses = dir.path().join("poses.csv");
    nik()
        .args(["dataset", &urdf, "--random", "12", "--pose", "--out"])
        .arg(&poses)
        .assert()
        .success();
    let out = dir.path().join("pred.csv");
    nik()
        .arg("predict")
        .arg(&model)
        .arg("--data")
        .arg(&poses)
        .arg("--out")
        .arg(&out)
        .assert()
        .success()
        .stderr(predicate::str::contains("panicked").not());
    let text = fs::read_to_string(&out).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (q1, err_m, err_rad) = (col("q1_pred"), col("err_m"), col("err_rad"));
    assert_eq!((err_m, err_rad), (q1 + 6, q1 + 7), "{header:?}");
    let mut rows = 0;
    for line in lines {
        let v: Vec<f64> = line.split(',').map(|s| s.parse().unwrap()).collect();
        let q = &v[q1..q1 + 6];
        assert!(robot.within_limits(q, 1e-12), "{q:?}");
        let (m, rad) = pose_miss(&robot, q, &v[..3], &v[3..7]);
        assert!((v[err_m] - m).abs() < 1e-9, "{} vs {m}", v[err_m]);
        assert!((v[err_rad] - rad).abs() < 1e-9, "{} vs {rad}", v[err_rad]);
        rows += 1;
    }
    assert!(rows > 0);
    // Position rows for a pose network: refused in words, nothing written.
    let positions = dir.path().join("positions.csv");
    nik()
        .args(["dataset", &urdf, "--random", "12", "--out"])
        .arg(&positions)
        .assert()
        .success();
    let refused = dir.path().join("refused.csv");
    nik()
        .arg("predict")
        .arg(&model)
        .arg("--data")
        .arg(&positions)
        .arg("--out")
        .arg(&refused)
        .assert()
        .failure()
        .stderr(
            predicate::str::contains("a pose network")
                .and(predicate::str::contains("x, y, z, qx, qy, qz, qw"))
                .and(predicate::str::contains("position targets"))
                .and(predicate::str::contains("positions.csv"))
                .and(predicate::str::contains("panicked").not()),
        );
    assert!(!refused.exists());
}

/// Found in issue 22: a cold-start table of 1e30 joint values loaded.
#[test]
fn a_cold_start_table_outside_the_joint_limits_is_refused_naming_row_and_joint() {
    let dir = tempfile::tempdir().unwrap();
    let good = pose_model(dir.path(), "good.nikm", true, 8);
    // Row 3, joint 2 holds a marker value; swap its bytes for 1e30.
    let mut m = nik_infer::Model::load(&good).unwrap();
    let marker = 0.123_456_79f32;
    m.cold_start_joints.as_mut().unwrap()[3 * 6 + 1] = marker;
    let marked = dir.path().join("marked.nikm");
    m.save(&marked).unwrap();
    let mut bytes = fs::read(&marked).unwrap();
    let at: Vec<usize> = bytes
        .windows(4)
        .enumerate()
        .filter(|(_, w)| *w == marker.to_le_bytes())
        .map(|(i, _)| i)
        .collect();
    assert_eq!(at.len(), 1, "the marker is unique in the file");
    bytes[at[0]..at[0] + 4].copy_from_slice(&1e30f32.to_le_bytes());
    let bad = dir.path().join("bad.nikm");
    fs::write(&bad, &bytes).unwrap();
    let named = || {
        predicate::str::contains("bad.nikm")
            .and(predicate::str::contains("cold_start.joints"))
            .and(predicate::str::contains("row 3, joint 2"))
            .and(predicate::str::contains("outside the joint's limits"))
    };
    nik()
        .args(["model", "show"])
        .arg(&bad)
        .assert()
        .failure()
        .stderr(named());
    nik()
        .args(["ik", &six_axis_file(), "--solver", "cold", "--model"])
        .arg(&bad)
        .args(["--target", "0.3,0.2,0.4", "--orientation", "0,0,0,1"])
        .assert()
        .failure()
        .stderr(named());
}

/// The option blocks of a `--help` text, by flag (`--model` -> its lines).
fn help_blocks(help: &str) -> std::collections::HashMap<String, String> {
    let mut blocks = std::collections::HashMap::new();
    let mut current: Option<(String, String)> = None;
    for line in help.lines() {
        let t = line.trim_start();
        if let Some(flag) = t
            .strip_prefix("--")
            .map(|r| r.split([' ', '=', '[', '<']).next())
        {
            if let Some((k, v)) = current.take() {
                blocks.insert(k, v);
            }
            current = Some((format!("--{}", flag.unwrap_or_default()), String::new()));
        }
        if let Some((_, v)) = &mut current {
            v.push_str(line);
            v.push('\n');
        }
    }
    if let Some((k, v)) = current {
        blocks.insert(k, v);
    }
    blocks
}

/// Found in issue 22: `nik ik --help` left cold out of the solvers that
/// need --model.
#[test]
fn ik_help_names_every_solver_that_needs_a_model() {
    let needs: Vec<&str> = SolverKind::ALL
        .iter()
        .filter(|k| k.needs_model())
        .map(|k| k.name())
        .collect();
    assert!(needs.contains(&"cold"), "{needs:?}");
    let words = |text: &str| -> Vec<String> {
        text.split(|c: char| !(c.is_ascii_alphanumeric() || c == '+'))
            .map(String::from)
            .collect()
    };
    for (command, flags) in [("ik", &["--solver", "--model"][..]), ("eval", &["--model"])] {
        let help = common::stdout_of(nik().args([command, "--help"]));
        let blocks = help_blocks(&help);
        for flag in flags {
            let block = &blocks[*flag];
            let w = words(block);
            for name in &needs {
                assert!(
                    w.iter().any(|x| x == name),
                    "nik {command} --help: {flag} does not name `{name}`:\n{block}"
                );
            }
        }
    }
}

/// Found in issue 22: the README said a pose network refuses a position
/// target, but cold and cascade accepted one. One rule for every solver
/// of a pose network: full poses only, single and batch form alike.
#[test]
fn every_solver_of_a_pose_network_refuses_a_position_target() {
    let dir = tempfile::tempdir().unwrap();
    let urdf = six_axis_file();
    let model = pose_model(dir.path(), "standing.nikm", true, 16);
    let positions = dir.path().join("positions.csv");
    fs::write(&positions, "x,y,z\n0.3,0.2,0.4\n").unwrap();
    for kind in SolverKind::ALL.iter().filter(|k| k.needs_model()) {
        let why = format!(
            "{} needs the target's orientation with model {}",
            kind.name(),
            model.display()
        );
        nik()
            .args(["ik", &urdf, "--solver", kind.name(), "--model"])
            .arg(&model)
            .args(["--target", "0.3,0.2,0.4"])
            .assert()
            .failure()
            .stderr(predicate::str::contains(why.as_str()));
        let out = dir.path().join("answers.csv");
        nik()
            .args(["ik", &urdf, "--solver", kind.name(), "--model"])
            .arg(&model)
            .arg("--targets")
            .arg(&positions)
            .arg("--out")
            .arg(&out)
            .assert()
            .failure()
            .stderr(predicate::str::contains(why.as_str()));
        assert!(!out.exists());
    }
}
