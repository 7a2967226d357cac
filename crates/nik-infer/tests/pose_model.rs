//! Pose networks and cold-start tables in model files (issue 14): the file
//! round trip, the refusal of inconsistent files, the pose network's
//! forward pass against the f64 reference (its q_in after the 15 or 16 pose
//! inputs), solvers that refuse the other kind of target, and the cold
//! start's table stage.

use std::path::Path;

use nik_infer::testing::{random_model, random_model_for};
use nik_infer::{
    Activation, COLD_START_TENSOR, ColdStage, ColdStart, ColdStartMeta, ColdTable, Model,
    NetSolver, OutputMode, SCALED_POSE_FEATURES, Target, encode_pose,
};
use nik_kinematics::{GlobalConfig, IkError, Robot, Solver};

fn six_axis() -> Robot {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../robots/six-axis.urdf");
    Robot::from_urdf_file(Path::new(path), None, None).unwrap()
}

fn pose_model(mode: OutputMode) -> Model {
    random_model_for(
        &six_axis(),
        Target::Pose,
        &[32, 16],
        Activation::Swish,
        mode,
        3,
    )
}

fn with_table(mut model: Model, rows: usize) -> Model {
    let n = model.robot().dof();
    model.meta.cold_start = Some(ColdStartMeta {
        rows,
        seed: 1,
        held_out_success: 0.5,
    });
    model.cold_start_joints = Some((0..rows * n).map(|i| (i % 7) as f32 * 0.1).collect());
    model
}

#[test]
fn a_pose_model_with_a_table_round_trips_and_old_files_stay_position_models() {
    let model = with_table(pose_model(OutputMode::Residual), 5);
    assert_eq!(model.inputs(), 15 + 6);
    let bytes = model.to_bytes().unwrap();
    let back = Model::from_bytes(&bytes, "m.nikm").unwrap();
    assert_eq!(back, model);
    assert_eq!(back.target(), Target::Pose);
    let meta = serde_json::to_value(&model.meta).unwrap();
    assert_eq!(meta["target"], "pose");
    assert_eq!(meta["cold_start"]["rows"], 5);
    assert!(String::from_utf8_lossy(&bytes).contains(COLD_START_TENSOR));

    // A position model writes no `target` (the files before pose
    // networks read as they did) and has no table.
    let position = random_model(&six_axis(), &[8], Activation::Relu, OutputMode::Absolute, 1);
    let bytes = position.to_bytes().unwrap();
    let meta = serde_json::to_value(&position.meta).unwrap();
    assert!(meta.get("target").is_none() && meta.get("cold_start").is_none());
    let back = Model::from_bytes(&bytes, "p.nikm").unwrap();
    assert_eq!(back.target(), Target::Position);
    assert_eq!(back.cold_start_joints, None);
}

#[test]
fn inconsistent_cold_start_tables_are_refused_by_name() {
    let good = with_table(pose_model(OutputMode::Residual), 4);
    let mut short = good.clone();
    short.cold_start_joints.as_mut().unwrap().pop();
    let e = short.validate().unwrap_err().to_string();
    assert!(
        e.contains("cold_start.joints") && e.contains("4 x 6"),
        "{e}"
    );

    let mut orphan = good.clone();
    orphan.meta.cold_start = None;
    let e = orphan.validate().unwrap_err().to_string();
    assert!(e.contains("cold_start") && e.contains("missing"), "{e}");

    let mut missing = good.clone();
    missing.cold_start_joints = None;
    let e = missing.validate().unwrap_err().to_string();
    assert!(
        e.contains("cold_start.joints") && e.contains("missing"),
        "{e}"
    );

    let mut nan = good.clone();
    nan.cold_start_joints.as_mut().unwrap()[7] = f32::NAN;
    let e = nan.validate().unwrap_err().to_string();
    assert!(e.contains("value [1, 1] is NaN"), "{e}");

    // A position model's input width for a pose target: named.
    let mut wide = good;
    wide.meta.target = Target::Position;
    let e = wide.validate().unwrap_err().to_string();
    assert!(
        e.contains("layer_sizes[0]") && e.contains("3 + 6 = 9"),
        "{e}"
    );
}

/// The reference's inputs for `target` from `current` (the pose encoding
/// of `mode`, then the joints).
fn reference_input(
    robot: &Robot,
    mode: OutputMode,
    target: &nik_kinematics::Pose,
    current: &[f64],
) -> Vec<f64> {
    let mut features = [0.0; SCALED_POSE_FEATURES];
    let width = encode_pose(
        target,
        &robot.fk_pose(current).unwrap(),
        mode,
        &mut features,
    );
    let mut input = features[..width].to_vec();
    input.extend(current);
    input
}

fn probe_joints(robot: &Robot, k: usize) -> Vec<f64> {
    robot
        .limits()
        .enumerate()
        .map(|(i, (lo, hi))| lo + (hi - lo) * (((k * 7 + i * 3) % 11) as f64 / 11.0))
        .collect()
}

#[test]
fn the_pose_network_matches_the_reference_with_its_joints_after_the_pose() {
    let robot = six_axis();
    for &mode in Target::Pose.output_modes() {
        let model = pose_model(mode);
        let mut net = NetSolver::for_robot(&model, &robot, 0)
            .unwrap()
            .with_passes(1);
        for k in 0..20 {
            let q = probe_joints(&robot, k);
            let target = robot.fk_pose(&q).unwrap();
            let current: Vec<f64> = q.iter().map(|v| v + 0.03).collect();
            let mut want =
                model.forward_reference(&reference_input(&robot, mode, &target, &current));
            robot.clamp(&mut want);
            let (got, info) = net.solve_pose(&target, &current).unwrap();
            for (a, b) in got.iter().zip(&want) {
                assert!((a - b).abs() < 1e-4, "{mode} pose {k}: {got:?} vs {want:?}");
            }
            let reached = robot.fk_pose(&got).unwrap();
            let miss = nik_kinematics::distance(reached.translation, target.translation);
            assert!((info.residual_m - miss).abs() < 1e-12);
        }
    }
}

#[test]
fn a_scaled_network_steps_in_proportion_to_the_error_and_not_at_all_without_one() {
    let robot = six_axis();
    let model = pose_model(OutputMode::Scaled);
    for k in 0..10 {
        let q = probe_joints(&robot, k);
        let target = robot.fk_pose(&q).unwrap();
        // At the target: no error, no step, whatever the weights.
        let at = model.forward_reference(&reference_input(&robot, OutputMode::Scaled, &target, &q));
        for (a, b) in at.iter().zip(&q) {
            assert_eq!(a, b, "pose {k}: a step without an error");
        }
        // Along one joint: the error's direction barely turns between
        // 1e-4 and 1e-6 rad, so the step shrinks with it, about 100-fold.
        let step = |h: f64| {
            let mut from = q.clone();
            from[1] += h;
            let out = model.forward_reference(&reference_input(
                &robot,
                OutputMode::Scaled,
                &target,
                &from,
            ));
            out.iter()
                .zip(&from)
                .map(|(o, f)| (o - f).powi(2))
                .sum::<f64>()
                .sqrt()
        };
        let (big, small) = (step(1e-4), step(1e-6));
        assert!(big > 0.0, "pose {k}: no step");
        assert!(
            (small / big - 0.01).abs() < 0.002,
            "pose {k}: steps {big:e} and {small:e}"
        );
    }
}

#[test]
fn passes_of_a_pose_network_alone_keep_the_best_answer_and_say_how_many_ran() {
    let robot = six_axis();
    let size = |m: f64, rad: f64| m.hypot(nik_infer::ERROR_LEVER_M * rad);
    let error = |target: &nik_kinematics::Pose, q: &[f64]| {
        let r = robot.fk_pose(q).unwrap();
        (
            nik_kinematics::distance(r.translation, target.translation),
            nik_kinematics::transform::angle_between(&target.rotation, &r.rotation),
        )
    };
    let (mut checked, mut close, mut longest) = (0, 0, 0);
    for &mode in Target::Pose.output_modes() {
        let model = pose_model(mode);
        let mut one = NetSolver::for_robot(&model, &robot, 0)
            .unwrap()
            .with_passes(1);
        let mut all = NetSolver::for_robot(&model, &robot, 0).unwrap();
        for k in 0..20 {
            let q = probe_joints(&robot, k);
            let target = robot.fk_pose(&q).unwrap();
            let current: Vec<f64> = q.iter().map(|v| v - 0.02).collect();
            let (first, a) = one.solve_pose(&target, &current).unwrap();
            let (best, b) = all.solve_pose(&target, &current).unwrap();
            assert_eq!(a.iterations, 1);
            // What is reported is the returned answer's own error (not the
            // last pass tried), by a second FK.
            let (m, rad) = error(&target, &best);
            assert!(
                (b.residual_m - m).abs() < 1e-12 && (b.residual_rad - rad).abs() < 1e-12,
                "{mode} pose {k}: {b:?} vs ({m}, {rad})"
            );
            // The passes again on the f64 reference, from the first answer:
            // each from the last one kept, ending at the first that does
            // not shrink the error (or at POSE_NET_PASSES).
            let mut kept = first.clone();
            let mut kept_size = size(a.residual_m, a.residual_rad);
            let (mut passes, mut close_call) = (1, false);
            while passes < nik_infer::POSE_NET_PASSES && kept_size > 0.0 {
                let mut next =
                    model.forward_reference(&reference_input(&robot, mode, &target, &kept));
                robot.clamp(&mut next);
                let (m, rad) = error(&target, &next);
                passes += 1;
                // The f32 network and the f64 reference differ by ~1e-6
                // rad: a comparison closer than that may go either way.
                if (size(m, rad) - kept_size).abs() < 1e-5 * (1.0 + kept_size) {
                    close_call = true;
                    break;
                }
                if size(m, rad) >= kept_size {
                    break;
                }
                (kept, kept_size) = (next, size(m, rad));
            }
            if close_call {
                close += 1;
                continue;
            }
            checked += 1;
            longest = longest.max(passes);
            assert_eq!(b.iterations, passes, "{mode} pose {k}: {b:?}");
            for (x, y) in best.iter().zip(&kept) {
                assert!(
                    (x - y).abs() < 1e-4,
                    "{mode} pose {k}: {best:?} vs {kept:?}"
                );
            }
        }
    }
    // The comparison decided nine cases in ten at least (measured: 58 of
    // 60, 2 too close to call), and some ran more than two passes
    // (measured: up to all 8): the chain of kept answers was exercised.
    assert!(
        close * 10 <= checked + close,
        "{checked} checked, {close} too close to call"
    );
    assert!(
        longest >= 3,
        "no case kept a second pass (longest {longest})"
    );
}

#[test]
fn each_network_refuses_the_kind_of_target_it_never_saw() {
    let robot = six_axis();
    let mut pose_net = NetSolver::for_robot(&pose_model(OutputMode::Residual), &robot, 2).unwrap();
    let e = pose_net.solve([0.3, 0.2, 0.5], robot.home()).unwrap_err();
    assert!(matches!(e, IkError::NotApplicable { .. }), "{e}");
    assert!(e.to_string().contains("orientation"), "{e}");

    let position = random_model(&robot, &[8], Activation::Relu, OutputMode::Residual, 2);
    let mut position_net = NetSolver::for_robot(&position, &robot, 2).unwrap();
    let target = robot.fk_pose(robot.home()).unwrap();
    let e = position_net.solve_pose(&target, robot.home()).unwrap_err();
    assert!(e.to_string().contains("positions only"), "{e}");

    // `cold` needs a table.
    let e = ColdStart::from_model(&position, &robot, GlobalConfig::default()).unwrap_err();
    // (The library names what is missing; which flag provides it is the
    // CLI's to say.)
    assert!(e.to_string().contains("no cold-start table"), "{e}");
    assert!(!e.to_string().contains("--"), "{e}");
}

#[test]
fn a_table_holding_a_solution_answers_from_the_table() {
    let robot = six_axis();
    let n = robot.dof();
    let solution = [0.4, -0.3, 0.6, 0.2, -0.5, 0.1];
    let target = robot.fk_pose(&solution).unwrap();
    // The solution slightly off, among joint vectors far from it.
    let mut joints: Vec<f64> = solution.iter().map(|v| v + 0.02).collect();
    for k in 0..50 {
        joints.extend((0..n).map(|i| -1.0 + ((k * 5 + i) % 9) as f64 * 0.2));
    }
    let table = ColdTable::new(&robot, &joints).unwrap();
    assert_eq!(table.rows(), 51);
    let mut cold = ColdStart::new(&robot, table, 2, GlobalConfig::default()).unwrap();
    let (q, info) = cold.solve_pose(&target, robot.home()).unwrap();
    assert!(info.converged, "{info:?}");
    assert_eq!(cold.last_stage(), Some(ColdStage::Table));
    let reached = robot.fk_pose(&q).unwrap();
    assert!(nik_kinematics::distance(reached.translation, target.translation) <= 1e-5);
    assert!(robot.within_limits(&q, 0.0));
    // Candidates beyond the allowed range are refused at construction.
    let table = ColdTable::new(&robot, &joints).unwrap();
    let e = ColdStart::new(&robot, table, 0, GlobalConfig::default()).unwrap_err();
    assert!(e.to_string().contains("candidates"), "{e}");
}

/// A redundant arm's cold answer slides towards the current joints: on
/// Panda (7 joints), with no table so `Global` answers first, the cold
/// start reaches the same poses (checked by FK) no farther from the
/// current joints than `Global` alone, and nearer on average.
#[test]
fn a_redundant_arms_cold_answer_is_nearer_the_current_joints_than_the_restarts_answer() {
    let urdf = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../nik-kinematics/tests/fixtures/panda.urdf"
    );
    let robot = Robot::from_urdf_file(Path::new(urdf), None, Some("panda_hand_tcp")).unwrap();
    let config = GlobalConfig::default();
    let mut cold = ColdStart::new(
        &robot,
        ColdTable::new(&robot, &[]).unwrap(),
        nik_infer::COLD_CANDIDATES,
        config,
    )
    .unwrap();
    let mut global = nik_kinematics::Global::new(robot.clone(), config).unwrap();
    let far = |a: &[f64], b: &[f64]| -> f64 {
        a.iter()
            .zip(b)
            .map(|(x, y)| (x - y).powi(2))
            .sum::<f64>()
            .sqrt()
    };
    let (mut nearer_sum, mut global_sum, mut cases) = (0.0, 0.0, 0);
    for k in 0..40 {
        let q = probe_joints(&robot, k);
        let target = robot.fk_pose(&q).unwrap();
        let current = probe_joints(&robot, k + 17);
        let (a, ia) = cold.solve_pose(&target, &current).unwrap();
        let (b, ib) = global.solve_pose(&target, &current).unwrap();
        if !(ia.converged && ib.converged) {
            continue;
        }
        let reached = robot.fk_pose(&a).unwrap();
        assert!(nik_kinematics::distance(reached.translation, target.translation) <= 1e-5);
        assert!(
            nik_kinematics::transform::angle_between(&reached.rotation, &target.rotation) <= 1e-4
        );
        assert!(far(&a, &current) <= far(&b, &current) + 1e-9, "pose {k}");
        nearer_sum += far(&a, &current);
        global_sum += far(&b, &current);
        cases += 1;
    }
    assert!(cases >= 30, "{cases}");
    assert!(
        nearer_sum < 0.99 * global_sum,
        "{nearer_sum} vs {global_sum}"
    );
}
