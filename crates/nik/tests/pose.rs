//! Full-pose targets on the command line (issue 13): `nik fk --json` prints
//! the tool orientation, `nik ik --orientation` solves for it, every answer
//! is checked by a second `nik fk`, and bad pose input is refused with the
//! flag and the value in the message and a non-zero exit.

use predicates::prelude::*;

mod common;
use common::{csv, fk_pose as fk, json_of, nik, repo_file, vec_of};

/// The rotation angle between two unit quaternions (either sign).
fn angle_between(a: &[f64], b: &[f64]) -> f64 {
    let dot: f64 = a.iter().zip(b).map(|(x, y)| x * y).sum();
    2.0 * dot.abs().min(1.0).acos()
}

#[test]
fn fk_orientation_is_the_closed_form_rotation_of_sim() {
    // sim (SPEC 1.1): base yaw q1 about x, then two pitches; at q = 0 the
    // tool frame's rotation is the product of the DH alphas, a unit
    // quaternion; turning q1 by t turns the frame by t about the base axis.
    let (_, o0) = fk("sim", &[0.0, 1.0, 1.0]);
    let (_, o1) = fk("sim", &[0.7, 1.0, 1.0]);
    let norm: f64 = o0.iter().map(|x| x * x).sum::<f64>().sqrt();
    assert!((norm - 1.0).abs() < 1e-12, "{o0:?}");
    assert!(
        (angle_between(&o0, &o1) - 0.7).abs() < 1e-9,
        "{o0:?} {o1:?}"
    );
}

#[test]
fn ik_with_orientation_reaches_the_pose_checked_by_fk() {
    for (robot, q) in [
        ("sim", vec![0.4, 0.9, 1.3]),
        ("real", vec![-0.3, 0.6, 0.8]),
        (
            repo_file("robots/desk-arm.toml").as_str(),
            vec![0.5, 1.1, -0.9],
        ),
    ]
    .iter()
    .map(|(r, q)| (r.to_string(), q.clone()))
    .collect::<Vec<_>>()
    {
        let (p, o) = fk(&robot, &q);
        let start: Vec<f64> = q.iter().map(|v| v + 0.1).collect();
        for solver in ["dls", "global"] {
            let v = json_of(nik().args([
                "ik",
                &robot,
                "--target",
                &csv(&p),
                "--orientation",
                &csv(&o),
                "--solver",
                solver,
                "--json",
                "--current",
                &csv(&start),
            ]));
            let joints = vec_of(&v["joints"]);
            let (p2, o2) = fk(&robot, &joints);
            let dp = p.iter().zip(&p2).map(|(a, b)| (a - b).powi(2)).sum::<f64>();
            assert!(dp.sqrt() < 1e-9, "{robot} {solver}: {p:?} vs {p2:?}");
            assert!(
                angle_between(&o, &o2) < 1e-8,
                "{robot} {solver}: {o:?} vs {o2:?}"
            );
            assert!(v["residual_m"].as_f64().unwrap() < 1e-9, "{v}");
            assert!(v["residual_rad"].as_f64().unwrap() < 1e-8, "{v}");
        }
    }
}

#[test]
fn ik_orientation_defaults_to_the_pose_solver_and_normalises_the_quaternion() {
    let q = [0.4, 0.9, 1.3];
    let (p, o) = fk("sim", &q);
    // The same rotation, scaled by 3 and negated: one orientation.
    let scaled: Vec<f64> = o.iter().map(|v| -3.0 * v).collect();
    let v = json_of(nik().args([
        "ik",
        "sim",
        "--target",
        &csv(&p),
        "--orientation",
        &csv(&scaled),
        "--json",
        "--current",
        "0.5,1.0,1.2",
    ]));
    let (_, o2) = fk("sim", &vec_of(&v["joints"]));
    assert!(angle_between(&o, &o2) < 1e-8, "{o:?} vs {o2:?}");
    // Position targets keep their answer shape: no residual_rad.
    let v = json_of(nik().args(["ik", "sim", "--target", &csv(&p), "--json"]));
    assert!(v.get("residual_rad").is_none(), "{v}");
    // global solves position targets too.
    let v = json_of(nik().args([
        "ik",
        "sim",
        "--target",
        &csv(&p),
        "--solver",
        "global",
        "--json",
    ]));
    let (p2, _) = fk("sim", &vec_of(&v["joints"]));
    let dp = p.iter().zip(&p2).map(|(a, b)| (a - b).powi(2)).sum::<f64>();
    assert!(dp.sqrt() < 1e-6, "{p:?} vs {p2:?}");
}

#[test]
fn bad_quaternions_are_refused_naming_the_flag_and_value() {
    for (value, says) in [
        ("0,0,0,0", "0,0,0,0"),
        ("nan,0,0,1", "nan,0,0,1"),
        ("0,0,1", "four comma-separated numbers"),
        ("0,0,x,1", "`x` is not a number"),
        ("inf,0,0,1", "inf,0,0,1"),
    ] {
        nik()
            .args([
                "ik",
                "sim",
                "--target",
                "0.3,0.1,0.1",
                "--orientation",
                value,
            ])
            .assert()
            .failure()
            .stderr(predicate::str::contains("--orientation").and(predicate::str::contains(says)));
    }
}

#[test]
fn orientation_with_a_position_solver_is_refused() {
    let pose = [
        "ik",
        "sim",
        "--target",
        "0.3,0.1,0.1",
        "--orientation",
        "0,0,0,1",
        "--solver",
    ];
    nik()
        .args(pose)
        .arg("analytic")
        .assert()
        .failure()
        .stderr(predicate::str::contains(
            "--orientation needs a pose solver",
        ));
    // The learned solvers need a model, and a position network is refused
    // for a pose (a pose network is in learned_pose.rs).
    let (_, _, model) = common::trained();
    for solver in ["net", "net+refine", "cascade"] {
        nik()
            .args(pose)
            .arg(solver)
            .assert()
            .failure()
            .stderr(predicate::str::contains(format!(
                "--solver {solver} needs --model"
            )));
        nik()
            .args(pose)
            .arg(solver)
            .arg("--model")
            .arg(model)
            .assert()
            .failure()
            .stderr(predicate::str::contains(format!(
                "{solver} solves for tool positions only with model"
            )));
    }
}

#[test]
fn an_unreachable_pose_fails_with_both_residuals() {
    // A reachable position, an orientation the 3-joint arm cannot take
    // there: a failure that says how far it got, never an answer.
    let (p, _) = fk("sim", &[0.4, 0.9, 1.3]);
    for solver in ["dls", "global"] {
        nik()
            .args([
                "ik",
                "sim",
                "--target",
                &csv(&p),
                "--orientation",
                "0.3,0.5,0.1,0.8",
                "--solver",
                solver,
                "--json",
            ])
            .assert()
            .failure()
            .stdout(predicate::str::is_empty())
            .stderr(
                predicate::str::contains("did not converge")
                    .and(predicate::str::contains("residual_m"))
                    .and(predicate::str::contains("residual_rad")),
            );
    }
}

/// Issue 22: `ik --all --orientation` ignored `--all`. No solver lists
/// every solution of a full pose: refused, naming both flags.
#[test]
fn all_with_an_orientation_is_refused_not_ignored() {
    let (p, o) = fk("sim", &[-0.5, 1.0, 1.0]);
    for solver in [None, Some("dls"), Some("analytic")] {
        let mut cmd = nik();
        cmd.args(["ik", "sim", "--target", &csv(&p), "--orientation", &csv(&o)])
            .arg("--all");
        if let Some(s) = solver {
            cmd.args(["--solver", s]);
        }
        cmd.assert()
            .failure()
            .stdout(predicate::str::is_empty())
            .stderr(
                predicate::str::contains("--all lists the closed-form branches of a position")
                    .and(predicate::str::contains("--orientation")),
            );
    }
    // Without the orientation the branches are listed.
    nik()
        .args(["ik", "sim", "--target", &csv(&p), "--all"])
        .assert()
        .success();
}
