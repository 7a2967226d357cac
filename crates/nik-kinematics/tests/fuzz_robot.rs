//! Fuzz: mutated robot files fed to the robot-file reader. No panic; a
//! refusal carries a message; a robot that loads has only finite numbers,
//! and so do its FK, Jacobian-free reach and TOML round trip.

mod fuzz_common;

use fuzz_common::{apply, assert_message, config, mutations, text_mutations};
use nik_kinematics::{Robot, preset};
use proptest::prelude::*;

fn seeds() -> Vec<String> {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots");
    let mut texts: Vec<String> = ["desk-arm.toml", "four-link.toml"]
        .iter()
        .map(|f| std::fs::read_to_string(dir.join(f)).unwrap())
        .collect();
    texts.push(preset("sim").unwrap().to_toml().unwrap());
    texts.push(preset("real").unwrap().to_toml().unwrap());
    texts
}

/// Every number a loaded robot holds or yields must be finite.
fn check_loaded(robot: &Robot, text: &str) -> Result<(), TestCaseError> {
    let spec = robot.to_spec().unwrap();
    let n = robot.dof();
    prop_assert!(n >= 1, "no joints:\n{text}");
    for (i, j) in spec.joint.iter().enumerate() {
        prop_assert!(
            [j.a, j.alpha, j.d, j.offset, j.min, j.max]
                .iter()
                .all(|v| v.is_finite()),
            "joint {i} holds a non-finite number: {j:?}\n{text}"
        );
    }
    prop_assert!(robot.home().iter().all(|v| v.is_finite()), "home:\n{text}");
    let dh = robot.dh().unwrap();
    prop_assert!(dh.tool().iter().all(|v| v.is_finite()), "tool:\n{text}");
    prop_assert!(
        dh.base_rotation().iter().flatten().all(|v| v.is_finite()),
        "base rotation:\n{text}"
    );
    let reach = robot.summed_reach();
    prop_assert!(
        reach.is_finite() && (reach * reach).is_finite(),
        "summed reach {reach}:\n{text}"
    );
    // FK at home and at the corners of the limits (of the first 4 joints).
    let mut poses = vec![robot.home().to_vec()];
    for mask in 0..(1u32 << n.min(4)) {
        let q: Vec<f64> = spec
            .joint
            .iter()
            .enumerate()
            .map(|(i, j)| {
                if i < 4 && mask & (1 << i) != 0 {
                    j.max
                } else {
                    j.min
                }
            })
            .collect();
        poses.push(q);
    }
    for q in &poses {
        let p = robot
            .fk(q)
            .map_err(|e| TestCaseError::fail(format!("fk({q:?}): {e}\n{text}")))?;
        prop_assert!(
            p.iter().all(|v| v.is_finite() && (v * v).is_finite()),
            "fk({q:?}) = {p:?}:\n{text}"
        );
    }
    // What it writes back loads again to the same robot.
    let again = Robot::from_toml_str(&robot.to_toml().unwrap(), "again.toml")
        .map_err(|e| TestCaseError::fail(format!("its own TOML is refused: {e}\n{text}")))?;
    prop_assert_eq!(robot, &again);
    Ok(())
}

fn check(text: &str) -> Result<(), TestCaseError> {
    match Robot::from_toml_str(text, "fuzz.toml") {
        Err(e) => assert_message(&e, "robot file"),
        Ok(robot) => check_loaded(&robot, text),
    }
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn mutated_robot_files_are_refused_or_sane(which in 0..4usize, muts in mutations()) {
        let seed = &seeds()[which];
        let text = String::from_utf8_lossy(&apply(seed.as_bytes(), &muts)).into_owned();
        check(&text)?;
    }

    #[test]
    fn robot_files_with_hostile_numbers_are_refused_or_sane(which in 0..4usize, muts in text_mutations()) {
        let seed = &seeds()[which];
        let text = String::from_utf8_lossy(&apply(seed.as_bytes(), &muts)).into_owned();
        check(&text)?;
    }
}
