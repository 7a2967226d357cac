//! FK, Jacobian and IK against independent oracles: the SPEC 1 closed-form
//! equations, central finite differences and round trips.

use std::f64::consts::{FRAC_PI_2, PI};

use nik_kinematics::{ClosedForm, Dls, DlsConfig, IkError, Robot, Solver, Vec3, distance, preset};
use proptest::prelude::*;

/// SPEC 1.1, the seed's equations 2.1–2.6.
fn sim_closed_form(q: &[f64]) -> Vec3 {
    let (l1, l2, q2_off, q3_off) = (0.25, 0.20, 0.0, 0.0);
    let a = q[1] + q2_off;
    let b = q[1] + q2_off + PI - q[2] - q3_off;
    let x = l1 * a.cos() + l2 * b.cos();
    let r = l1 * a.sin() + l2 * b.sin();
    [x, r * q[0].cos(), r * q[0].sin()]
}

/// SPEC 1.2, simplified form.
fn real_closed_form(q: &[f64]) -> Vec3 {
    let (l1, l2, l3) = (0.08, 0.16, 0.14);
    let a = q[0] + FRAC_PI_2;
    let w = l2 * q[1].cos() + l3 * (q[1] + q[2]).cos();
    let x = l2 * q[1].sin() + l3 * (q[1] + q[2]).sin();
    [x, l1 * a.cos() - w * a.sin(), l1 * a.sin() + w * a.cos()]
}

/// The seed's equations 5.7–5.9 as printed, before `w` is factored out:
/// every link term written separately.
fn real_literal_5_7_to_5_9(q: &[f64]) -> Vec3 {
    let (l1, l2, l3) = (0.08, 0.16, 0.14);
    let (q1, q2, q3) = (q[0], q[1], q[2]);
    let x = l2 * q2.sin() + l3 * (q2 + q3).sin();
    let y = l1 * (q1 + PI / 2.0).cos()
        - l2 * q2.cos() * (q1 + PI / 2.0).sin()
        - l3 * (q2 + q3).cos() * (q1 + PI / 2.0).sin();
    let z = l1 * (q1 + PI / 2.0).sin()
        + l2 * q2.cos() * (q1 + PI / 2.0).cos()
        + l3 * (q2 + q3).cos() * (q1 + PI / 2.0).cos();
    [x, y, z]
}

fn within(robot: &Robot) -> impl Strategy<Value = Vec<f64>> {
    robot.limits().map(|(lo, hi)| lo..=hi).collect::<Vec<_>>()
}

fn assert_close(a: Vec3, b: Vec3, tol: f64) {
    assert!(
        distance(a, b) <= tol,
        "{a:?} vs {b:?}: {:e}",
        distance(a, b)
    );
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(4000))]

    #[test]
    fn sim_dh_equals_closed_form(q in within(&preset("sim").unwrap())) {
        let robot = preset("sim").unwrap();
        assert_close(robot.fk(&q).unwrap(), sim_closed_form(&q), 1e-12);
    }

    #[test]
    fn real_dh_equals_closed_form_and_literal_equations(q in within(&preset("real").unwrap())) {
        let robot = preset("real").unwrap();
        let p = robot.fk(&q).unwrap();
        assert_close(p, real_closed_form(&q), 1e-12);
        assert_close(p, real_literal_5_7_to_5_9(&q), 1e-12);
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(1000))]

    #[test]
    fn jacobian_equals_central_differences(q in within(&preset("real").unwrap()), which in 0..2usize) {
        let robot = preset(["sim", "real"][which]).unwrap();
        let n = robot.dof();
        let mut jac = vec![0.0; 3 * n];
        let p = robot.fk_jacobian(&q, &mut jac).unwrap();
        assert_close(p, robot.fk(&q).unwrap(), 1e-15);
        let h = 1e-6;
        for i in 0..n {
            let (mut qp, mut qm) = (q.clone(), q.clone());
            qp[i] += h;
            qm[i] -= h;
            let (pp, pm) = (robot.fk(&qp).unwrap(), robot.fk(&qm).unwrap());
            for r in 0..3 {
                let fd = (pp[r] - pm[r]) / (2.0 * h);
                prop_assert!((fd - jac[r * n + i]).abs() < 1e-6, "d p{r}/d q{i}: {fd} vs {}", jac[r * n + i]);
            }
        }
    }

    #[test]
    fn closed_form_round_trip(q in within(&preset("sim").unwrap()), q_real in within(&preset("real").unwrap())) {
        for (name, q) in [("sim", q), ("real", q_real)] {
            let robot = preset(name).unwrap();
            let cf = ClosedForm::new(&robot).unwrap();
            let p = robot.fk(&q).unwrap();
            let all = cf.solve_all(p, &q);
            prop_assert!(!all.is_empty(), "{name}: no branch for {q:?}");
            for s in &all {
                prop_assert!(robot.within_limits(s, 0.0));
                prop_assert!(distance(robot.fk(s).unwrap(), p) <= 1e-12, "{name}: branch {s:?} misses");
            }
            let nearest = cf.nearest(p, &q).unwrap();
            let dq = nearest.iter().zip(&q).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
            prop_assert!(dq < 1e-6, "{name}: nearest branch {nearest:?} is not the original {q:?}");
        }
    }

    #[test]
    fn dls_converges_from_nearby_start(q in within(&preset("sim").unwrap()), dq in prop::array::uniform3(-0.1..0.1f64), which in 0..2usize) {
        let robot = preset(["sim", "real"][which]).unwrap();
        let mut q = q;
        robot.clamp(&mut q);
        let p = robot.fk(&q).unwrap();
        let start: Vec<f64> = q.iter().zip(dq).map(|(a, d)| a + d).collect();
        let mut dls = Dls::new(&robot, DlsConfig::default());
        let sol = dls.solve(p, &start).unwrap();
        prop_assert!(sol.info.converged, "from {start:?} to {q:?}: {:?}", sol.info);
        prop_assert!(sol.info.residual <= 1e-9);
        prop_assert!(distance(robot.fk(&sol.joints).unwrap(), p) <= 1e-9);
        prop_assert!(robot.within_limits(&sol.joints, 0.0));
    }
}

#[test]
fn real_arm_has_several_branches_and_the_current_joints_pick_one() {
    let robot = preset("real").unwrap();
    let cf = ClosedForm::new(&robot).unwrap();
    let q = [0.2, 0.5, 0.6];
    let p = robot.fk(&q).unwrap();
    let all = cf.solve_all(p, &q);
    assert!(all.len() >= 2, "{all:?}");
    for s in &all {
        let near = cf.nearest(p, s).unwrap();
        assert_eq!(&near, s);
    }
}

#[test]
fn dls_reports_failure_for_an_unreachable_target() {
    let robot = preset("sim").unwrap();
    let mut dls = Dls::new(&robot, DlsConfig::default());
    let far = [0.0, 1.0, 0.0];
    let sol = dls.solve(far, robot.home()).unwrap();
    assert!(!sol.info.converged);
    // The arm's reach is 0.45 m, so at least 0.55 m remains, by FK too.
    assert!(sol.info.residual > 0.549, "{:?}", sol.info);
    let miss = distance(robot.fk(&sol.joints).unwrap(), far);
    assert!(
        (miss - sol.info.residual).abs() <= 1e-12,
        "{miss} vs {:?}",
        sol.info
    );
    assert!(robot.within_limits(&sol.joints, 0.0));
}

#[test]
fn closed_form_reports_unreachable_with_a_distance() {
    let robot = preset("sim").unwrap();
    let mut cf = ClosedForm::new(&robot).unwrap();
    match cf.solve([0.0, 1.0, 0.0], robot.home()) {
        Err(IkError::Unreachable {
            distance_m: Some(d),
            ..
        }) => assert!((d - 0.55).abs() < 1e-9, "{d}"),
        other => panic!("{other:?}"),
    }
}

#[test]
fn solvers_reject_bad_queries() {
    let robot = preset("sim").unwrap();
    let mut dls = Dls::new(&robot, DlsConfig::default());
    assert!(matches!(
        dls.solve([f64::NAN, 0.0, 0.0], robot.home()),
        Err(IkError::NonFiniteTarget { .. })
    ));
    assert!(matches!(
        dls.solve([0.0, 0.3, 0.0], &[0.0, 1.0]),
        Err(IkError::WrongJointCount {
            expected: 3,
            got: 2
        })
    ));
    assert!(matches!(
        robot.fk(&[0.0; 4]),
        Err(IkError::WrongJointCount {
            expected: 3,
            got: 4
        })
    ));
}

/// The desk arm of `robots/`: base yaw, shoulder and elbow pitch, a 3 cm
/// tool past the elbow link.
const YAW_PITCH_PITCH: &str = include_str!("../../../robots/desk-arm.toml");

#[test]
fn an_unfamiliar_arm_loads_and_both_solvers_work() {
    let robot = Robot::from_toml_str(YAW_PITCH_PITCH, "desk-arm.toml").unwrap();
    assert_eq!(robot.joint_names()[1], "shoulder_pitch");
    let q = [0.7, 1.0, -1.4];
    let p = robot.fk(&q).unwrap();
    // Independent oracle: planar two-link arm turned by the base yaw, the
    // tool extending the forearm by 3 cm.
    let reach = 0.22 * 1.0f64.cos() + (0.18 + 0.03) * (1.0f64 - 1.4).cos();
    let height = 0.12 + 0.22 * 1.0f64.sin() + (0.18 + 0.03) * (1.0f64 - 1.4).sin();
    assert_close(
        p,
        [reach * 0.7f64.cos(), reach * 0.7f64.sin(), height],
        1e-12,
    );
    let mut dls = Dls::new(&robot, DlsConfig::default());
    let sol = dls.solve(p, robot.home()).unwrap();
    assert!(sol.info.converged, "{:?}", sol.info);
    // Not the solver's word for it: FK of its answer, inside the limits.
    let miss = distance(robot.fk(&sol.joints).unwrap(), p);
    assert!(miss <= 1e-9, "DLS says converged but misses by {miss} m");
    assert!(
        (miss - sol.info.residual).abs() <= 1e-12,
        "{miss} vs {:?}",
        sol.info
    );
    assert!(robot.within_limits(&sol.joints, 0.0), "{:?}", sol.joints);
    let cf = ClosedForm::new(&robot).unwrap();
    assert!(
        cf.solve_all(p, &q)
            .iter()
            .any(|s| s.iter().zip(&q).all(|(a, b)| (a - b).abs() < 1e-9))
    );
}

#[test]
fn robot_files_round_trip_through_toml() {
    for name in ["sim", "real"] {
        let robot = preset(name).unwrap();
        let again = Robot::from_toml_str(&robot.to_toml().unwrap(), "again.toml").unwrap();
        assert_eq!(robot, again);
    }
}

fn load_err(text: &str) -> String {
    Robot::from_toml_str(text, "bad.toml")
        .unwrap_err()
        .to_string()
}

#[test]
fn bad_robot_files_name_the_file_and_field() {
    let missing = YAW_PITCH_PITCH.replacen("d = 0.12\n", "", 1);
    let e = load_err(&missing);
    assert!(e.contains("bad.toml") && e.contains("`d`"), "{e}");

    let extra = YAW_PITCH_PITCH.replacen("d = 0.12\n", "d = 0.12\nlength = 3\n", 1);
    let e = load_err(&extra);
    assert!(e.contains("bad.toml") && e.contains("length"), "{e}");

    let nan = YAW_PITCH_PITCH.replacen("a = 0.22", "a = nan", 1);
    let e = load_err(&nan);
    assert!(
        e.contains("bad.toml") && e.contains("joint[2].a") && e.contains("finite"),
        "{e}"
    );

    let inf = YAW_PITCH_PITCH.replacen("max = 2.5", "max = inf", 1);
    assert!(load_err(&inf).contains("joint[1].max"));

    let swapped = YAW_PITCH_PITCH.replacen("min = -0.2\nmax = 2.8", "min = 2.8\nmax = -0.2", 1);
    let e = load_err(&swapped);
    assert!(
        e.contains("joint[2].min") && e.contains("greater than max"),
        "{e}"
    );

    let none = "name = \"empty\"\nhome = []\njoint = []\n";
    assert!(load_err(none).contains("no joints"));

    let home = YAW_PITCH_PITCH.replacen("home = [0.0, 0.8, -1.2]", "home = [0.0, 0.8]", 1);
    assert!(load_err(&home).contains("`home`"));

    let sign = YAW_PITCH_PITCH.replacen(
        "offset = 0.0\nmin = -2.5",
        "offset = 0.0\nsign = 2\nmin = -2.5",
        1,
    );
    assert!(load_err(&sign).contains("joint[1].sign"));

    let rot = YAW_PITCH_PITCH.replacen(
        "home =",
        "base_rotation = [[1,0,0],[0,1,0],[0,0,-1]]\nhome =",
        1,
    );
    assert!(load_err(&rot).contains("base_rotation"));

    assert!(
        Robot::load("no-such-robot")
            .unwrap_err()
            .to_string()
            .contains("sim, real")
    );
}

#[test]
fn limits_clamp_and_wrap() {
    let robot = preset("sim").unwrap();
    let mut q = [-3.0, 0.5, 4.0];
    assert_eq!(robot.limit_violation(&q, 0.0), Some((0, -3.0)));
    robot.clamp(&mut q);
    assert!(robot.within_limits(&q, 0.0));
    assert_eq!(q, [-FRAC_PI_2, 0.5, 170f64.to_radians()]);
    let mut w = [0.0, 0.5 - 2.0 * PI, 1.0 + 2.0 * PI];
    robot.wrap_into_limits(&mut w, 0.0);
    assert!(
        (w[1] - 0.5).abs() < 1e-12 && (w[2] - 1.0).abs() < 1e-12,
        "{w:?}"
    );
}

#[test]
fn joint_positions_start_at_the_base_and_end_at_the_tool() {
    let robot = preset("sim").unwrap();
    let q = robot.home().to_vec();
    let pts = robot.joint_positions(&q).unwrap();
    assert_eq!(pts.len(), robot.dof() + 2);
    assert_close(pts[0], [0.0; 3], 0.0);
    assert_close(*pts.last().unwrap(), robot.fk(&q).unwrap(), 1e-15);
    // SPEC 1.1: the elbow point.
    let a: f64 = q[1];
    assert_close(
        pts[2],
        [
            0.25 * a.cos(),
            0.25 * a.sin() * q[0].cos(),
            0.25 * a.sin() * q[0].sin(),
        ],
        1e-12,
    );
}
