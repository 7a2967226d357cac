//! Evaluation of inverse-kinematics solvers on paths (SPEC 4).
//!
//! Gives the evaluation paths (the SPEC 4 circle, ellipse and star of the
//! built-in arms, the same shapes derived automatically for any other arm,
//! and user paths from CSV files), tracks a path closed-loop with any
//! [`nik_kinematics::Solver`] — closed form, DLS, the network — and turns
//! the run into the SPEC 4 metrics (ISE, RMSE, mean and max error, success
//! rates, smoothness, time per solve) and Markdown/JSON tables. It also
//! solves batches of targets read from CSV files (`nik ik --targets`:
//! [`read_targets`], [`solve_batch`], [`BatchSummary`], [`write_answers`]),
//! over threads with one solver each ([`solve_batch_parallel`]; Python's
//! `Robot.ik` too).
//!
//! This crate must not depend on machine learning (burn, nik-infer), on
//! plotting or on ROS: it takes `&mut dyn Solver` and only provides the
//! data that the plotting crate draws.

mod auto;
mod batch;
mod error;
mod metrics;
mod path;
mod track;

pub use auto::{
    AUTO_MAX_STEP, AUTO_SHRINK, AUTO_SIZE_FRACTION, AUTO_TOLERANCE, POSE_PATH_CENTRES, auto_path,
    auto_pose_paths, check_pose_reachable, check_reachable, matches_preset, path_for,
};
pub use batch::{
    Answer, BatchSummary, Target, answers_csv, current_joints, median, percentile, read_targets,
    solve_batch, solve_batch_parallel, write_answers, write_answers_into,
};
pub use error::EvalError;
pub use metrics::{
    Metrics, format_value, metrics, table, write_metrics_json, write_metrics_json_into,
};
pub use path::{
    Path, SPEC_POINTS, STAR_INNER_RATIO, Shape, U3, V3, closed_polygon_points, ellipse_points,
    load_csv, read_csv, shape_path, spec_path, star_vertices, write_csv, write_csv_into,
};
pub use track::{
    FAILURE_TOLERANCE_M, FAILURE_TOLERANCE_RAD, START_RESTARTS, START_TOLERANCE,
    START_TOLERANCE_RAD, Tracking, start_joints, start_joints_pose, track, track_pose_with,
    track_with,
};

use nik_kinematics::{Mat3, Robot, Solver};

/// Tracks `path` with `solver` and computes its metrics, named after the
/// robot, the path and the solver.
pub fn evaluate(
    robot: &Robot,
    solver: &mut dyn Solver,
    path: &Path,
) -> Result<(Tracking, Metrics), EvalError> {
    evaluate_with(robot, solver, path, FAILURE_TOLERANCE_M)
}

/// [`evaluate`] with a failure tolerance of its own (see [`track_with`]).
pub fn evaluate_with(
    robot: &Robot,
    solver: &mut dyn Solver,
    path: &Path,
    failure_tolerance_m: f64,
) -> Result<(Tracking, Metrics), EvalError> {
    let tracking = track_with(robot, solver, path, failure_tolerance_m)?;
    let m = metrics(robot.name(), &path.name, solver.name(), &tracking);
    Ok((tracking, m))
}

/// The paths a user names: `all` (circle, ellipse and star, SPEC 4 or
/// derived for this arm), one shape's name, or a CSV file of points.
pub fn paths_named(robot: &Robot, spec: &str) -> Result<Vec<Path>, EvalError> {
    if spec == "all" {
        return Shape::ALL.iter().map(|&s| path_for(robot, s)).collect();
    }
    if let Ok(shape) = spec.parse::<Shape>() {
        return Ok(vec![path_for(robot, shape)?]);
    }
    let file = std::path::Path::new(spec);
    if file.exists() {
        return Ok(vec![load_csv(file)?]);
    }
    Err(EvalError::UnknownPath {
        name: spec.to_string(),
    })
}

/// [`paths_named`] for pose tracking: the shapes derived by
/// [`auto_pose_paths`] with their orientation, or a CSV file's points with
/// the tool orientation of home. Returns the paths, the orientation and
/// the joints whose tool pose is the paths' centre and orientation (home
/// for a CSV file).
pub fn pose_paths_named(
    robot: &Robot,
    spec: &str,
) -> Result<(Vec<Path>, Mat3, Vec<f64>), EvalError> {
    let shapes: Vec<Shape> = if spec == "all" {
        Shape::ALL.to_vec()
    } else if let Ok(shape) = spec.parse::<Shape>() {
        vec![shape]
    } else {
        let orientation = robot.fk_pose(robot.home())?.rotation;
        return Ok((
            paths_named(robot, spec)?,
            orientation,
            robot.home().to_vec(),
        ));
    };
    auto_pose_paths(robot, &shapes)
}

/// One path tracked by one solver.
#[derive(Debug, Clone)]
pub struct Evaluation {
    /// Index into the paths given to [`evaluate_all`].
    pub path: usize,
    pub tracking: Tracking,
    pub metrics: Metrics,
}

/// Every path tracked by every solver (path-major: all solvers on the
/// first path, then the next); an answer missing its point by more than
/// `failure_tolerance_m` is a failure.
pub fn evaluate_all(
    robot: &Robot,
    solvers: &mut [Box<dyn Solver + Send>],
    paths: &[Path],
    failure_tolerance_m: f64,
) -> Result<Vec<Evaluation>, EvalError> {
    let mut out = Vec::with_capacity(paths.len() * solvers.len());
    for (k, path) in paths.iter().enumerate() {
        for solver in solvers.iter_mut() {
            let (tracking, metrics) =
                evaluate_with(robot, solver.as_mut(), path, failure_tolerance_m)?;
            out.push(Evaluation {
                path: k,
                tracking,
                metrics,
            });
        }
    }
    Ok(out)
}

/// [`evaluate_all`] for pose targets: every path point with the tool
/// orientation `orientation` ([`track_pose_with`]); an answer also fails
/// when it turns the tool by more than [`FAILURE_TOLERANCE_RAD`]. The
/// metrics carry the orientation errors (`mean_deg`, `max_deg`).
pub fn evaluate_all_poses(
    robot: &Robot,
    solvers: &mut [Box<dyn Solver + Send>],
    paths: &[Path],
    orientation: &Mat3,
    failure_tolerance_m: f64,
) -> Result<Vec<Evaluation>, EvalError> {
    let mut out = Vec::with_capacity(paths.len() * solvers.len());
    for (k, path) in paths.iter().enumerate() {
        for solver in solvers.iter_mut() {
            let tracking = track_pose_with(
                robot,
                solver.as_mut(),
                path,
                orientation,
                failure_tolerance_m,
                FAILURE_TOLERANCE_RAD,
            )?;
            let metrics = metrics(robot.name(), &path.name, solver.name(), &tracking);
            out.push(Evaluation {
                path: k,
                tracking,
                metrics,
            });
        }
    }
    Ok(out)
}
