//! FK against the oracle, `--tip`, `robot show`, DH round trips through
//! URDF, and IK answers checked by a second `nik fk`.

use super::by_hand::{
    SIX_AXIS_QS, T, assert_same_pose, mat_diff, max_diff, quat_to_mat, ry, rz, shift,
    six_axis_by_hand, turn,
};
use super::*;

#[test]
fn fk_of_a_urdf_is_the_product_of_its_transforms() {
    let urdf = six_axis();
    for q in &SIX_AXIS_QS {
        let (p, o) = fk(&urdf, q);
        let T(r, t) = six_axis_by_hand(q);
        assert!(max_diff(&p, &t) < 1e-12, "{q:?}: {p:?} vs {t:?}");
        assert!(
            mat_diff(&quat_to_mat(&o), &r) < 1e-12,
            "{q:?}: {o:?} vs {r:?}"
        );
        let norm: f64 = o.iter().map(|x| x * x).sum::<f64>().sqrt();
        assert!((norm - 1.0).abs() < 1e-12, "{o:?}");
    }
    // --deg turns degrees into radians for revolute joints.
    let q = SIX_AXIS_QS[2];
    let deg: Vec<f64> = q.iter().map(|v| v.to_degrees()).collect();
    let mut cmd = nik();
    cmd.args(["fk", &urdf, "--deg", "--json", "--"]);
    cmd.args(deg.iter().map(|v| format!("{v:.17}")));
    let v = json_of(&mut cmd);
    assert!(max_diff(&vec_of(&v["position"]), &six_axis_by_hand(&q).1) < 1e-12);
}

#[test]
fn tip_chooses_the_end_of_the_chain() {
    // To link3: mount, joint_1..joint_3, no forearm.
    let q = [0.3, -0.2, 0.9];
    let v = json_of(
        nik()
            .args(["fk", &six_axis(), "--tip", "link3", "--json", "--"])
            .args(q.map(|v| format!("{v:.17}"))),
    );
    let want = shift(0.1, 0.0, 0.0)
        .then(turn(rz(0.5)))
        .then(shift(0.0, 0.0, 0.4))
        .then(turn(rz(q[0])))
        .then(shift(0.025, 0.0, 0.0))
        .then(turn(ry(q[1])))
        .then(shift(0.0, 0.0, 0.455))
        .then(turn(ry(q[2])));
    assert!(max_diff(&vec_of(&v["position"]), &want.1) < 1e-12, "{v}");
    // From link2 on: joint_3 .. joint_6, in link2's frame.
    let show = stdout_of(nik().args([
        "robot",
        "show",
        &six_axis(),
        "--base",
        "link2",
        "--tip",
        "tool0",
    ]));
    assert!(
        show.contains("(4 joints, URDF chain from link `link2` to link `tool0`)"),
        "{show}"
    );
    assert!(
        show.contains("joint_3") && !show.contains("joint_2 "),
        "{show}"
    );
    // Six joints asked of a 3-joint chain: the count, naming the joints.
    nik()
        .args(["fk", &six_axis(), "--tip", "link3", "0", "0", "0", "0"])
        .assert()
        .failure()
        .stdout("")
        .stderr(predicate::str::contains(
            "has 3 joints (joint_1, joint_2, joint_3), got 4 values",
        ));
}

#[test]
fn robot_show_describes_the_chain() {
    let out = stdout_of(nik().args(["robot", "show", &six_axis()]));
    for want in [
        "robot six-axis (6 joints, URDF chain from link `world` to link `tool0`)",
        "joint_6",
        "revolute",
        "-350.02",
        "home [0.000000, 0.000000, 0.000000, 0.000000, 0.000000, 0.000000] rad",
        "  dls        positions: tolerance 1e-10 m, at most 200 iterations; poses: tolerances \
         1e-10 m, 1e-10 rad",
    ] {
        assert!(out.contains(want), "no `{want}` in\n{out}");
    }
    let v = json_of(nik().args(["robot", "show", &six_axis(), "--json"]));
    assert_eq!(v["name"], "six-axis");
    assert_eq!(v["base_link"], "world");
    assert_eq!(v["tip_link"], "tool0");
    assert_eq!(v["joints"].as_array().unwrap().len(), 6);
    assert_eq!(v["joints"][1]["type"], "revolute");
    assert_eq!(vec_of(&v["joints"][1]["axis"]), [0.0, 1.0, 0.0]);
    assert_eq!(v["joints"][5]["max"].as_f64(), Some(6.109));
    let home_tool = six_axis_by_hand(&[0.0; 6]).1;
    assert!(max_diff(&vec_of(&v["home_tool"]["position"]), &home_tool) < 1e-12);
}

#[test]
fn dh_robots_round_trip_through_urdf() {
    let dir = tempfile::tempdir().unwrap();
    for (robot, qs) in [
        (
            "sim",
            vec![
                vec![0.0, 1.0, 1.0],
                vec![-0.5, 1.0, 1.0],
                vec![1.2, 0.3, 2.5],
            ],
        ),
        ("real", vec![vec![0.1, 0.6, 0.8], vec![-0.3, 1.4, 1.9]]),
        (
            repo_file("robots/desk-arm.toml").leak(),
            vec![vec![0.5, 1.1, -0.9], vec![-2.0, 0.2, 1.7]],
        ),
    ] {
        let text = stdout_of(nik().args(["robot", "show", robot, "--urdf"]));
        let name = Path::new(robot).file_stem().unwrap().to_str().unwrap();
        let file = dir.path().join(format!("{name}.urdf"));
        std::fs::write(&file, &text).unwrap();
        let file = file.to_str().unwrap();
        for q in &qs {
            assert_same_pose(
                &fk(file, q),
                &fk(robot, q),
                1e-12,
                &format!("{robot} {q:?}"),
            );
        }
    }
    // A URDF written back and re-read moves alike.
    let text = stdout_of(nik().args(["robot", "show", &six_axis(), "--urdf"]));
    let file = dir.path().join("six-axis-again.URDF");
    std::fs::write(&file, &text).unwrap();
    for q in &SIX_AXIS_QS {
        assert_same_pose(
            &fk(file.to_str().unwrap(), q),
            &fk(&six_axis(), q),
            1e-12,
            &format!("six-axis {q:?}"),
        );
    }
}

/// Checks an `ik --json` answer with `nik fk`: position within 1e-9 m and,
/// with `orientation`, the rotation within 1e-8 rad.
fn check_answer(v: &Value, p: &[f64], orientation: Option<&[f64]>) {
    let joints = vec_of(&v["joints"]);
    let (p2, o2) = fk(&six_axis(), &joints);
    let dp = max_diff(&p2, p);
    assert!(dp < 1e-9, "{v}: position off by {dp:e} m");
    assert!(v["residual_m"].as_f64().unwrap() < 1e-9, "{v}");
    if let Some(o) = orientation {
        let da = angle_between(&o2, o);
        assert!(da < 1e-8, "{v}: orientation off by {da:e} rad");
        assert!(v["residual_rad"].as_f64().unwrap() < 1e-8, "{v}");
    }
}

#[test]
fn ik_reaches_poses_and_positions_checked_by_fk() {
    let urdf = six_axis();
    for q in [
        [0.0, 0.5, 0.5, 0.0, 0.3, 0.0],
        [0.7, -0.4, 1.1, -2.0, 1.3, 4.0],
    ] {
        let (p, o) = fk(&urdf, &q);
        let near: Vec<f64> = q.iter().map(|v| v + 0.1).collect();
        for solver in ["dls", "global"] {
            for current in [Some(csv(&near)), None] {
                let mut cmd = nik();
                cmd.args(["ik", &urdf, "--target", &csv(&p), "--orientation", &csv(&o)]);
                cmd.args(["--solver", solver, "--json"]);
                if let Some(c) = &current {
                    cmd.args(["--current", c]);
                }
                check_answer(&json_of(&mut cmd), &p, Some(&o));
            }
            // A position target: the position alone.
            let v = json_of(nik().args([
                "ik",
                &urdf,
                "--target",
                &csv(&p),
                "--current",
                &csv(&near),
                "--solver",
                solver,
                "--json",
            ]));
            assert!(v.get("residual_rad").is_none(), "{v}");
            check_answer(&v, &p, None);
        }
    }
    // The default solver is dls (one name for positions and poses);
    // without --json a line of joints.
    let (p, o) = fk(&urdf, &[0.0, 0.5, 0.5, 0.0, 0.3, 0.0]);
    let out = stdout_of(nik().args(["ik", &urdf, "--target", &csv(&p), "--orientation", &csv(&o)]));
    assert!(
        out.starts_with("joints [") && out.contains("(dls, "),
        "{out}"
    );
}
