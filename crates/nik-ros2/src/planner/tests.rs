//! The planner's tests: targets checked, answers judged by FK, the
//! stages reported, paths planned.

use super::*;
use nik_kinematics::{Cascade, ClosedForm, Global, GlobalConfig, PoseDlsConfig, preset};

fn sim() -> Robot {
    preset("sim").unwrap()
}

fn six_axis() -> Robot {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../robots/six-axis.urdf");
    Robot::from_urdf_file(std::path::Path::new(path), None, None).unwrap()
}

/// `global` as the registry builds it by default (tolerances 1e-10).
fn global(robot: &Robot) -> Box<dyn Solver + Send> {
    let g = GlobalConfig::default();
    let local = PoseDlsConfig {
        position_tolerance: 1e-10,
        orientation_tolerance: 1e-10,
        ..g.local
    };
    Box::new(Global::new(robot.clone(), GlobalConfig { local, ..g }).unwrap())
}

/// The node without a model: `global` for both kinds of target.
fn exact(robot: &Robot) -> Planner {
    Planner::new(
        robot,
        global(robot),
        global(robot),
        PlannerConfig::default(),
    )
    .unwrap()
}

/// The node with a position network (here `primary`): its cascade for
/// position targets, `global` for poses.
fn with_primary(robot: &Robot, primary: Box<dyn Solver + Send>) -> Planner {
    let cascade = Cascade::new(robot, primary, 1e-3).unwrap();
    Planner::new(
        robot,
        Box::new(cascade),
        global(robot),
        PlannerConfig::default(),
    )
    .unwrap()
}

fn closed_form(robot: &Robot) -> Planner {
    with_primary(robot, Box::new(ClosedForm::new(robot).unwrap()))
}

/// A primary that is deliberately poor (answers the current joints),
/// so every real move must come from the fallback.
struct Stay(usize);
impl Solver for Stay {
    fn name(&self) -> &str {
        "stay"
    }
    fn dof(&self) -> usize {
        self.0
    }
    fn solve_into(
        &mut self,
        target: Vec3,
        current: &[f64],
        out: &mut [f64],
    ) -> Result<nik_kinematics::SolveInfo, IkError> {
        out.copy_from_slice(current);
        Ok(nik_kinematics::SolveInfo {
            residual: nik_kinematics::distance([0.0; 3], target) + 1.0,
            iterations: 0,
            converged: true,
        })
    }
}

/// A stand-in for the network: exact for small moves (within 2 cm of
/// the tool's present position), useless beyond.
struct LocalOnly(Robot, ClosedForm);
impl Solver for LocalOnly {
    fn name(&self) -> &str {
        "local"
    }
    fn dof(&self) -> usize {
        self.0.dof()
    }
    fn solve_into(
        &mut self,
        target: Vec3,
        current: &[f64],
        out: &mut [f64],
    ) -> Result<nik_kinematics::SolveInfo, IkError> {
        let here = self.0.fk(current)?;
        if nik_kinematics::distance(here, target) < 0.02 {
            self.1.solve_into(target, current, out)
        } else {
            out.copy_from_slice(current);
            Ok(nik_kinematics::SolveInfo {
                residual: nik_kinematics::distance(here, target),
                iterations: 0,
                converged: true,
            })
        }
    }
}

/// A learned pose solver stand-in: answers `answer` whatever it is
/// asked (right for one target, wrong for every other), and claims
/// convergence every time.
struct Fixed(Vec<f64>);
impl Solver for Fixed {
    fn name(&self) -> &str {
        "fixed"
    }
    fn dof(&self) -> usize {
        self.0.len()
    }
    fn solve_into(
        &mut self,
        _: Vec3,
        _: &[f64],
        out: &mut [f64],
    ) -> Result<nik_kinematics::SolveInfo, IkError> {
        out.copy_from_slice(&self.0);
        Ok(nik_kinematics::SolveInfo {
            residual: 0.0,
            iterations: 0,
            converged: true,
        })
    }
    fn solve_pose_into(
        &mut self,
        _: &Pose,
        _: &[f64],
        out: &mut [f64],
    ) -> Result<nik_kinematics::PoseSolveInfo, IkError> {
        out.copy_from_slice(&self.0);
        Ok(nik_kinematics::PoseSolveInfo {
            residual_m: 0.0,
            residual_rad: 0.0,
            iterations: 0,
            converged: true,
        })
    }
}

/// Position and orientation error of the tool at `q` from `target`.
fn pose_error(robot: &Robot, q: &[f64], target: &Pose) -> (f64, f64) {
    let p = robot.fk_pose(q).unwrap();
    (
        nik_kinematics::distance(p.translation, target.translation),
        angle_between(&target.rotation, &p.rotation),
    )
}

#[test]
fn reachable_targets_give_trajectories_that_end_on_the_target() {
    let robot = sim();
    let mut planner = closed_form(&robot);
    let target = robot.fk(&[0.2, 1.0, 1.2]).unwrap();
    let (m, by) = planner.plan(target, robot.home()).unwrap();
    assert_eq!(by.label(), "the network");
    let reached = robot.fk(&m.points.last().unwrap().positions).unwrap();
    assert!(nik_kinematics::distance(reached, target) < 1e-9);
    assert_eq!(m.joint_names, robot.joint_names());
}

#[test]
fn non_finite_and_unreachable_targets_are_rejected() {
    let robot = sim();
    let mut planner = closed_form(&robot);
    for bad in [[f64::NAN, 0.0, 0.1], [0.0, f64::INFINITY, 0.1]] {
        assert!(matches!(
            planner.plan(bad, robot.home()),
            Err(Rejection::NonFinite { .. })
        ));
    }
    assert!(matches!(
        planner.plan([10.0, 0.0, 0.0], robot.home()),
        Err(Rejection::OutOfReach { reach_m, .. }) if (reach_m - robot.summed_reach()).abs() < 1e-12
    ));
    // Within reach, outside the workspace (sim's base joint turns ±90°
    // only): every stage tried, then unreachable.
    assert!(matches!(
        planner.plan([0.0, -0.3, 0.0], robot.home()),
        Err(Rejection::Unreachable { .. })
    ));
}

#[test]
fn a_poor_primary_is_rescued_by_the_fallback_and_the_stage_says_so() {
    let robot = sim();
    let mut planner = with_primary(&robot, Box::new(Stay(3)));
    let target = robot.fk(&[0.5, 0.9, 1.4]).unwrap();
    let (q, by) = planner.solve(target, robot.home()).unwrap();
    assert!(nik_kinematics::distance(robot.fk(q).unwrap(), target) < 1e-6);
    assert_eq!(by.stage, Some("fallback"));
    assert_eq!(by.label(), "the exact fallback (dls)");
    assert!(by.is_fallback() && !by.is_restarts() && !by.is_stepped());
}

#[test]
fn far_targets_are_reached_by_stepping_the_primary() {
    let robot = sim();
    let local = LocalOnly(robot.clone(), ClosedForm::new(&robot).unwrap());
    let mut planner = with_primary(&robot, Box::new(local));
    let target = robot.fk(&[0.4, 1.1, 1.2]).unwrap();
    let from = robot.home().to_vec();
    assert!(nik_kinematics::distance(robot.fk(&from).unwrap(), target) > 0.1);
    let (q, by) = planner.solve(target, &from).unwrap();
    assert!(nik_kinematics::distance(robot.fk(q).unwrap(), target) < 1e-9);
    assert!(by.is_stepped(), "{by:?}");
    assert_eq!(by.label(), "the network in steps");
    // Close targets need no steps.
    let near = robot.fk(&[0.01, 1.58, 1.56]).unwrap();
    assert_eq!(planner.solve(near, &from).unwrap().1.stage, Some("primary"));
}

#[test]
fn frames_are_checked_only_when_configured() {
    let robot = sim();
    assert!(exact(&robot).check_frame("anything").is_ok());
    let strict = Planner::new(
        &robot,
        global(&robot),
        global(&robot),
        PlannerConfig {
            frame: Some("base_link".into()),
            ..PlannerConfig::default()
        },
    )
    .unwrap();
    assert!(strict.check_frame("base_link").is_ok());
    assert!(strict.check_frame("world").is_err());
}

#[test]
fn paths_pass_through_every_point() {
    let robot = sim();
    let mut planner = closed_form(&robot);
    let points: Vec<Vec3> = (0..40)
        .map(|k| {
            let a = k as f64 / 39.0 * std::f64::consts::TAU;
            robot
                .fk(&[0.3 + 0.2 * a.cos(), 1.2 + 0.1 * a.sin(), 1.3])
                .unwrap()
        })
        .collect();
    let (m, plan) = planner.plan_path(&points, robot.home(), 4.0).unwrap();
    assert_eq!((plan.points, plan.fallbacks), (40, 0));
    assert!(plan.max_error_m < 1e-9);
    assert!(plan.total_seconds >= 4.0 + plan.approach_seconds - 1e-9);
    let path_knots = &m.points[trajectory::MOVE_SAMPLES - 1..];
    for (k, p) in path_knots.iter().zip(&points) {
        let reached = robot.fk(&k.positions).unwrap();
        assert!(nik_kinematics::distance(reached, *p) < 1e-9);
    }
    let mut bad = points.clone();
    bad[7] = [5.0, 5.0, 5.0];
    let e = planner.plan_path(&bad, robot.home(), 4.0).unwrap_err();
    assert!(e.to_string().contains("path point 7"), "{e}");
}

#[test]
fn without_a_model_position_targets_are_solved_exactly() {
    for robot in [sim(), six_axis()] {
        let mut planner = exact(&robot);
        assert!(
            planner
                .describe()
                .starts_with("no model: solving position and pose targets with global"),
            "{}",
            planner.describe()
        );
        let mut goal = robot.home().to_vec();
        for (i, v) in goal.iter_mut().enumerate() {
            let (lo, hi) = robot.limit(i);
            *v = (*v + 0.2).clamp(lo, hi);
        }
        let target = robot.fk(&goal).unwrap();
        let (m, by) = planner.plan(target, robot.home()).unwrap();
        assert_eq!(by.label(), "damped least squares", "{}", robot.name());
        let end = &m.points.last().unwrap().positions;
        assert!(nik_kinematics::distance(robot.fk(end).unwrap(), target) < 1e-6);
        assert!(matches!(
            planner.plan([9.0, 0.0, 0.0], robot.home()),
            Err(Rejection::OutOfReach { .. })
        ));
    }
}

#[test]
fn pose_targets_are_reached_in_position_and_orientation() {
    let robot = six_axis();
    let mut planner = exact(&robot);
    let mut current = vec![0.2, 0.3, 0.4, 0.1, 0.5, 0.2];
    for k in 0..5 {
        let goal: Vec<f64> = current
            .iter()
            .map(|v| v + 0.05 * (k as f64 - 2.0))
            .collect();
        let want = robot.fk_pose(&goal).unwrap();
        let target = Planner::pose_target(want.translation, want.quaternion()).unwrap();
        let (m, by) = planner.plan_pose(&target, &current).unwrap();
        assert!(by.pose && by.solver == "global", "{by:?}");
        let end = m.points.last().unwrap().positions.clone();
        let (dp, dr) = pose_error(&robot, &end, &want);
        assert!(dp < 1e-9 && dr < 1e-9, "target {k}: {dp:e} m, {dr:e} rad");
        trajectory::check_outgoing(&robot, &m, planner.config().limits.max_joint_velocity).unwrap();
        current = end;
    }
}

#[test]
fn a_far_pose_target_is_found_by_the_global_restarts() {
    // From a start at the joint limits, a pose on another branch.
    let robot = six_axis();
    let mut planner = exact(&robot);
    let start: Vec<f64> = (0..6).map(|i| robot.limit(i).0).collect();
    let want = robot.fk_pose(&[2.5, 1.5, -2.0, 2.5, -1.5, 2.0]).unwrap();
    let (q, by) = planner.solve_pose(&want, &start).unwrap();
    let (dp, dr) = pose_error(&robot, q, &want);
    assert!(dp < 1e-9 && dr < 1e-9, "{dp:e} m, {dr:e} rad");
    assert!(
        by.is_restarts() && by.label() == "global restarts",
        "{by:?}"
    );
}

#[test]
fn a_claim_of_convergence_is_checked_by_fk_and_nothing_is_planned_for_a_miss() {
    let robot = six_axis();
    let goal = [2.5, 1.5, -2.0, 2.5, -1.5, 2.0];
    let want = robot.fk_pose(&goal).unwrap();
    let mut planner = Planner::new(
        &robot,
        global(&robot),
        Box::new(Fixed(goal.to_vec())),
        PlannerConfig::default(),
    )
    .unwrap();
    let start: Vec<f64> = (0..6).map(|i| robot.limit(i).0).collect();
    let (q, by) = planner.solve_pose(&want, &start).unwrap();
    assert_eq!(
        (q.to_vec(), by.label()),
        (goal.to_vec(), "fixed".to_string())
    );
    // The same answer for another pose claims convergence too: FK
    // measures the miss and the target is refused.
    let near = [0.1, 0.2, 0.3, 0.1, 0.2, 0.3];
    let other = robot.fk_pose(&near).unwrap();
    assert!(matches!(
        planner.plan_pose(&other, &near),
        Err(Rejection::PoseUnreachable { .. })
    ));
    // Position targets are the other solver's.
    let p = robot.fk(&near).unwrap();
    assert_eq!(planner.plan(p, robot.home()).unwrap().1.solver, "global");
}

#[test]
fn solvers_for_another_arm_are_refused() {
    let robot = six_axis();
    for (position, pose) in [
        (
            global(&robot),
            Box::new(Fixed(vec![0.0; 3])) as Box<dyn Solver + Send>,
        ),
        (
            Box::new(Fixed(vec![0.0; 3])) as Box<dyn Solver + Send>,
            global(&robot),
        ),
    ] {
        assert!(Planner::new(&robot, position, pose, PlannerConfig::default()).is_err());
    }
}

#[test]
fn bad_orientations_and_unreachable_poses_are_rejected_with_the_reason() {
    let robot = six_axis();
    let mut planner = exact(&robot);
    let p = robot.fk(robot.home()).unwrap();
    for q in [
        [0.0; 4],
        [f64::NAN, 0.0, 0.0, 1.0],
        [0.0, f64::INFINITY, 0.0, 1.0],
    ] {
        let e = Planner::pose_target(p, q).unwrap_err();
        assert!(matches!(e, Rejection::BadOrientation { .. }), "{e}");
        assert!(e.to_string().contains("is not a rotation"), "{e}");
    }
    let e = Planner::pose_target([f64::NAN, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0]).unwrap_err();
    assert!(matches!(e, Rejection::NonFinite { .. }), "{e}");
    // An unnormalised quaternion is a rotation: normalised, solved.
    let want = robot.fk_pose(&[0.1, 0.2, 0.3, 0.1, 0.2, 0.3]).unwrap();
    let doubled =
        Planner::pose_target(want.translation, want.quaternion().map(|v| 2.0 * v)).unwrap();
    assert!(planner.plan_pose(&doubled, robot.home()).is_ok());
    // The sim arm has 3 joints: the home position turned about x by
    // 1 rad is not a pose it can take.
    let sim = sim();
    let mut planner = exact(&sim);
    let p = sim.fk(sim.home()).unwrap();
    let (s, c) = (0.5f64.sin(), 0.5f64.cos());
    let turned = Planner::pose_target(p, [s, 0.0, 0.0, c]).unwrap();
    let e = planner.plan_pose(&turned, sim.home()).unwrap_err();
    match &e {
        Rejection::PoseUnreachable {
            residual_rad,
            allowed_rad,
            ..
        } => assert!(residual_rad > allowed_rad, "{e}"),
        other => panic!("{other}"),
    }
    assert!(e.to_string().contains("is unreachable"), "{e}");
}

#[test]
fn motion_settings_are_checked() {
    let robot = sim();
    let planner = |config| Planner::new(&robot, global(&robot), global(&robot), config);
    for bad in [0.0, -0.1, f64::NAN, 4.0] {
        let config = PlannerConfig {
            max_orientation_error: bad,
            ..PlannerConfig::default()
        };
        assert!(planner(config).is_err(), "{bad}");
    }
    let config = PlannerConfig {
        max_error: 0.0,
        ..PlannerConfig::default()
    };
    assert!(planner(config).is_err());
    assert!(PlannerConfig::default().validate().is_ok());
}
