//! A model is bound to its robot (issue 11): another arm's model is
//! refused by default, and residuals are computed on the requested robot.

use nik_infer::{Activation, ModelError, NetSolver, OutputMode, export_onnx};
use nik_kinematics::{Robot, Solver, distance, preset};

fn longer_sim() -> Robot {
    let mut spec = preset("sim").unwrap().to_spec().unwrap();
    spec.name = "long-sim".into();
    spec.joint[1].a = 0.5;
    Robot::from_spec(spec, "long-sim.toml").unwrap()
}

#[test]
fn a_model_for_another_arm_with_the_same_joint_count_is_refused() {
    let sim = preset("sim").unwrap();
    let model =
        nik_infer::testing::random_model(&sim, &[8], Activation::Tanh, OutputMode::Residual, 1);
    model.check_robot(&sim).unwrap();
    let err = model.check_robot(&longer_sim()).unwrap_err();
    assert!(matches!(err, ModelError::OtherRobot { .. }), "{err}");
    let msg = err.to_string();
    assert!(
        msg.contains("sim") && msg.contains("long-sim") && msg.contains("joint[2].a"),
        "{msg}"
    );
    // Only the name differs: the same arm.
    let mut spec = sim.to_spec().unwrap();
    spec.name = "renamed".into();
    model
        .check_robot(&Robot::from_spec(spec, "x").unwrap())
        .unwrap();
    // Another joint count cannot even be run.
    let four = Robot::from_file(std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../robots/four-link.toml"
    )))
    .unwrap();
    assert!(NetSolver::for_robot(&model, &four, 0).is_err());
}

#[test]
fn refine_reports_the_residual_on_the_requested_robot() {
    let sim = preset("sim").unwrap();
    let other = longer_sim();
    let model =
        nik_infer::testing::random_model(&sim, &[8], Activation::Tanh, OutputMode::Residual, 2);
    let target = other.fk(&[0.2, 1.2, 1.5]).unwrap();
    let current = [0.2, 1.1, 1.4];
    for steps in [0, 2] {
        let mut solver = NetSolver::for_robot(&model, &other, steps).unwrap();
        let sol = solver.solve(target, &current).unwrap();
        let on_other = distance(other.fk(&sol.joints).unwrap(), target);
        assert!(
            (sol.info.residual - on_other).abs() < 1e-12,
            "{steps} steps: residual {} vs {on_other} on the requested arm",
            sol.info.residual
        );
        assert!(other.within_limits(&sol.joints, 0.0));
    }
}

#[cfg(unix)]
#[test]
fn model_export_to_a_fifo_is_refused_not_replaced() {
    use std::os::unix::fs::FileTypeExt;
    let dir = tempfile::tempdir().unwrap();
    let fifo = dir.path().join("m.onnx");
    assert!(
        std::process::Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .unwrap()
            .success()
    );
    let model = nik_infer::testing::random_model(
        &preset("sim").unwrap(),
        &[4],
        Activation::Relu,
        OutputMode::Absolute,
        3,
    );
    let err = export_onnx(&model, &fifo).unwrap_err();
    assert!(
        matches!(err, ModelError::Fs(nik_fs::FsError::NotRegular { .. })),
        "{err}"
    );
    let err = model.save(&fifo).unwrap_err();
    assert!(err.to_string().contains("m.onnx"), "{err}");
    assert!(
        std::fs::symlink_metadata(&fifo)
            .unwrap()
            .file_type()
            .is_fifo()
    );
    // The error chain says what the path is.
    let chain = format!("{:?}", anyhow_like(&err));
    assert!(chain.contains("FIFO"), "{chain}");
}

fn anyhow_like(e: &dyn std::error::Error) -> Vec<String> {
    let mut v = vec![e.to_string()];
    let mut s = e.source();
    while let Some(x) = s {
        v.push(x.to_string());
        s = x.source();
    }
    v
}
