//! Closed-loop tracking of a path by any solver (SPEC 4).

use std::time::Instant;

use nik_kinematics::transform::angle_between;
use nik_kinematics::{
    ClosedForm, Dls, DlsConfig, Global, GlobalConfig, MAX_JOINTS, MAX_POSITION_M, Mat3, Pose,
    PoseDlsConfig, Robot, Solver, Vec3, distance,
};
use serde::{Deserialize, Serialize};

use crate::error::EvalError;
use crate::path::Path;

/// How far the exact start may miss the first point, m.
pub const START_TOLERANCE: f64 = 1e-9;
/// DLS restarts when no closed form gives the start.
pub const START_RESTARTS: usize = 256;
/// An answer that misses its point by more than this (on the robot being
/// tracked, after clamping) is a failure in [`track`], m: whatever the
/// solver says about convergence, it did not reach the point.
pub const FAILURE_TOLERANCE_M: f64 = 0.01;
/// The orientation counterpart of [`FAILURE_TOLERANCE_M`] for pose
/// tracking ([`track_pose_with`]), rad (about 0.57°).
pub const FAILURE_TOLERANCE_RAD: f64 = 0.01;
/// How far the exact start of a pose path may turn from its first pose,
/// rad.
pub const START_TOLERANCE_RAD: f64 = 1e-9;

/// The outcome of tracking one path.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Tracking {
    /// `q_k`, k = 0..N-1, inside the limits.
    pub joints: Vec<Vec<f64>>,
    /// `FK(q_k)`.
    pub achieved: Vec<Vec3>,
    /// `e_k = |FK(q_k) - p_k|`, m.
    pub errors_m: Vec<f64>,
    /// For a pose path ([`track_pose_with`]): the angle between the tool's
    /// orientation at `q_k` and the path's, rad. Empty for a position path.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub orientation_errors_rad: Vec<f64>,
    /// For a staged solver ([`Solver::stage`]: the cascade, `global`, the
    /// cold start): the stage that answered point k, `None` at the exact
    /// start (k = 0) and where the solver gave no answer. Empty for a
    /// one-stage solver (no point has a stage).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub stages: Vec<Option<String>>,
    /// Points the solver did not reach: it returned an error or a
    /// non-finite answer (the previous joints were kept there), or an
    /// answer missing the point by more than the failure tolerance (kept,
    /// as SPEC 4's closed loop says; its error shows in the metrics).
    pub failures: usize,
    /// Wall time spent inside `solve_into` over k = 1..N-1, s.
    pub solve_seconds: f64,
    /// Number of `solve_into` calls timed (N - 1).
    pub solves: usize,
}

/// The exact IK solution of `p0` nearest (Euclidean, joint space) to home.
///
/// Uses the closed form when the arm has one (the nearest of all branches
/// inside the limits); otherwise damped least squares starting from home,
/// then from [`START_RESTARTS`] spread-out starts, which must converge to
/// [`START_TOLERANCE`]. (DLS from home finds the solution home flows into,
/// which for a point near the home tool point is the nearest one.)
pub fn start_joints(robot: &Robot, p0: Vec3) -> Result<Vec<f64>, EvalError> {
    let unreachable = |reason: String| EvalError::StartUnreachable {
        robot: robot.name().to_string(),
        point: p0,
        reason,
    };
    if p0.iter().any(|v| !v.is_finite()) {
        return Err(unreachable("the point is not finite".into()));
    }
    if let Ok(cf) = ClosedForm::new(robot) {
        return match cf.nearest(p0, robot.home()) {
            Some(q) => Ok(q.to_vec()),
            None => Err(unreachable(
                "the closed-form solver finds no solution inside the joint limits".into(),
            )),
        };
    }
    let dls = Dls::new(robot, DlsConfig::default());
    let mut q = vec![0.0; robot.dof()];
    let info = dls.solve_with_restarts(p0, robot.home(), START_RESTARTS, &mut q)?;
    if info.residual > START_TOLERANCE || q.iter().any(|v| !v.is_finite()) {
        return Err(unreachable(format!(
            "damped least squares with {START_RESTARTS} restarts gets no closer than {:.3e} m",
            info.residual
        )));
    }
    robot.clamp(&mut q);
    Ok(q)
}

/// Tracks `path` closed-loop (SPEC 4) with the failure tolerance
/// [`FAILURE_TOLERANCE_M`]; see [`track_with`].
pub fn track(robot: &Robot, solver: &mut dyn Solver, path: &Path) -> Result<Tracking, EvalError> {
    track_with(robot, solver, path, FAILURE_TOLERANCE_M)
}

/// Tracks `path` closed-loop (SPEC 4): `q_0` from [`start_joints`], then
/// `q_k = clamp(solver(p_k, q_{k-1}))`. A solver error or a non-finite
/// answer at a point keeps `q_{k-1}` and counts as a failure; an answer
/// whose error `|FK(q_k) - p_k|` on `robot` exceeds `failure_tolerance_m`
/// is kept (its error shows in the metrics) and counts as a failure too,
/// for every solver alike — converged or not, an answer that does not
/// reach the point is not a solution. Path points must be finite and
/// within [`nik_kinematics::MAX_POSITION_M`]; `failure_tolerance_m` finite
/// and > 0. Only the solver calls are timed.
pub fn track_with(
    robot: &Robot,
    solver: &mut dyn Solver,
    path: &Path,
    failure_tolerance_m: f64,
) -> Result<Tracking, EvalError> {
    check_path(robot, solver, path, failure_tolerance_m)?;
    let first = path.points[0];
    let len = path.points.len();
    let (joints, stages, failures, solve_seconds) = closed_loop(
        robot,
        &path.points,
        start_joints(robot, first)?,
        |p, prev, out| {
            let ok = solver.solve_into(p, prev, out).is_ok();
            (ok, solver.stage())
        },
        |q, p| Ok(distance(robot.fk(q)?, p) > failure_tolerance_m),
    )?;
    let mut achieved = Vec::with_capacity(len);
    let mut errors_m = Vec::with_capacity(len);
    for (q, &p) in joints.iter().zip(&path.points) {
        let x = robot.fk(q)?;
        achieved.push(x);
        errors_m.push(distance(x, p));
    }
    Ok(Tracking {
        joints,
        achieved,
        errors_m,
        orientation_errors_rad: Vec::new(),
        stages,
        failures,
        solve_seconds,
        solves: len - 1,
    })
}

/// The exact pose IK solution of `target` from home: restarted damped
/// least squares ([`Global`], home first), to [`START_TOLERANCE`] and
/// [`START_TOLERANCE_RAD`].
pub fn start_joints_pose(robot: &Robot, target: &Pose) -> Result<Vec<f64>, EvalError> {
    let defaults = GlobalConfig::default();
    let mut global = Global::new(
        robot.clone(),
        GlobalConfig {
            local: PoseDlsConfig {
                position_tolerance: START_TOLERANCE,
                orientation_tolerance: START_TOLERANCE_RAD,
                max_iterations: 200,
                ..defaults.local
            },
            restarts: START_RESTARTS,
            restart_iterations: 50,
            ..defaults
        },
    )?;
    let (q, info) = global.solve_pose(target, robot.home())?;
    if !info.converged {
        return Err(EvalError::StartUnreachable {
            robot: robot.name().to_string(),
            point: target.translation,
            reason: format!(
                "no joints reach the path's first pose with its orientation: restarted damped \
                 least squares ({START_RESTARTS} restarts) gets no closer than {:.3e} m, \
                 {:.3e} rad",
                info.residual_m, info.residual_rad
            ),
        });
    }
    Ok(q)
}

/// Tracks `path` closed-loop as poses: every point with the tool
/// orientation `orientation`, `q_0` from [`start_joints_pose`], then
/// `q_k = clamp(solver.solve_pose(pose_k, q_{k-1}))`. Failures as in
/// [`track_with`], an answer also failing when it turns the tool by more
/// than `failure_tolerance_rad`. The tracking's `orientation_errors_rad`
/// hold the angles.
pub fn track_pose_with(
    robot: &Robot,
    solver: &mut dyn Solver,
    path: &Path,
    orientation: &Mat3,
    failure_tolerance_m: f64,
    failure_tolerance_rad: f64,
) -> Result<Tracking, EvalError> {
    if !(failure_tolerance_rad.is_finite() && failure_tolerance_rad > 0.0) {
        return Err(EvalError::Tolerance {
            value: failure_tolerance_rad,
        });
    }
    // The position checks (tolerance, joint count, points) are track_with's.
    check_path(robot, solver, path, failure_tolerance_m)?;
    let pose_at = |p: Vec3| Pose::new(*orientation, p);
    let len = path.points.len();
    let (joints, stages, failures, solve_seconds) = closed_loop(
        robot,
        &path.points,
        start_joints_pose(robot, &pose_at(path.points[0]))?,
        |p, prev, out| {
            let ok = solver.solve_pose_into(&pose_at(p), prev, out).is_ok();
            (ok, solver.stage())
        },
        |q, p| {
            let reached = robot.fk_pose(q)?;
            Ok(distance(reached.translation, p) > failure_tolerance_m
                || angle_between(&reached.rotation, orientation) > failure_tolerance_rad)
        },
    )?;
    let mut achieved = Vec::with_capacity(len);
    let mut errors_m = Vec::with_capacity(len);
    let mut orientation_errors_rad = Vec::with_capacity(len);
    for (q, &p) in joints.iter().zip(&path.points) {
        let reached = robot.fk_pose(q)?;
        achieved.push(reached.translation);
        errors_m.push(distance(reached.translation, p));
        orientation_errors_rad.push(angle_between(&reached.rotation, orientation));
    }
    Ok(Tracking {
        joints,
        achieved,
        errors_m,
        orientation_errors_rad,
        stages,
        failures,
        solve_seconds,
        solves: len - 1,
    })
}

/// The closed loop of every tracking (SPEC 4): from `start`, each later
/// point solved from the previous joints by `solve` (true when it
/// answered), the answer clamped; an unanswered point or a non-finite
/// answer keeps the previous joints and fails, a kept answer fails when
/// `misses` says so. `solve` also returns the stage that answered (the
/// solver's [`Solver::stage`] after the call). Returns the joints, the
/// stages (empty when no point had one), the failures and the seconds
/// spent in `solve` alone.
#[allow(clippy::type_complexity)]
fn closed_loop(
    robot: &Robot,
    points: &[Vec3],
    start: Vec<f64>,
    mut solve: impl FnMut(Vec3, &[f64], &mut [f64]) -> (bool, Option<&'static str>),
    mut misses: impl FnMut(&[f64], Vec3) -> Result<bool, EvalError>,
) -> Result<(Vec<Vec<f64>>, Vec<Option<String>>, usize, f64), EvalError> {
    let n = robot.dof();
    let mut joints = Vec::with_capacity(points.len());
    joints.push(start);
    let mut stages: Vec<Option<&'static str>> = Vec::with_capacity(points.len());
    stages.push(None);
    let mut out = [0.0; MAX_JOINTS];
    let (mut failures, mut solve_seconds) = (0, 0.0);
    for &p in &points[1..] {
        let prev = joints.last().expect("the start is in");
        let t0 = Instant::now();
        let (answered, stage) = solve(p, prev, &mut out[..n]);
        solve_seconds += t0.elapsed().as_secs_f64();
        let answered = answered && out[..n].iter().all(|v| v.is_finite());
        stages.push(if answered { stage } else { None });
        let q = if answered {
            let mut q = out[..n].to_vec();
            robot.clamp(&mut q);
            if misses(&q, p)? {
                failures += 1;
            }
            q
        } else {
            failures += 1;
            prev.clone()
        };
        joints.push(q);
    }
    let stages = if stages.iter().any(Option::is_some) {
        stages.into_iter().map(|s| s.map(str::to_string)).collect()
    } else {
        Vec::new()
    };
    Ok((joints, stages, failures, solve_seconds))
}

/// The checks of every tracking: a finite positive tolerance, a solver for
/// the robot's joint count, a path of finite points within reach of any
/// robot nik accepts.
fn check_path(
    robot: &Robot,
    solver: &dyn Solver,
    path: &Path,
    failure_tolerance_m: f64,
) -> Result<(), EvalError> {
    if !(failure_tolerance_m.is_finite() && failure_tolerance_m > 0.0) {
        return Err(EvalError::Tolerance {
            value: failure_tolerance_m,
        });
    }
    let n = robot.dof();
    if solver.dof() != n {
        return Err(EvalError::DofMismatch {
            solver: solver.name().to_string(),
            solver_dof: solver.dof(),
            robot: robot.name().to_string(),
            robot_dof: n,
        });
    }
    if path.points.is_empty() {
        return Err(EvalError::EmptyPath {
            name: path.name.clone(),
        });
    }
    if let Some((index, point)) = path
        .points
        .iter()
        .enumerate()
        .find(|(_, p)| p.iter().any(|v| !v.is_finite() || v.abs() > MAX_POSITION_M))
    {
        return Err(EvalError::NonFinitePoint {
            path: path.name.clone(),
            index,
            point: *point,
        });
    }
    Ok(())
}
