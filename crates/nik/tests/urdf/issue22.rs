//! Issue 22: files that are not trees, deep files, long names, long
//! prismatic joints.

use super::by_hand::max_diff;
use super::refusals::write;
use super::*;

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
