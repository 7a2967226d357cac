//! A [`Robot`] over a URDF chain: the same numbers as the chain itself
//! (FK, both Jacobians, the drawing points), a Jacobian that matches
//! central differences, an exact serialisation (what a model file stores),
//! and a geometry comparison that tells arms apart.

use std::path::PathBuf;

use nik_kinematics::{Chain, Kinematics, Robot, preset};

fn fixture(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures")
        .join(name)
}

/// Panda to its flange (7 joints), and a 3-joint arm whose last joint
/// slides (a prismatic joint's FK and Jacobian columns differ in kind).
fn robots() -> Vec<Robot> {
    let slide = r#"<robot name="slide">
  <link name="base"/><link name="a"/><link name="b"/><link name="tip"/>
  <joint name="turn" type="revolute"><parent link="base"/><child link="a"/>
    <origin xyz="0 0 0.1" rpy="0.1 0 0"/><axis xyz="0 0 1"/><limit lower="-2" upper="2"/></joint>
  <joint name="lift" type="revolute"><parent link="a"/><child link="b"/>
    <origin xyz="0.05 0 0.2" rpy="0 0.3 0"/><axis xyz="0 1 0.2"/><limit lower="-1" upper="1.5"/></joint>
  <joint name="reach" type="prismatic"><parent link="b"/><child link="tip"/>
    <origin xyz="0.3 0 0"/><axis xyz="1 0 0"/><limit lower="0" upper="0.25"/></joint>
</robot>"#;
    vec![
        Robot::from_urdf_file(&fixture("panda.urdf"), None, Some("panda_link8")).unwrap(),
        Robot::from_urdf_str(slide, "slide.urdf", None, None).unwrap(),
    ]
}

/// Seeded joint vectors inside the limits.
fn samples(robot: &Robot, count: usize) -> Vec<Vec<f64>> {
    let mut state = 0x9e37_79b9_7f4a_7c15u64;
    let mut unit = move || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    (0..count)
        .map(|_| {
            robot
                .limits()
                .map(|(lo, hi)| lo + unit() * (hi - lo))
                .collect()
        })
        .collect()
}

#[test]
fn a_chain_robot_gives_its_chains_numbers() {
    for robot in robots() {
        let chain: &Chain = robot.chain().expect("a URDF robot is a chain robot");
        assert!(robot.dh().is_none());
        assert_eq!(robot.to_chain(), *chain);
        let n = robot.dof();
        assert_eq!(robot.joint_names().len(), n);
        for (name, j) in robot.joint_names().iter().zip(chain.joints()) {
            assert_eq!(*name, j.name);
        }
        // Home: zero clamped into the limits.
        for (i, &h) in robot.home().iter().enumerate() {
            let (lo, hi) = robot.limit(i);
            assert_eq!(h, 0.0f64.clamp(lo, hi));
        }
        for q in samples(&robot, 50) {
            let pose = chain.fk_pose(&q).unwrap();
            assert_eq!(robot.fk_pose(&q).unwrap(), pose);
            assert_eq!(robot.fk(&q).unwrap(), pose.translation);
            let (mut full, mut mine6, mut mine3) =
                (vec![0.0; 6 * n], vec![0.0; 6 * n], vec![0.0; 3 * n]);
            chain.fk_pose_jacobian(&q, &mut full).unwrap();
            robot.fk_pose_jacobian(&q, &mut mine6).unwrap();
            assert_eq!(robot.fk_jacobian(&q, &mut mine3).unwrap(), pose.translation);
            assert_eq!(mine6, full);
            assert_eq!(mine3[..], full[..3 * n]);
            let points = robot.joint_positions(&q).unwrap();
            assert_eq!(points.len(), n + 2);
            assert_eq!(points[0], [0.0; 3]);
            assert_eq!(*points.last().unwrap(), pose.translation);
        }
    }
}

#[test]
fn the_positional_jacobian_of_a_chain_robot_matches_central_differences() {
    for robot in robots() {
        let n = robot.dof();
        for q in samples(&robot, 20) {
            let mut jac = vec![0.0; 3 * n];
            robot.fk_jacobian(&q, &mut jac).unwrap();
            for i in 0..n {
                let h = 1e-6;
                let (mut up, mut down) = (q.clone(), q.clone());
                up[i] += h;
                down[i] -= h;
                let (a, b) = (robot.fk(&up).unwrap(), robot.fk(&down).unwrap());
                for r in 0..3 {
                    let fd = (a[r] - b[r]) / (2.0 * h);
                    assert!(
                        (fd - jac[r * n + i]).abs() < 1e-8,
                        "{} joint {i} row {r}: {fd} vs {}",
                        robot.name(),
                        jac[r * n + i]
                    );
                }
            }
        }
    }
}

#[test]
fn a_chain_robot_serialises_exactly_and_dh_robots_as_before() {
    for robot in robots() {
        let text = serde_json::to_string(&robot).unwrap();
        assert!(text.contains("\"chain\""), "{text}");
        let back: Robot = serde_json::from_str(&text).unwrap();
        assert_eq!(back, robot);
        for q in samples(&robot, 10) {
            assert_eq!(back.fk_pose(&q).unwrap(), robot.fk_pose(&q).unwrap());
        }
    }
    // A DH robot is written as its robot file's fields, as model files
    // always held it.
    let sim = preset("sim").unwrap();
    let text = serde_json::to_string(&sim).unwrap();
    let spec: nik_kinematics::RobotSpec = serde_json::from_str(&text).unwrap();
    assert_eq!(spec, sim.to_spec().unwrap());
    assert_eq!(serde_json::from_str::<Robot>(&text).unwrap(), sim);
    // A bad written robot names what is wrong (not just "no form matched").
    let slide = serde_json::to_string(&robots()[1]).unwrap();
    let sim_text = serde_json::to_string(&sim).unwrap();
    for (bad, want) in [
        (
            slide.replace("\"prismatic\"", "\"planar\""),
            "`planar` is not a joint kind",
        ),
        (
            slide.replace("\"tip_link\"", "\"tip_lnk\""),
            "unknown field `tip_lnk`",
        ),
        (
            slide.replacen(
                "\"name\":\"slide\",",
                "\"name\":\"slide\",\"tool\":[0,0,0],",
                1,
            ),
            "field `tool` belongs to a DH robot",
        ),
        (
            sim_text.replacen("\"a\":", "\"lenght\":", 1),
            "unknown field `lenght`",
        ),
        (
            sim_text.replacen("\"joint\":", "\"joints\":", 1),
            "unknown field `joints`",
        ),
    ] {
        assert!(
            bad != slide && bad != sim_text,
            "the edit did not apply: {bad}"
        );
        let err = serde_json::from_str::<Robot>(&bad).unwrap_err().to_string();
        assert!(err.contains(want), "{err}\n{bad}");
    }
}

#[test]
fn geometry_difference_tells_arms_apart() {
    let [panda, slide] = <[Robot; 2]>::try_from(robots()).unwrap();
    assert_eq!(panda.geometry_difference(&panda.clone()), None);
    assert!(
        panda
            .geometry_difference(&slide)
            .unwrap()
            .contains("joints")
    );
    // The same arm described as DH and as a chain is not the same robot
    // for a model.
    let sim = preset("sim").unwrap();
    let as_chain = Robot::from_chain(sim.to_chain(), Some(sim.home().to_vec())).unwrap();
    let why = sim.geometry_difference(&as_chain).unwrap();
    assert!(why.contains("DH robot"), "{why}");
    // A moved joint origin is named.
    let text = std::fs::read_to_string(fixture("panda.urdf")).unwrap();
    let moved = text.replacen("xyz=\"0 0 0.333\"", "xyz=\"0 0 0.334\"", 1);
    assert_ne!(moved, text, "the fixture's first joint origin moved");
    let other = Robot::from_urdf_str(&moved, "moved.urdf", None, Some("panda_link8")).unwrap();
    let why = panda.geometry_difference(&other).unwrap();
    assert!(why.contains("origin"), "{why}");
}

#[test]
fn limits_and_kinds_follow_the_chain() {
    let slide = &robots()[1];
    assert!(slide.turns(0) && slide.turns(1) && !slide.turns(2));
    assert_eq!(slide.limit(2), (0.0, 0.25));
    let err = slide
        .check_joints(&[0.0, 0.0, 0.5])
        .unwrap_err()
        .to_string();
    assert!(err.contains("(reach, prismatic) = 0.5 m"), "{err}");
    assert!(err.contains("[0, 0.25] m"), "{err}");
    let mut q = vec![5.0, -5.0, 1.0];
    Kinematics::clamp(slide, &mut q);
    assert_eq!(q, [2.0, -1.0, 0.25]);
}
