//! Closed-loop tracking of a path by any solver (SPEC 4).

use std::time::Instant;

use nik_kinematics::{
    ClosedForm, Dls, DlsConfig, MAX_JOINTS, MAX_POSITION_M, Robot, Solver, Vec3, distance,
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

/// The outcome of tracking one path.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Tracking {
    /// `q_k`, k = 0..N-1, inside the limits.
    pub joints: Vec<Vec<f64>>,
    /// `FK(q_k)`.
    pub achieved: Vec<Vec3>,
    /// `e_k = |FK(q_k) - p_k|`, m.
    pub errors_m: Vec<f64>,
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
    let first = *path.points.first().ok_or_else(|| EvalError::EmptyPath {
        name: path.name.clone(),
    })?;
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
    let len = path.points.len();
    let mut joints = Vec::with_capacity(len);
    joints.push(start_joints(robot, first)?);
    let mut out = [0.0; MAX_JOINTS];
    let mut failures = 0;
    let mut solve_seconds = 0.0;
    for &p in &path.points[1..] {
        let prev = joints.last().expect("the start is in");
        let t0 = Instant::now();
        let result = solver.solve_into(p, prev, &mut out[..n]);
        solve_seconds += t0.elapsed().as_secs_f64();
        let q = if result.is_ok() && out[..n].iter().all(|v| v.is_finite()) {
            let mut q = out[..n].to_vec();
            robot.clamp(&mut q);
            if distance(robot.fk(&q)?, p) > failure_tolerance_m {
                failures += 1;
            }
            q
        } else {
            failures += 1;
            prev.clone()
        };
        joints.push(q);
    }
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
        failures,
        solve_seconds,
        solves: len - 1,
    })
}
