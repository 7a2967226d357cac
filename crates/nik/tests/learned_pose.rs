//! Learned pose IK on a URDF arm (issue 14), as a user runs it: a pose
//! dataset, a briefly trained pose network with a cold-start table, `nik
//! ik` with the learned solvers (every answer checked by a second `nik
//! fk`), the cold start measured against random restarts given the same
//! budget, and models refused for another chain.

use std::path::{Path, PathBuf};

use nik_infer::{ColdStart, Model, Target};
use nik_kinematics::{Global, GlobalConfig, Pose, Robot, Solver};

mod common;
use common::{csv, fk_pose, json_of, nik, repo_file, stdout_of, vec_of};

fn six_axis() -> String {
    repo_file("robots/six-axis.urdf")
}

/// The six-axis arm's pose dataset and a pose model with a 4096-row
/// cold-start table, trained once per test binary (2 epochs: seconds).
fn trained() -> &'static (tempfile::TempDir, PathBuf, PathBuf) {
    static T: std::sync::OnceLock<(tempfile::TempDir, PathBuf, PathBuf)> =
        std::sync::OnceLock::new();
    T.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap();
        let data = dir.path().join("d.csv");
        let model = dir.path().join("m.nikm");
        nik()
            .args(["dataset", &six_axis(), "--random", "2000", "--samples", "2"])
            .args(["--pose", "--seed", "4", "--out"])
            .arg(&data)
            .assert()
            .success();
        nik()
            .args([
                "train",
                &six_axis(),
                "--epochs",
                "2",
                "--hidden",
                "32,32",
                "-q",
            ])
            .args(["--cold-start", "--cold-start-rows", "4096", "--data"])
            .arg(&data)
            .arg("--out")
            .arg(&model)
            .assert()
            .success();
        (dir, data, model)
    })
}

fn robot() -> Robot {
    Robot::from_urdf_file(Path::new(&six_axis()), None, None).unwrap()
}

/// `count` held-out poses: FK of joints drawn uniformly in the limits
/// from a seed of this test's own (neither the dataset's nor the table's).
fn held_out(robot: &Robot, count: usize) -> Vec<(Vec<f64>, Pose)> {
    let mut rng = nik_infer::SplitMix64::new(0x5eed_7e57);
    (0..count)
        .map(|_| {
            let q: Vec<f64> = robot
                .limits()
                .map(|(lo, hi)| lo + (hi - lo) * rng.unit())
                .collect();
            let pose = robot.fk_pose(&q).unwrap();
            (q, pose)
        })
        .collect()
}

#[test]
fn the_pose_dataset_and_model_say_what_they_are() {
    let (_dir, data, model) = trained();
    let text = std::fs::read_to_string(data).unwrap();
    assert!(
        text.starts_with(
            "x,y,z,qx,qy,qz,qw,q1_in,q2_in,q3_in,q4_in,q5_in,q6_in,q1,q2,q3,q4,q5,q6\n"
        )
    );
    // A row's pose is FK of its target joints (checked by `nik fk`).
    let row: Vec<f64> = text
        .lines()
        .nth(5)
        .unwrap()
        .split(',')
        .map(|v| v.parse().unwrap())
        .collect();
    let (p, o) = fk_pose(&six_axis(), &row[13..19]);
    for (a, b) in row[..3].iter().zip(&p).chain(row[3..7].iter().zip(&o)) {
        assert!((a - b).abs() < 1e-12, "{row:?} vs {p:?} {o:?}");
    }
    let m = Model::load(model).unwrap();
    assert_eq!(m.target(), Target::Pose);
    // nik's pose networks scale their step by the tool's error: 16 pose
    // inputs (docs/MODEL_FORMAT.md), then the joints.
    assert_eq!(m.meta.output_mode, nik_infer::OutputMode::Scaled);
    assert_eq!(m.meta.layer_sizes, [22, 32, 32, 6]);
    // The file records the URDF's SHA-256 (checked against coreutils).
    let sum = std::process::Command::new("sha256sum")
        .arg(six_axis())
        .output()
        .unwrap();
    let sum = String::from_utf8(sum.stdout).unwrap();
    let sum = sum.split_whitespace().next().unwrap();
    assert_eq!(m.meta.urdf_sha256.as_deref(), Some(sum));
    let cold = m.meta.cold_start.as_ref().unwrap();
    assert_eq!(cold.rows, 4096);
    // Its candidates alone solve 91.3 % of the 2000 held-out poses
    // (measured: 1826; every draw seeded, f64 kinematics). The bound
    // leaves 0.013, two binomial standard deviations of 2000 poses, for
    // a change of rounding.
    assert!(cold.held_out_success >= 0.90, "{cold:?}");
    let metrics = m.meta.metrics.as_ref().unwrap();
    assert!(metrics.val_orientation_error_deg_mean.is_some());
    let shown = stdout_of(nik().args(["model", "show", model.to_str().unwrap()]));
    assert!(shown.contains("robot six-axis (6 joints)"), "{shown}");
    assert!(
        shown.contains(&format!(
            "chain world -> tool0 of a URDF file of SHA-256 {sum}"
        )),
        "{shown}"
    );
}

#[test]
fn learned_solvers_answer_poses_checked_by_a_second_fk() {
    let (_dir, _data, model) = trained();
    let urdf = six_axis();
    let robot = robot();
    for (k, (q, _)) in held_out(&robot, 6).iter().enumerate() {
        let (p, o) = fk_pose(&urdf, q);
        for solver in ["cold", "cascade"] {
            let v = json_of(nik().args([
                "ik",
                &urdf,
                "--model",
                model.to_str().unwrap(),
                "--solver",
                solver,
                "--target",
                &csv(&p),
                "--orientation",
                &csv(&o),
                "--json",
            ]));
            let joints = vec_of(&v["joints"]);
            let (p2, o2) = fk_pose(&urdf, &joints);
            let miss = p
                .iter()
                .zip(&p2)
                .map(|(a, b)| (a - b).powi(2))
                .sum::<f64>()
                .sqrt();
            let dot: f64 = o.iter().zip(&o2).map(|(a, b)| a * b).sum();
            let angle = 2.0 * dot.abs().min(1.0).acos();
            assert!(
                miss <= 1e-5 && angle <= 1e-4,
                "pose {k} {solver}: {miss} m {angle} rad"
            );
            assert!(robot.within_limits(&joints, 1e-12), "{joints:?}");
        }
        // net+refine from joints near the answer: the refinement reaches it.
        let mut near: Vec<f64> = q.iter().map(|v| v + 0.01).collect();
        robot.clamp(&mut near);
        let v = json_of(nik().args([
            "ik",
            &urdf,
            "--model",
            model.to_str().unwrap(),
            "--solver",
            "net+refine",
            "--refine",
            "20",
            "--current",
            &csv(&near),
            "--target",
            &csv(&p),
            "--orientation",
            &csv(&o),
            "--json",
        ]));
        assert!(v["residual_m"].as_f64().unwrap() < 1e-9, "{v}");
        assert!(v["residual_rad"].as_f64().unwrap() < 1e-9, "{v}");
    }
}

#[test]
fn the_cold_start_beats_random_restarts_given_the_same_budget() {
    // Budget: five runs of at most 12 damped least-squares iterations.
    // The cold start spends four on the table's candidates and one on the
    // current joints (its fallback with no restarts); random restarts
    // spend one on the current joints and four on seeded stratified random
    // starts (nik's Global). Same runs, same iteration cap, same tolerances
    // (1e-5 m, 1e-4 rad).
    let (_dir, _data, path) = trained();
    let robot = robot();
    let model = Model::load(path).unwrap();
    let no_restarts = GlobalConfig {
        restarts: 0,
        ..GlobalConfig::default()
    };
    let mut cold = ColdStart::from_model(&model, &robot, no_restarts).unwrap();
    let mut random = Global::new(
        robot.clone(),
        GlobalConfig {
            restarts: 4,
            ..GlobalConfig::default()
        },
    )
    .unwrap();
    let poses = held_out(&robot, 400);
    let (mut cold_ok, mut random_ok) = (0usize, 0usize);
    let (mut cold_iterations, mut random_iterations) = (0usize, 0usize);
    for (_, pose) in &poses {
        let (_, a) = cold.solve_pose(pose, robot.home()).unwrap();
        let (_, b) = random.solve_pose(pose, robot.home()).unwrap();
        cold_ok += a.converged as usize;
        random_ok += b.converged as usize;
        cold_iterations += a.iterations;
        random_iterations += b.iterations;
    }
    let share = |k: usize| k as f64 / poses.len() as f64;
    eprintln!(
        "cold start {:.3} ({cold_iterations} iterations), random restarts {:.3} \
         ({random_iterations} iterations)",
        share(cold_ok),
        share(random_ok)
    );
    // The bound: 93 % of held-out poses. The table reaches it (96.3 % when
    // written) with fewer iterations; random restarts with the same budget
    // do not (86.0 %). Every draw is seeded: the numbers do not move.
    const BOUND: f64 = 0.93;
    assert!(share(cold_ok) >= BOUND, "cold start {}", share(cold_ok));
    assert!(
        share(random_ok) < BOUND,
        "random restarts {}",
        share(random_ok)
    );
    assert!(cold_iterations < random_iterations);
}

#[test]
fn a_model_is_refused_for_another_chain_and_for_the_other_kind_of_target() {
    let (_dir, _data, model) = trained();
    let m = model.to_str().unwrap();
    let urdf = six_axis();
    let robot = robot();
    let (q, _) = &held_out(&robot, 1)[0];
    let (p, o) = fk_pose(&urdf, q);
    // The same URDF ending one link earlier: another chain (5 joints).
    nik()
        .args([
            "ik", &urdf, "--tip", "link5", "--model", m, "--solver", "cold",
        ])
        .args(["--target", &csv(&p), "--orientation", &csv(&o)])
        .assert()
        .failure()
        .stderr(predicates::str::contains(
            "trained for robot `six-axis` with 6 joints",
        ));
    // Another file with the same chain (a comment added): used, and said.
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(&urdf).unwrap();
    let commented = dir.path().join("commented.urdf");
    std::fs::write(
        &commented,
        text.replace("</robot>", "<!-- edited -->\n</robot>"),
    )
    .unwrap();
    let commented = commented.to_str().unwrap();
    nik()
        .args(["ik", commented, "--model", m, "--solver", "cold"])
        .env("NIK_LOG", "info")
        .args(["--target", &csv(&p), "--orientation", &csv(&o)])
        .assert()
        .success()
        .stderr(predicates::str::contains(
            "but its chain from `world` to `tool0` is the same: using the model",
        ));
    // The same file with one joint moved 1 mm: another chain, refused.
    let moved = dir.path().join("moved.urdf");
    assert!(text.contains(r#"<origin xyz="0 0 0.400" rpy="0 0 0"/>"#));
    std::fs::write(
        &moved,
        text.replace(
            r#"<origin xyz="0 0 0.400" rpy="0 0 0"/>"#,
            r#"<origin xyz="0 0 0.401" rpy="0 0 0"/>"#,
        ),
    )
    .unwrap();
    nik()
        .args([
            "ik",
            moved.to_str().unwrap(),
            "--model",
            m,
            "--solver",
            "cold",
        ])
        .args(["--target", &csv(&p), "--orientation", &csv(&o)])
        .assert()
        .failure()
        .stderr(predicates::str::contains("--allow-other-robot"));
    // Another arm of six joints: refused by its geometry.
    let panda_like = repo_file("crates/nik-kinematics/tests/fixtures/ur5.urdf");
    nik()
        .args(["ik", &panda_like, "--model", m, "--solver", "cascade"])
        .args(["--target", "0.3,0.2,0.4", "--orientation", "0,0,0,1"])
        .assert()
        .failure()
        .stderr(predicates::str::contains("--allow-other-robot"));
    // A pose model for a position target, and `cold` without a table.
    nik()
        .args([
            "ik",
            &urdf,
            "--model",
            m,
            "--solver",
            "net",
            "--target",
            &csv(&p),
        ])
        .assert()
        .failure()
        .stderr(predicates::str::contains(
            "needs the target's orientation with model",
        ));
    // Scaled outputs for a position dataset: refused before training,
    // nothing written.
    let dir = tempfile::tempdir().unwrap();
    let position_data = dir.path().join("p.csv");
    nik()
        .args(["dataset", "sim", "--grid", "4", "--out"])
        .arg(&position_data)
        .assert()
        .success();
    let scaled = dir.path().join("scaled.nikm");
    nik()
        .args([
            "train",
            "sim",
            "--output-mode",
            "scaled",
            "--epochs",
            "1",
            "--data",
        ])
        .arg(&position_data)
        .arg("--out")
        .arg(&scaled)
        .assert()
        .failure()
        .stderr(predicates::str::contains(
            "`output_mode` = scaled needs a pose dataset",
        ))
        .stderr(predicates::str::contains("nik dataset ROBOT --pose"));
    assert!(!scaled.exists());
    let (_, _, position_model) = common::trained();
    nik()
        .args([
            "ik",
            "sim",
            "--model",
            position_model.to_str().unwrap(),
            "--solver",
            "cold",
        ])
        .args(["--target", "0.1,0.1,0.1"])
        .assert()
        .failure()
        .stderr(predicates::str::contains("--cold-start"));
}

#[test]
fn a_batch_of_poses_is_solved_by_the_cold_start_and_checked_by_fk() {
    let (dir, _data, model) = trained();
    let urdf = six_axis();
    let robot = robot();
    let poses = held_out(&robot, 30);
    let mut text = String::from("x,y,z,qx,qy,qz,qw\n");
    for (_, pose) in &poses {
        let q = pose.quaternion();
        let p = pose.translation;
        text.push_str(&format!(
            "{},{},{},{},{},{},{}\n",
            p[0], p[1], p[2], q[0], q[1], q[2], q[3]
        ));
    }
    let targets = dir.path().join("poses.csv");
    std::fs::write(&targets, text).unwrap();
    let answers = dir.path().join("answers.csv");
    let v = json_of(
        nik()
            .args([
                "ik",
                &urdf,
                "--model",
                model.to_str().unwrap(),
                "--solver",
                "cold",
            ])
            .arg("--targets")
            .arg(&targets)
            .arg("--out")
            .arg(&answers)
            .arg("--json"),
    );
    assert_eq!(v["n"], 30);
    let written = std::fs::read_to_string(&answers).unwrap();
    let mut solved = 0;
    for ((_, pose), line) in poses.iter().zip(written.lines().skip(1)) {
        let cells: Vec<&str> = line.split(',').collect();
        if cells[8] != "true" {
            continue;
        }
        let q: Vec<f64> = cells[..6].iter().map(|c| c.parse().unwrap()).collect();
        let reached = robot.fk_pose(&q).unwrap();
        let miss = nik_kinematics::distance(reached.translation, pose.translation);
        let turn = nik_kinematics::transform::angle_between(&reached.rotation, &pose.rotation);
        assert!(miss <= 1e-5 && turn <= 1e-4, "{line}: {miss} m, {turn} rad");
        solved += 1;
    }
    assert_eq!(v["solved"], solved);
    assert!(solved >= 29, "{v}");
}

#[test]
fn eval_of_a_pose_network_tracks_poses_and_reports_degrees() {
    let (_dir, _data, model) = trained();
    let lines = common::json_lines_of(nik().args([
        "eval",
        &six_axis(),
        "--model",
        model.to_str().unwrap(),
        "--solver",
        "net,cascade",
        "--path",
        "circle",
        "--json",
    ]));
    assert_eq!(lines.len(), 2);
    for m in &lines {
        assert!(m["mean_deg"].as_f64().is_some(), "{m}");
        assert!(m["max_deg"].as_f64().unwrap() >= m["mean_deg"].as_f64().unwrap());
    }
    // The cascade reaches every pose of the path (the network alone of a
    // 2-epoch model does not: its errors are what the table shows).
    let cascade = &lines[1];
    assert_eq!(cascade["solver"], "cascade");
    assert_eq!(cascade["failures"], 0, "{cascade}");
    assert!(cascade["max_mm"].as_f64().unwrap() < 0.01, "{cascade}");
    assert!(cascade["max_deg"].as_f64().unwrap() < 0.01, "{cascade}");
    let net = &lines[0];
    assert!(net["mean_mm"].as_f64().unwrap() > cascade["mean_mm"].as_f64().unwrap());
    // --net-passes bounds the network's passes: up to eight, each kept
    // only when it helps, track the circle closer than one (measured:
    // 349.12 mm mean against 349.69 mm for this 2-epoch network; equal
    // would mean the flag or the passes did nothing); none is refused.
    let passes = |n: &str| {
        common::json_lines_of(nik().args([
            "eval",
            &six_axis(),
            "--model",
            model.to_str().unwrap(),
            "--solver",
            "net",
            "--path",
            "circle",
            "--net-passes",
            n,
            "--json",
        ]))[0]["mean_mm"]
            .as_f64()
            .unwrap()
    };
    assert_eq!(passes("8"), net["mean_mm"].as_f64().unwrap());
    let (one, eight) = (passes("1"), passes("8"));
    assert!(eight < one, "8 passes {eight} mm, 1 pass {one} mm");
    nik()
        .args(["eval", &six_axis(), "--model", model.to_str().unwrap()])
        .args(["--net-passes", "0"])
        .assert()
        .failure()
        .stderr(predicates::str::contains("--net-passes"));
    // It says which joints' tool pose the derived paths are around.
    let out = nik()
        .args(["eval", &six_axis(), "--model", model.to_str().unwrap()])
        .args(["--solver", "net", "--path", "circle"])
        .env("NIK_LOG", "info")
        .output()
        .unwrap();
    assert!(out.status.success());
    let err = String::from_utf8(out.stderr).unwrap();
    let line = err
        .lines()
        .find(|l| l.contains("pose paths around the tool pose of"))
        .unwrap_or_else(|| panic!("{err}"));
    let joints = line.split('[').nth(1).unwrap().split(']').next().unwrap();
    let centre: Vec<f64> = joints.split(", ").map(|v| v.parse().unwrap()).collect();
    let robot = robot();
    assert_eq!(centre.len(), robot.dof(), "{line}");
    for ((lo, hi), q) in robot.limits().zip(&centre) {
        assert!((lo..=hi).contains(q), "{line}");
    }
}
