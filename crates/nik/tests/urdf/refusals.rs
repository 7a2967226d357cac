//! Bad input and unreachable targets: refusals with an empty stdout and a
//! message that says why.

use super::by_hand::max_diff;
use super::*;

/// `nik ARGS…` fails with nothing on stdout and `message` on stderr.
pub(crate) fn refused(args: &[&str], message: &str) {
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

pub(crate) fn write(dir: &tempfile::TempDir, name: &str, text: &str) -> String {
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
