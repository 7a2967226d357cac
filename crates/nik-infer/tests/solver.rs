//! NetSolver: the network answer, clamping, refinement and query checks.

mod common;

use nik_infer::{
    Activation, Kernel, Model, NET_ORIENTATION_TOLERANCE_RAD, NET_TOLERANCE_M, NetSolver, Network,
    OutputMode, REFINE_TOLERANCE, Scratch, SolverKind, SolverOptions, SolverSettings, SplitMix64,
    Target,
};
use nik_kinematics::{
    IkError, Pose, PoseSolveInfo, Robot, Solver, distance, preset, transform::angle_between,
};

/// A residual model whose output is exactly `q_in + delta`: zero last
/// layer, `output_mean = delta`. A deliberately slightly wrong "network".
fn offset_model(robot: &Robot, delta: &[f32]) -> Model {
    let mut m =
        nik_infer::testing::random_model(robot, &[4], Activation::Tanh, OutputMode::Residual, 5);
    let last = m.layers.last_mut().unwrap();
    last.weight.fill(0.0);
    last.bias.fill(0.0);
    m.meta.normalisation.output_mean = delta.to_vec();
    m.meta.normalisation.output_std = vec![1.0; delta.len()];
    m.validate().unwrap();
    m
}

/// Joints inside the limits, `margin` rad away from them.
fn random_joints(robot: &Robot, rng: &mut SplitMix64, margin: f64) -> Vec<f64> {
    robot
        .limits()
        .map(|(min, max)| rng.uniform(min + margin, max - margin))
        .collect()
}

/// The smallest singular value of the 3x3 positional Jacobian, m: the
/// square root of the smallest eigenvalue of `J^T J` (closed form for a
/// symmetric 3x3 matrix, Smith 1961).
fn sigma_min(robot: &Robot, q: &[f64]) -> f64 {
    let mut j = [0.0; 9];
    robot.fk_jacobian(q, &mut j).unwrap();
    let a = |r: usize, c: usize| (0..3).map(|k| j[3 * k + r] * j[3 * k + c]).sum::<f64>();
    let m = [
        [a(0, 0), a(0, 1), a(0, 2)],
        [a(1, 0), a(1, 1), a(1, 2)],
        [a(2, 0), a(2, 1), a(2, 2)],
    ];
    let p1 = m[0][1].powi(2) + m[0][2].powi(2) + m[1][2].powi(2);
    let tr = (m[0][0] + m[1][1] + m[2][2]) / 3.0;
    let p2 = (m[0][0] - tr).powi(2) + (m[1][1] - tr).powi(2) + (m[2][2] - tr).powi(2) + 2.0 * p1;
    let p = (p2 / 6.0).sqrt();
    if p == 0.0 {
        return tr.sqrt();
    }
    let b = |r: usize, c: usize| (m[r][c] - if r == c { tr } else { 0.0 }) / p;
    let det_b = b(0, 0) * (b(1, 1) * b(2, 2) - b(1, 2) * b(2, 1))
        - b(0, 1) * (b(1, 0) * b(2, 2) - b(1, 2) * b(2, 0))
        + b(0, 2) * (b(1, 0) * b(2, 1) - b(1, 1) * b(2, 0));
    let phi = (det_b / 2.0).clamp(-1.0, 1.0).acos() / 3.0;
    let smallest = tr + 2.0 * p * (phi + 2.0 * std::f64::consts::PI / 3.0).cos();
    smallest.max(0.0).sqrt()
}

/// Random poses away from singularities (smallest singular value of J at
/// least 0.05 m, for arms of about 0.4 m reach). There Newton's method
/// converges quadratically with a bounded constant; near a singularity
/// the constant grows as 1 / sigma_min.
fn well_conditioned_joints(robot: &Robot, rng: &mut SplitMix64) -> Vec<f64> {
    loop {
        let q = random_joints(robot, rng, 0.2);
        if sigma_min(robot, &q) >= 0.05 {
            return q;
        }
    }
}

/// Runs `steps` refinement steps from `q_true + delta` at well-conditioned
/// random joints; returns the worst start error and the worst final error, m.
fn refine_from_offset(name: &str, delta: [f32; 3], steps: usize) -> (f64, f64) {
    let robot = preset(name).unwrap();
    let model = offset_model(&robot, &delta);
    let mut net = NetSolver::new(&model, 0);
    let mut refined = NetSolver::new(&model, steps);
    assert_eq!((net.name(), refined.name()), ("net", "net+refine"));
    let mut rng = SplitMix64::new(17);
    let mut out = vec![0.0; 3];
    let (mut worst_start, mut worst) = (0.0f64, 0.0f64);
    for _ in 0..300 {
        let q_true = well_conditioned_joints(&robot, &mut rng);
        let target = robot.fk(&q_true).unwrap();
        // The bare network: q_true + delta, millimetres off.
        let info = net.solve_into(target, &q_true, &mut out).unwrap();
        for j in 0..3 {
            let want = q_true[j] + delta[j] as f64;
            assert!(
                (out[j] - want).abs() < 1e-6,
                "{out:?} vs {q_true:?} + {delta:?}"
            );
        }
        let start_err = distance(robot.fk(&out).unwrap(), target);
        assert!((info.residual - start_err).abs() < 1e-12);
        worst_start = worst_start.max(start_err);
        let info = refined.solve_into(target, &q_true, &mut out).unwrap();
        let err = distance(robot.fk(&out).unwrap(), target);
        assert!((info.residual - err).abs() < 1e-15);
        assert!(info.iterations <= steps);
        assert!(robot.within_limits(&out, 0.0));
        worst = worst.max(err);
    }
    eprintln!("{name}: start up to {worst_start:.2e} m, after {steps} steps up to {worst:.2e} m");
    (worst_start, worst)
}

#[test]
fn sigma_min_is_right() {
    // Cross-check against the determinant: |det J| = product of the
    // singular values, and each is at most the largest column norm bound.
    let robot = preset("real").unwrap();
    let mut rng = SplitMix64::new(3);
    for _ in 0..100 {
        let q = random_joints(&robot, &mut rng, 0.0);
        let mut j = [0.0; 9];
        robot.fk_jacobian(&q, &mut j).unwrap();
        let det = j[0] * (j[4] * j[8] - j[5] * j[7]) - j[1] * (j[3] * j[8] - j[5] * j[6])
            + j[2] * (j[3] * j[7] - j[4] * j[6]);
        let frob = j.iter().map(|v| v * v).sum::<f64>().sqrt();
        let s = sigma_min(&robot, &q);
        // sigma_min <= |det|^(1/3) <= sigma_max <= frob, and
        // |det| <= sigma_min * frob^2.
        assert!(s <= det.abs().cbrt() + 1e-12, "{s} {det}");
        assert!(det.abs() <= s * frob * frob + 1e-15, "{s} {det} {frob}");
    }
}

#[test]
fn two_refinement_steps_from_a_trained_net_error_reach_1e_9_m() {
    // Starts up to ~1 mm off, the error of a trained network. Newton's
    // method squares the error each step (e1 ~ C e0^2, C of a few to tens
    // per metre, larger for shorter links), so two steps take 1 mm to
    // below a nanometre.
    for (name, delta) in [
        ("sim", [0.0020f32, -0.0015, 0.0020]),
        ("real", [-0.0020f32, 0.0020, 0.0015]),
    ] {
        let (start, end) = refine_from_offset(name, delta, 2);
        assert!(start > 3e-4 && start < 1.5e-3, "{name}: start {start:e}");
        assert!(end < 1e-9, "{name}: worst residual after 2 steps {end:e}");
    }
}

#[test]
fn three_refinement_steps_from_several_mm_reach_1e_9_m() {
    for (name, delta) in [
        ("sim", [0.012f32, -0.010, 0.015]),
        ("real", [-0.015f32, 0.012, 0.010]),
    ] {
        let (start, end) = refine_from_offset(name, delta, 3);
        assert!(start > 4e-3, "{name}: start {start:e}");
        assert!(end < 1e-9, "{name}: worst residual after 3 steps {end:e}");
    }
}

#[test]
fn refinement_still_helps_near_a_singularity() {
    // Close to a singularity: slower than quadratic, but every step helps.
    let robot = preset("sim").unwrap();
    let q_true = [0.659696891165783, 2.290052364100952, 1.0764300388152526];
    assert!(sigma_min(&robot, &q_true) < 0.02);
    let target = robot.fk(&q_true).unwrap();
    let model = offset_model(&robot, &[0.003, -0.0025, 0.0035]);
    let mut prev = f64::INFINITY;
    for k in 0..5 {
        let mut s = NetSolver::new(&model, k);
        let mut out = [0.0; 3];
        let info = s.solve_into(target, &q_true, &mut out).unwrap();
        assert!(
            info.residual < prev,
            "step {k}: {} !< {prev}",
            info.residual
        );
        prev = info.residual;
    }
    assert!(prev < 1e-9, "{prev}");
}

#[test]
fn converged_means_the_refinement_tolerance() {
    let robot = preset("sim").unwrap();
    let model = offset_model(&robot, &[0.001, 0.001, -0.001]);
    let mut s = NetSolver::new(&model, 20);
    let q = [0.3, 1.2, 1.5];
    let target = robot.fk(&q).unwrap();
    let mut out = [0.0; 3];
    let info = s.solve_into(target, &q, &mut out).unwrap();
    assert!(
        info.converged && info.residual <= REFINE_TOLERANCE,
        "{info:?}"
    );
    // Recomputed, not taken from the solver: FK of the answer.
    let miss = distance(robot.fk(&out).unwrap(), target);
    assert!(
        miss <= REFINE_TOLERANCE,
        "converged, but FK misses by {miss} m"
    );
    assert!((miss - info.residual).abs() <= 1e-15, "{miss} vs {info:?}");
}

#[test]
fn the_bare_network_answer_is_the_clamped_engine_output() {
    for robot in common::robots() {
        let n = robot.dof();
        let model = nik_infer::testing::random_model(
            &robot,
            &[24, 9],
            Activation::Swish,
            OutputMode::Absolute,
            3,
        );
        let net = Network::with_kernel(&model, Kernel::detect()).unwrap();
        let mut scratch = Scratch::new(&net);
        let mut solver = NetSolver::new(&model, 0);
        assert_eq!(solver.dof(), n);
        let mut rng = SplitMix64::new(8);
        let mut out = vec![0.0; n];
        let mut y = vec![0.0f32; n];
        for _ in 0..50 {
            let x = common::random_input(&robot, &mut rng, 1.0);
            let target = [x[0], x[1], x[2]];
            let current = &x[3..];
            let info = solver.solve_into(target, current, &mut out).unwrap();
            net.forward(&common::to_f32(&x), &mut y, &mut scratch);
            let mut want: Vec<f64> = y.iter().map(|&v| v as f64).collect();
            robot.clamp(&mut want);
            assert_eq!(out, want);
            assert!(robot.within_limits(&out, 0.0));
            let res = distance(robot.fk(&out).unwrap(), target);
            assert_eq!(info.residual, res);
            // Converged only within the network's tolerance (a random
            // network's answers are mostly far off).
            assert_eq!(info.iterations, 0);
            assert_eq!(info.converged, res <= NET_TOLERANCE_M, "{info:?}");
        }
    }
}

#[test]
fn answers_beyond_the_limits_are_clamped() {
    let robot = preset("real").unwrap();
    let model = offset_model(&robot, &[10.0, -10.0, 0.0]);
    let mut s = NetSolver::new(&model, 0);
    let mut out = [0.0; 3];
    s.solve_into([0.1, 0.0, 0.2], &[0.0, 0.0, 0.0], &mut out)
        .unwrap();
    assert_eq!(out, [robot.limit(0).1, robot.limit(1).0, 0.0]);
}

#[test]
fn bad_queries_are_ik_errors() {
    let robot = preset("sim").unwrap();
    let model = offset_model(&robot, &[0.0, 0.0, 0.0]);
    for k in [0, 2] {
        let mut s = NetSolver::new(&model, k);
        let mut out = [0.0; 3];
        let q = [0.0, 1.5, 1.5];
        assert!(matches!(
            s.solve_into([f64::NAN, 0.0, 0.0], &q, &mut out),
            Err(IkError::NonFiniteTarget { .. })
        ));
        assert!(matches!(
            s.solve_into([0.0, f64::INFINITY, 0.0], &q, &mut out),
            Err(IkError::NonFiniteTarget { .. })
        ));
        assert!(matches!(
            s.solve_into([0.1, 0.2, 0.0], &q[..2], &mut out),
            Err(IkError::WrongJointCount {
                expected: 3,
                got: 2
            })
        ));
        let mut long = [0.0; 4];
        assert!(matches!(
            s.solve_into([0.1, 0.2, 0.0], &q, &mut long),
            Err(IkError::WrongJointCount {
                expected: 3,
                got: 4
            })
        ));
        assert!(matches!(
            s.solve_into([0.1, 0.2, 0.0], &[0.0, f64::NAN, 1.0], &mut out),
            Err(IkError::NonFiniteJoints { .. })
        ));
        // Finite but absurd: no panic, an answer inside the limits.
        let info = s.solve_into([1e300, -1e300, 0.0], &q, &mut out).unwrap();
        assert!(robot.within_limits(&out, 0.0), "{out:?} {info:?}");
    }
}

#[test]
#[should_panic(expected = "does not fit robot")]
fn a_network_for_another_robot_is_refused() {
    let sim = preset("sim").unwrap();
    let model = offset_model(&sim, &[0.0; 3]);
    NetSolver::from_network(Network::new(&model), &common::five_joint(), 0);
}

// ---------------------------------------------------------------------
// Issue 22: `converged` means the answer meets the tolerance asked for,
// judged here by FK of the answer.

/// FK's position and orientation errors of `q` from `target`.
fn pose_miss(robot: &Robot, q: &[f64], target: &Pose) -> (f64, f64) {
    let reached = robot.fk_pose(q).unwrap();
    (
        distance(reached.translation, target.translation),
        angle_between(&target.rotation, &reached.rotation),
    )
}

#[test]
fn the_bare_network_converges_only_within_its_tolerance() {
    let robot = preset("sim").unwrap();
    let q = [0.3, 1.2, 1.5];
    let target = robot.fk(&q).unwrap();
    let mut out = [0.0; 3];
    // Answers 1e-5 rad off (micrometres) and 0.2 rad off (centimetres).
    for (delta, want) in [(1e-5f32, true), (0.2, false)] {
        let model = offset_model(&robot, &[delta, -delta, delta]);
        let mut net = NetSolver::new(&model, 0);
        let info = net.solve_into(target, &q, &mut out).unwrap();
        let miss = distance(robot.fk(&out).unwrap(), target);
        assert_eq!(info.residual, miss);
        assert_eq!(info.converged, want, "{delta}: {miss} m");
        assert_eq!(miss <= NET_TOLERANCE_M, want, "{miss}");
        // The tolerance asked for decides, either way.
        let mut loose = NetSolver::new(&model, 0).with_tolerances(1.0, 1.0).unwrap();
        assert!(loose.solve_into(target, &q, &mut out).unwrap().converged);
        let mut tight = NetSolver::new(&model, 0)
            .with_tolerances(miss / 2.0, 1.0)
            .unwrap();
        assert!(!tight.solve_into(target, &q, &mut out).unwrap().converged);
    }
    // A refined answer is judged by the tolerance asked for too, not by
    // the refinement's own 1e-13 m.
    let model = offset_model(&robot, &[0.2, -0.2, 0.2]);
    let mut one_step = NetSolver::new(&model, 1);
    let info = one_step.solve_into(target, &q, &mut out).unwrap();
    let miss = distance(robot.fk(&out).unwrap(), target);
    assert!(!info.converged && miss > 1e-6, "{info:?}");
    let mut judged = NetSolver::new(&model, 1)
        .with_tolerances(2.0 * miss, 1.0)
        .unwrap();
    assert!(judged.solve_into(target, &q, &mut out).unwrap().converged);
    for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        assert!(matches!(
            NetSolver::new(&model, 0).with_tolerances(bad, 1.0),
            Err(IkError::Config { .. })
        ));
        assert!(matches!(
            NetSolver::new(&model, 0).with_tolerances(1e-3, bad),
            Err(IkError::Config { .. })
        ));
    }
}

fn six_axis() -> Robot {
    let urdf = concat!(env!("CARGO_MANIFEST_DIR"), "/../../robots/six-axis.urdf");
    Robot::from_urdf_file(std::path::Path::new(urdf), None, None).unwrap()
}

/// A pose network answering `q_in` (zero last layer, zero output mean):
/// right exactly where the current joints already are.
fn standing_pose_model(robot: &Robot) -> Model {
    let mut m = nik_infer::testing::random_model_for(
        robot,
        Target::Pose,
        &[8],
        Activation::Tanh,
        OutputMode::Residual,
        4,
    );
    let last = m.layers.last_mut().unwrap();
    last.weight.fill(0.0);
    last.bias.fill(0.0);
    m.meta.normalisation.output_mean.fill(0.0);
    m.validate().unwrap();
    m
}

#[test]
fn a_pose_network_converges_only_within_both_tolerances() {
    let robot = six_axis();
    let n = robot.dof();
    let current = vec![0.1; n];
    let here = robot.fk_pose(&current).unwrap();
    let there = robot.fk_pose(&[0.6, -0.4, 0.9, 0.3, -0.5, 0.2]).unwrap();
    // Its own pose, another pose, and its own position turned.
    let turned = Pose::new(there.rotation, here.translation);
    let cases = [(here, true), (there, false), (turned, false)];
    let model = standing_pose_model(&robot);
    let mut out = vec![0.0; n];
    for (k, (target, want)) in cases.iter().enumerate() {
        let mut net = NetSolver::new(&model, 0);
        let info = net.solve_pose_into(target, &current, &mut out).unwrap();
        let (m, rad) = pose_miss(&robot, &out, target);
        assert_eq!((info.residual_m, info.residual_rad), (m, rad), "case {k}");
        assert_eq!(info.converged, *want, "case {k}: {info:?}");
        assert_eq!(
            m <= NET_TOLERANCE_M && rad <= NET_ORIENTATION_TOLERANCE_RAD,
            *want,
            "case {k}: {m} m, {rad} rad"
        );
    }
    // net+refine beyond the reach: neither the refinement nor its exact
    // fallback gets there, and it says so.
    let far = Pose::new(here.rotation, [5.0, 0.0, 0.0]);
    let mut refined = NetSolver::new(&model, 2);
    let info: PoseSolveInfo = refined.solve_pose_into(&far, &current, &mut out).unwrap();
    let (m, _) = pose_miss(&robot, &out, &far);
    assert!(!info.converged && m > 1.0, "{info:?}");
}

#[test]
fn the_registry_judges_net_and_net_refine_by_the_settings_tolerances() {
    let robot = preset("sim").unwrap();
    let model = offset_model(&robot, &[0.2, -0.2, 0.2]);
    let q = [0.3, 1.2, 1.5];
    let target = robot.fk(&q).unwrap();
    let mut out = [0.0; 3];
    for kind in [SolverKind::Net, SolverKind::NetRefine] {
        for (tolerance, want) in [(None, false), (Some(1.0), true)] {
            let options = SolverOptions {
                refine: Some(1),
                tolerance_m: tolerance,
                tolerance_rad: tolerance,
                ..SolverOptions::default()
            };
            let settings = SolverSettings::new(kind, Target::Position, &options).unwrap();
            let mut s = nik_infer::build(&robot, Some(&model), &settings).unwrap();
            let info = s.solve_into(target, &q, &mut out).unwrap();
            let miss = distance(robot.fk(&out).unwrap(), target);
            assert_eq!(info.converged, want, "{kind} {tolerance:?}: {miss} m");
        }
    }
    let bad = SolverOptions {
        tolerance_m: Some(f64::NAN),
        ..SolverOptions::default()
    };
    assert!(SolverSettings::new(SolverKind::Net, Target::Position, &bad).is_err());
}
