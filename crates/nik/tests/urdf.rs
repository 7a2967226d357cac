//! URDF robots on the command line: every command that takes a ROBOT takes
//! a `.urdf` file (with `--base` / `--tip`). FK is checked against the
//! URDF's transforms composed by hand, DH robots round-trip through
//! `robot show --urdf`, every IK answer is checked by a second `nik fk`, a
//! 6-joint arm runs dataset, training, IK with its model and evaluation,
//! and bad input fails with an empty stdout and a message that says why.

use std::path::Path;

use predicates::prelude::*;
use serde_json::Value;

mod common;
use common::{csv, fk_pose as fk, json_of, nik, repo_file, stdout_of, vec_of};

type M3 = [[f64; 3]; 3];

fn six_axis() -> String {
    repo_file("robots/six-axis.urdf")
}

// ---- an independent oracle: rotations and their products, by hand ----

fn rx(t: f64) -> M3 {
    let (s, c) = t.sin_cos();
    [[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]]
}
fn ry(t: f64) -> M3 {
    let (s, c) = t.sin_cos();
    [[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]]
}
fn rz(t: f64) -> M3 {
    let (s, c) = t.sin_cos();
    [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]
}
fn mul(a: &M3, b: &M3) -> M3 {
    let mut m = [[0.0; 3]; 3];
    for (i, row) in m.iter_mut().enumerate() {
        for (k, v) in row.iter_mut().enumerate() {
            *v = (0..3).map(|j| a[i][j] * b[j][k]).sum();
        }
    }
    m
}
fn apply(a: &M3, v: [f64; 3]) -> [f64; 3] {
    [0, 1, 2].map(|i| (0..3).map(|j| a[i][j] * v[j]).sum())
}

/// A rigid transform (rotation, translation).
#[derive(Clone, Copy)]
struct T(M3, [f64; 3]);

impl T {
    fn then(self, o: T) -> T {
        let p = apply(&self.0, o.1);
        T(
            mul(&self.0, &o.0),
            [self.1[0] + p[0], self.1[1] + p[1], self.1[2] + p[2]],
        )
    }
}
fn shift(x: f64, y: f64, z: f64) -> T {
    T(rz(0.0), [x, y, z])
}
fn turn(r: M3) -> T {
    T(r, [0.0; 3])
}

/// robots/six-axis.urdf from `world` to `tool0`, written out joint by
/// joint from the file: mount (xyz 0.1 0 0, yaw 0.5), joint_1 (z 0.4, about
/// z), joint_2 (x 0.025, about y), joint_3 (z 0.455, about y), joint_4 (x
/// 0.42 z 0.035, about x), joint_5 (about y), joint_6 (x 0.08, about x),
/// flange (pitch pi/2).
fn six_axis_by_hand(q: &[f64; 6]) -> T {
    shift(0.1, 0.0, 0.0)
        .then(turn(rz(0.5)))
        .then(shift(0.0, 0.0, 0.4))
        .then(turn(rz(q[0])))
        .then(shift(0.025, 0.0, 0.0))
        .then(turn(ry(q[1])))
        .then(shift(0.0, 0.0, 0.455))
        .then(turn(ry(q[2])))
        .then(shift(0.42, 0.0, 0.035))
        .then(turn(rx(q[3])))
        .then(turn(ry(q[4])))
        .then(shift(0.08, 0.0, 0.0))
        .then(turn(rx(q[5])))
        .then(turn(ry(std::f64::consts::FRAC_PI_2)))
}

/// The rotation of a unit quaternion `[qx, qy, qz, qw]`.
fn quat_to_mat(q: &[f64]) -> M3 {
    let (x, y, z, w) = (q[0], q[1], q[2], q[3]);
    [
        [
            1.0 - 2.0 * (y * y + z * z),
            2.0 * (x * y - z * w),
            2.0 * (x * z + y * w),
        ],
        [
            2.0 * (x * y + z * w),
            1.0 - 2.0 * (x * x + z * z),
            2.0 * (y * z - x * w),
        ],
        [
            2.0 * (x * z - y * w),
            2.0 * (y * z + x * w),
            1.0 - 2.0 * (x * x + y * y),
        ],
    ]
}

fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

fn mat_diff(a: &M3, b: &M3) -> f64 {
    max_diff(
        &a.iter().flatten().copied().collect::<Vec<_>>(),
        &b.iter().flatten().copied().collect::<Vec<_>>(),
    )
}

/// The rotation angle between two unit quaternions (either sign).
fn angle_between(a: &[f64], b: &[f64]) -> f64 {
    let dot: f64 = a.iter().zip(b).map(|(x, y)| x * y).sum();
    2.0 * dot.abs().min(1.0).acos()
}

/// Two FK answers agree: positions and rotation matrices to `tol`.
fn assert_same_pose(a: &(Vec<f64>, Vec<f64>), b: &(Vec<f64>, Vec<f64>), tol: f64, what: &str) {
    let dp = max_diff(&a.0, &b.0);
    let dr = mat_diff(&quat_to_mat(&a.1), &quat_to_mat(&b.1));
    assert!(
        dp <= tol && dr <= tol,
        "{what}: {a:?} vs {b:?} ({dp:e} m, {dr:e})"
    );
}

const SIX_AXIS_QS: [[f64; 6]; 4] = [
    [0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [0.0, 0.5, 0.5, 0.0, 0.3, 0.0],
    [0.7, -0.4, 1.1, -2.0, 1.3, 4.0],
    [-2.5, 2.0, -2.4, 3.0, -1.9, -5.5],
];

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
    // The default solver is dls; without --json a line of joints.
    let (p, o) = fk(&urdf, &[0.0, 0.5, 0.5, 0.0, 0.3, 0.0]);
    let out = stdout_of(nik().args(["ik", &urdf, "--target", &csv(&p), "--orientation", &csv(&o)]));
    assert!(
        out.starts_with("joints [") && out.contains("pose-dls"),
        "{out}"
    );
}

/// `nik ARGS…` fails with nothing on stdout and `message` on stderr.
fn refused(args: &[&str], message: &str) {
    nik()
        .args(args)
        .assert()
        .failure()
        .stdout("")
        .stderr(predicate::str::contains(message));
}

const FORK: &str = r#"<?xml version="1.0"?>
<robot name="fork">
  <link name="base"/>
  <link name="a"/>
  <link name="left"/>
  <link name="right"/>
  <joint name="j1" type="revolute">
    <parent link="base"/><child link="a"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
  <joint name="jl" type="revolute">
    <parent link="a"/><child link="left"/>
    <origin xyz="0 0.1 0" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
  <joint name="jr" type="prismatic">
    <parent link="a"/><child link="right"/>
    <origin xyz="0 -0.1 0" rpy="0 0 0"/><axis xyz="1 0 0"/>
    <limit lower="0" upper="0.2" effort="1" velocity="1"/>
  </joint>
</robot>
"#;

const MIMIC: &str = r#"<?xml version="1.0"?>
<robot name="gripper">
  <link name="base"/>
  <link name="a"/>
  <link name="b"/>
  <joint name="j1" type="revolute">
    <parent link="base"/><child link="a"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
  <joint name="finger" type="revolute">
    <parent link="a"/><child link="b"/>
    <origin xyz="0 0.1 0" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
    <mimic joint="j1" multiplier="1" offset="0"/>
  </joint>
</robot>
"#;

fn write(dir: &tempfile::TempDir, name: &str, text: &str) -> String {
    let path = dir.path().join(name);
    std::fs::write(&path, text).unwrap();
    path.to_str().unwrap().to_string()
}

#[test]
fn an_unknown_tip_link_is_refused_listing_the_links() {
    refused(
        &["robot", "show", &six_axis(), "--tip", "flange_link"],
        "no link \"flange_link\" (the tip link); links: world, base_link, link1",
    );
    refused(
        &["fk", &six_axis(), "--base", "nowhere", "0"],
        "no link \"nowhere\" (the base link)",
    );
}

#[test]
fn a_branching_tree_needs_a_tip() {
    let dir = tempfile::tempdir().unwrap();
    let fork = write(&dir, "fork.urdf", FORK);
    refused(
        &["robot", "show", &fork],
        "the tree below link \"base\" branches at link \"a\", so the tip is ambiguous; \
         choose a tip link among: left, right",
    );
    refused(
        &["fk", &fork, "0", "0"],
        &format!("cannot load robot `{fork}`"),
    );
    // With --tip it is a chain; the prismatic joint is in metres, --deg or not.
    let v = json_of(nik().args([
        "fk", &fork, "--tip", "right", "--deg", "--json", "90", "0.15",
    ]));
    let p = vec_of(&v["position"]);
    assert!(max_diff(&p, &[0.1, 0.15, 0.1]) < 1e-12, "{v}");
}

#[test]
fn a_mimic_joint_is_refused_naming_it() {
    let dir = tempfile::tempdir().unwrap();
    let mimic = write(&dir, "gripper.urdf", MIMIC);
    refused(
        &["fk", &mimic, "0", "0"],
        "joint \"finger\" mimics joint \"j1\"",
    );
}

#[test]
fn malformed_xml_is_refused_naming_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let bad = write(
        &dir,
        "broken.urdf",
        "<robot name=\"x\"><link name=\"a\"></robot>\n",
    );
    refused(
        &["robot", "show", &bad],
        &format!("URDF file {bad}: not well-formed XML"),
    );
    refused(
        &["robot", "show", "no-such-arm.urdf"],
        "cannot load robot `no-such-arm.urdf`: cannot read URDF file no-such-arm.urdf",
    );
}

#[test]
fn base_and_tip_are_refused_with_a_dh_robot() {
    refused(
        &["robot", "show", "sim", "--base", "world"],
        "--base world: --base chooses a link of a URDF robot",
    );
    refused(
        &["fk", "sim", "--tip", "tool0", "0", "1", "1"],
        "--tip tool0: --tip chooses a link of a URDF robot",
    );
    refused(
        &[
            "ik",
            &repo_file("robots/desk-arm.toml"),
            "--target",
            "0.1,0,0.2",
            "--tip",
            "x",
        ],
        "--tip x",
    );
}

#[test]
fn what_needs_a_dh_robot_or_a_model_says_so_with_a_urdf() {
    let urdf = six_axis();
    refused(
        &[
            "ik",
            &urdf,
            "--target",
            "0.5,0.2,0.4",
            "--solver",
            "analytic",
        ],
        "closed-form IK needs a DH robot",
    );
    refused(
        &["ik", &urdf, "--target", "0.5,0.2,0.4", "--all"],
        "--all lists closed-form branches",
    );
    for solver in ["net", "net+refine", "cascade"] {
        refused(
            &["ik", &urdf, "--target", "0.5,0.2,0.4", "--solver", solver],
            &format!("--solver {solver} needs --model"),
        );
    }
    refused(
        &["robot", "show", &urdf, "--toml"],
        "a URDF chain has no DH table",
    );
    // A model of the sim arm is refused for sim written as a URDF file:
    // the same motion, but another description (a model is for the one
    // it was trained on).
    let (_dir, _, model) = common::trained();
    let dir = tempfile::tempdir().unwrap();
    let sim_urdf = write(
        &dir,
        "sim.urdf",
        &stdout_of(nik().args(["robot", "show", "sim", "--urdf"])),
    );
    refused(
        &[
            "ik",
            &sim_urdf,
            "--target",
            "0.1,0.2,0.1",
            "--model",
            model.to_str().unwrap(),
        ],
        "one is a DH robot (a TOML robot file or preset), the other a URDF chain",
    );
}

/// A 6-joint URDF arm through the whole pipeline: a dataset sampled at
/// random in joint space (checked row by row against the URDF's
/// transforms composed by hand), a network trained on it, and that
/// network solving, evaluated and refused for another arm.
#[test]
fn a_urdf_arm_runs_the_learning_pipeline() {
    let urdf = six_axis();
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("d.csv");
    let model = dir.path().join("m.nikm");
    nik()
        .args([
            "dataset",
            &urdf,
            "--random",
            "400",
            "--samples",
            "2",
            "--seed",
            "3",
        ])
        .arg("--out")
        .arg(&data)
        .assert()
        .success();
    let text = std::fs::read_to_string(&data).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next().unwrap(),
        "x,y,z,q1_in,q2_in,q3_in,q4_in,q5_in,q6_in,q1,q2,q3,q4,q5,q6"
    );
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 800);
    for row in &rows {
        let q: [f64; 6] = row[9..15].try_into().unwrap();
        let p = six_axis_by_hand(&q).1;
        assert!(max_diff(&row[..3], &p) < 1e-12, "{row:?}");
        // The inputs are the targets perturbed by at most eps/2 = 0.1 rad.
        assert!(max_diff(&row[3..9], &q) <= 0.1 + 1e-12, "{row:?}");
    }
    nik()
        .args([
            "train", &urdf, "--epochs", "3", "--hidden", "16,16", "-q", "--data",
        ])
        .arg(&data)
        .arg("--out")
        .arg(&model)
        .assert()
        .success();
    let m = model.to_str().unwrap();
    let shown = stdout_of(nik().args(["model", "show", m]));
    assert!(shown.contains("robot six-axis (6 joints)"), "{shown}");
    // The network with refinement steps from a nearby start (a 3-epoch
    // network alone is far off): checked by a second FK.
    let q = [0.3, 0.2, 0.9, -0.5, 0.6, 0.4];
    let (p, _) = fk(&urdf, &q);
    let near: Vec<f64> = q.iter().map(|v| v + 0.05).collect();
    let v = json_of(nik().args([
        "ik",
        &urdf,
        "--target",
        &csv(&p),
        "--current",
        &csv(&near),
        "--model",
        m,
        "--solver",
        "cascade",
        "--json",
    ]));
    // The cascade accepts the network's refined answer within 1 mm
    // (CASCADE_MAX_ERROR_M); the residual it reports is the true miss.
    let (reached, _) = fk(&urdf, &vec_of(&v["joints"]));
    let miss = reached
        .iter()
        .zip(&p)
        .map(|(a, b)| (a - b) * (a - b))
        .sum::<f64>()
        .sqrt();
    assert!(miss <= 1e-3, "{v}: misses by {miss:e} m");
    assert!(
        (v["residual_m"].as_f64().unwrap() - miss).abs() < 1e-12,
        "{v}: misses by {miss:e} m"
    );
    // Evaluation on the paths derived for an arbitrary arm.
    let lines = common::json_lines_of(nik().args(["eval", &urdf, "--model", m, "--json"]));
    assert!(!lines.is_empty());
    for l in &lines {
        assert_eq!(l["robot"], "six-axis", "{l}");
    }
    assert!(
        lines
            .iter()
            .any(|l| l["solver"] == "net+refine" && l["failures"] == 0),
        "{lines:?}"
    );
    // The demo on it, with random targets (a 6-joint grid is too large):
    // the report, the metrics of every path and solver, the pictures.
    let demo = dir.path().join("demo");
    nik()
        .args([
            "demo", "--robot", &urdf, "--random", "300", "--epochs", "2", "-q", "--out",
        ])
        .arg(&demo)
        .assert()
        .success();
    let report = std::fs::read_to_string(demo.join("report.md")).unwrap();
    assert!(report.contains("# nik demo: robot `six-axis`"), "{report}");
    assert!(
        report.contains("1500 rows (300 random targets, 5 samples"),
        "{report}"
    );
    let metrics: Value =
        serde_json::from_str(&std::fs::read_to_string(demo.join("metrics.json")).unwrap()).unwrap();
    let text = metrics.to_string();
    for want in ["six-axis", "circle", "ellipse", "star", "net+refine", "dls"] {
        assert!(text.contains(want), "no {want} in {text}");
    }
    for picture in ["workspace.png", "workspace.svg", "track-star-net.png"] {
        assert!(demo.join(picture).is_file(), "{picture}");
    }
    refused(
        &["demo", "--robot", &urdf, "--random", "300", "--grid", "4"],
        "cannot be used with",
    );
    // The model is for this chain: the sim arm refuses it.
    refused(
        &["ik", "sim", "--target", "0.1,0.2,0.1", "--model", m],
        "was trained for robot `six-axis` with 6 joints, but robot `sim` has 3",
    );
}

#[test]
fn a_bad_quaternion_is_refused() {
    refused(
        &[
            "ik",
            &six_axis(),
            "--target",
            "0.5,0.2,0.4",
            "--orientation",
            "0,0,0,0",
        ],
        "--orientation `0,0,0,0`",
    );
    refused(
        &[
            "ik",
            &six_axis(),
            "--target",
            "0.5,0.2,0.4",
            "--orientation",
            "0,nan,0,1",
        ],
        "--orientation `0,nan,0,1`",
    );
}

#[test]
fn current_joints_outside_the_limits_are_refused() {
    refused(
        &[
            "ik",
            &six_axis(),
            "--target",
            "0.5,0.2,0.4",
            "--current",
            "0,0,0,0,0,7",
        ],
        "--current: joint 6 (joint_6) = 7.0 rad is outside its limits [-6.109, 6.109] rad",
    );
}

#[test]
fn unreachable_targets_fail_with_residuals() {
    let urdf = six_axis();
    // Inside the summed reach but below the floor, out of the arm's reach.
    for solver in ["dls", "global"] {
        refused(
            &[
                "ik",
                &urdf,
                "--target",
                "0,0,-0.9",
                "--orientation",
                "0,0,0,1",
                "--solver",
                solver,
            ],
            "residual_rad",
        );
        nik()
            .args([
                "ik",
                &urdf,
                "--target",
                "0,0,-0.9",
                "--orientation",
                "0,0,0,1",
            ])
            .args(["--solver", solver])
            .assert()
            .failure()
            .stderr(predicate::str::contains(
                "did not converge: best position error residual_m",
            ));
        // A position target: the position solvers' own words.
        refused(
            &["ik", &urdf, "--target", "0,0,-0.9", "--solver", solver],
            "did not converge: best position error",
        );
    }
    // Beyond the summed reach: refused before any solve.
    refused(
        &["ik", &urdf, "--target", "5,0,0"],
        "target [5.0, 0.0, 0.0] is unreachable: 5.0000 m from the base",
    );
}

// ---- issue 22: files that are not trees, deep files, long names ----

/// `nik ARGS…` fails within a minute (a loop used to hang every command),
/// stdout empty, `message` on stderr.
fn refused_soon(args: &[&str], message: &str) {
    nik()
        .args(args)
        .timeout(std::time::Duration::from_secs(60))
        .assert()
        .failure()
        .stdout("")
        .stderr(predicate::str::contains(message));
}

#[test]
fn a_joint_loop_is_refused_by_every_command_naming_the_joint() {
    let dir = tempfile::tempdir().unwrap();
    // joint_1 hung below link3: link1, link2 and link3 loop.
    let text = std::fs::read_to_string(six_axis()).unwrap();
    let from = "<parent link=\"base_link\"/>\n    <child link=\"link1\"/>";
    assert!(text.contains(from));
    let cycle = write(
        &dir,
        "cycle.urdf",
        &text.replace(
            from,
            "<parent link=\"link3\"/>\n    <child link=\"link1\"/>",
        ),
    );
    let message = "joint \"joint_3\" closes a loop of joints (link3 -> link1 -> link2 -> link3); \
                   a URDF is a tree";
    refused_soon(&["robot", "show", &cycle, "--base", "link1"], message);
    refused_soon(&["fk", &cycle, "0", "0", "0", "0", "0", "0"], message);
    refused_soon(&["ik", &cycle, "--target", "0.5,0.2,0.4"], message);
    let out = dir.path().join("d.csv");
    refused_soon(
        &[
            "dataset",
            &cycle,
            "--random",
            "10",
            "--out",
            out.to_str().unwrap(),
        ],
        message,
    );
    // A joint from a link to itself (it used to spin).
    let own = write(
        &dir,
        "own.urdf",
        &text.replace(
            "</robot>",
            r#"<link name="lone"/><joint name="spin" type="fixed"><parent link="lone"/><child link="lone"/></joint></robot>"#,
        ),
    );
    refused_soon(
        &["robot", "show", &own, "--base", "lone"],
        "joint \"spin\" closes a loop of joints (lone -> lone)",
    );
}

#[test]
fn deeply_nested_xml_is_refused_not_a_crash() {
    let dir = tempfile::tempdir().unwrap();
    // 20,000 levels (140 KB) overflowed the stack: exit 134.
    let deep = write(
        &dir,
        "deep.urdf",
        &format!(
            r#"<robot name="deep"><link name="a"/>{}{}</robot>"#,
            "<g>".repeat(20_000),
            "</g>".repeat(20_000)
        ),
    );
    refused_soon(
        &["robot", "show", &deep],
        &format!("URDF file {deep}, line 1: XML elements nest more than 256 deep"),
    );
}

#[test]
fn robot_show_prints_joint_names_of_any_length() {
    let dir = tempfile::tempdir().unwrap();
    // A name of 65,536 bytes or more overflowed a format width (a panic).
    let long = "j".repeat(70_000);
    let text = std::fs::read_to_string(six_axis())
        .unwrap()
        .replace("name=\"joint_1\"", &format!("name=\"{long}\""));
    let urdf = write(&dir, "long.urdf", &text);
    let out = stdout_of(nik().args(["robot", "show", &urdf]));
    let row = out
        .lines()
        .find(|l| l.contains(&long))
        .unwrap_or_else(|| panic!("no row names the joint:\n{}", &out[..out.len().min(2000)]));
    assert!(row.trim_start().starts_with("1 "), "{}", &row[..80]);
    assert!(row.contains("revolute"), "{}", &row[row.len() - 80..]);
    // Every row pads its name to the longest.
    let header = out.lines().find(|l| l.contains("name")).unwrap();
    let at = |l: &str, w: &str| l.find(w).unwrap();
    let row2 = out.lines().find(|l| l.contains("joint_2")).unwrap();
    assert_eq!(at(header, "type"), at(row2, "revolute"));
    assert_eq!(at(row, "revolute"), at(row2, "revolute"));
}

#[test]
fn global_reaches_poses_along_a_long_prismatic_joint() {
    // A turn, a 0–100 m prismatic reach, a lift and a three-joint wrist.
    let urdf = repo_file("crates/nik-kinematics/tests/fixtures/long-reach.urdf");
    // Joints the restarts missed before their prismatic steps were scaled.
    for q in [
        [-0.201, 32.808, -2.298, -0.546, -2.491, 2.889],
        [2.529, 96.033, -2.660, -0.584, 2.525, -0.534],
        [2.960, 5.424, -0.734, -1.366, 0.361, 0.671],
    ] {
        let (p, o) = fk(&urdf, &q);
        let (ps, os) = (csv(&p), csv(&o));
        let v = json_of(nik().args([
            "ik",
            &urdf,
            "--target",
            &ps,
            "--orientation",
            &os,
            "--solver",
            "global",
            "--json",
        ]));
        let (p2, o2) = fk(&urdf, &vec_of(&v["joints"]));
        let (dp, da) = (max_diff(&p2, &p), angle_between(&o2, &o));
        assert!(dp < 1e-9 && da < 1e-8, "{v}: off by {dp:e} m, {da:e} rad");
    }
}
