//! Physical sanity in evaluation (issue 11): absurd path files, and answers
//! that do not reach their point counted as failures for every solver.

use std::fs;

use nik_eval::{
    EvalError, FAILURE_TOLERANCE_M, Shape, load_csv, metrics, read_csv, spec_path, track,
    track_with, write_csv_into,
};
use nik_kinematics::{Dls, DlsConfig, IkError, SolveInfo, Solver, Vec3, preset};

#[test]
fn path_file_with_1e308_points_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("far.csv");
    fs::write(&file, "x,y,z\n0.1,0.2,0.0\n1e308,0,0\n").unwrap();
    // The format reader takes any finite number (files round-trip) ...
    assert_eq!(read_csv(&file).unwrap().points.len(), 2);
    // ... a path to track must be plausible.
    let err = load_csv(&file).unwrap_err();
    let msg = err.to_string();
    assert!(
        matches!(err, EvalError::Csv { line: Some(3), .. }) && msg.contains("far.csv"),
        "{msg}"
    );
    assert!(msg.contains("`x`") && msg.contains("implausible"), "{msg}");
    // A path built in code is checked by the tracker.
    let robot = preset("sim").unwrap();
    let mut path = spec_path("sim", Shape::Circle).unwrap();
    path.points[7] = [0.0, 1e308, 0.0];
    let mut dls = Dls::new(&robot, DlsConfig::default());
    let err = track(&robot, &mut dls, &path).unwrap_err();
    assert!(
        matches!(err, EvalError::NonFinitePoint { index: 7, .. }),
        "{err}"
    );
}

#[test]
fn dls_on_an_unreachable_point_counts_a_failure() {
    let robot = preset("sim").unwrap();
    let mut path = spec_path("sim", Shape::Circle).unwrap();
    // 8 m from a 0.45 m arm: DLS returns its best joints without converging.
    path.points[200] = [8.0, 0.0, 0.0];
    let mut dls = Dls::new(&robot, DlsConfig::default());
    let t = track(&robot, &mut dls, &path).unwrap();
    assert_eq!(t.failures, 1);
    let m = metrics("sim", "circle", "dls", &t);
    assert_eq!(m.failures, 1);
    assert!(m.max_mm > 7000.0, "{}", m.max_mm);
    assert!(m.ise.is_finite());
}

/// A solver that claims convergence and answers with the previous joints.
struct Liar;

impl Solver for Liar {
    fn name(&self) -> &str {
        "liar"
    }
    fn dof(&self) -> usize {
        3
    }
    fn solve_into(
        &mut self,
        _: Vec3,
        current: &[f64],
        out: &mut [f64],
    ) -> Result<SolveInfo, IkError> {
        out.copy_from_slice(current);
        Ok(SolveInfo {
            residual: 0.0,
            iterations: 0,
            converged: true,
        })
    }
}

#[test]
fn every_solver_that_misses_by_more_than_the_tolerance_fails() {
    let robot = preset("sim").unwrap();
    let path = spec_path("sim", Shape::Circle).unwrap();
    let t = track(&robot, &mut Liar, &path).unwrap();
    // The 0.08 m circle leaves its start: every point farther than 1 cm
    // from p_0 is a failure, whatever the solver claims.
    let far = path
        .points
        .iter()
        .filter(|p| nik_kinematics::distance(**p, path.points[0]) > FAILURE_TOLERANCE_M)
        .count();
    assert!(far > 300, "{far}");
    assert_eq!(t.failures, far);
    // A looser tolerance counts fewer.
    let loose = track_with(&robot, &mut Liar, &path, 1.0).unwrap();
    assert_eq!(loose.failures, 0);
}

#[test]
fn a_failure_tolerance_of_inf_is_refused() {
    let robot = preset("sim").unwrap();
    let path = spec_path("sim", Shape::Circle).unwrap();
    for tol in [f64::INFINITY, 0.0, -1.0, f64::NAN] {
        let err = track_with(&robot, &mut Liar, &path, tol).unwrap_err();
        assert!(matches!(err, EvalError::Tolerance { .. }), "{err}");
    }
}

#[test]
fn write_csv_into_waits_for_the_commit() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("c.csv");
    let path = spec_path("sim", Shape::Circle).unwrap();
    let mut set = nik_fs::OutputSet::new();
    write_csv_into(&mut set, &path, &file).unwrap();
    assert!(!file.exists());
    set.commit().unwrap();
    assert_eq!(read_csv(&file).unwrap().points, path.points);
}
