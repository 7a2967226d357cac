//! Tracking every SPEC path: the closed form, the start nearest home, DLS,
//! failing solvers and unreachable points.

use super::*;

// ---------------------------------------------------------------- tracking

fn all_spec_paths() -> Vec<(Robot, Path)> {
    let mut out = Vec::new();
    for name in ["sim", "real"] {
        let robot = preset(name).unwrap();
        for shape in Shape::ALL {
            let path = path_for(&robot, shape).unwrap();
            assert_eq!(path, spec_path(name, shape).unwrap());
            out.push((robot.clone(), path));
        }
    }
    out
}

#[test]
fn closed_form_tracks_every_spec_path_exactly_and_smoothly_away_from_limits() {
    let margin = 3f64.to_radians();
    for (robot, path) in all_spec_paths() {
        let mut cf = ClosedForm::new(&robot).unwrap();
        let t = track(&robot, &mut cf, &path).unwrap();
        let m = metrics(robot.name(), &path.name, "analytic", &t);
        let label = format!("{} {}", robot.name(), path.name);
        assert_eq!(t.failures, 0, "{label}");
        assert_eq!((t.joints.len(), t.solves), (400, 399), "{label}");
        assert!(m.ise < 1e-20, "{label}: ISE {}", m.ise);
        assert!(m.max_step_rad < 0.1, "{label}: step {}", m.max_step_rad);
        assert_eq!(m.success_0_01mm, 1.0);
        // Independent check of the errors: FK of the recorded joints.
        for (k, q) in t.joints.iter().enumerate() {
            assert!(
                distance(robot.fk(q).unwrap(), path.points[k]) < 1e-10,
                "{label} {k}"
            );
        }
        // SPEC 4: the continuous exact solution keeps 3 degrees from every limit.
        let mut closest = f64::INFINITY;
        for q in &t.joints {
            for (v, (min, max)) in q.iter().zip(robot.limits()) {
                closest = closest.min(v - min).min(max - v);
            }
        }
        assert!(
            closest >= margin,
            "{label}: {:.2} deg from a limit",
            closest.to_degrees()
        );
    }
}

#[test]
fn start_is_the_exact_solution_nearest_home() {
    for (robot, path) in all_spec_paths() {
        let q0 = start_joints(&robot, path.points[0]).unwrap();
        assert!(distance(robot.fk(&q0).unwrap(), path.points[0]) < 1e-12);
        let cf = ClosedForm::new(&robot).unwrap();
        let home = robot.home();
        let d = |q: &[f64]| {
            q.iter()
                .zip(home)
                .map(|(a, b)| (a - b) * (a - b))
                .sum::<f64>()
        };
        for other in cf.solve_all(path.points[0], home) {
            assert!(d(&q0) <= d(&other) + 1e-15);
        }
    }
}

#[test]
fn dls_tracks_every_spec_path() {
    for (robot, path) in all_spec_paths() {
        let mut dls = Dls::new(&robot, DlsConfig::default());
        let t = track(&robot, &mut dls, &path).unwrap();
        let m = metrics(robot.name(), &path.name, "dls", &t);
        assert!(
            m.ise < 1e-18,
            "{} {}: ISE {}",
            robot.name(),
            path.name,
            m.ise
        );
        assert_eq!(t.failures, 0);
        assert!(t.joints.iter().all(|q| robot.within_limits(q, 0.0)));
    }
}

/// A solver that always errors (or, with `nan`, answers NaN).
struct Broken {
    nan: bool,
    dof: usize,
}

impl Solver for Broken {
    fn name(&self) -> &str {
        "broken"
    }
    fn dof(&self) -> usize {
        self.dof
    }
    fn solve_into(
        &mut self,
        target: Vec3,
        _: &[f64],
        out: &mut [f64],
    ) -> Result<SolveInfo, IkError> {
        if self.nan {
            out.fill(f64::NAN);
            return Ok(SolveInfo {
                residual: 0.0,
                iterations: 0,
                converged: true,
            });
        }
        Err(IkError::Unreachable {
            target,
            distance_m: None,
        })
    }
}

#[test]
fn failing_solvers_are_counted_and_never_propagate() {
    let robot = preset("sim").unwrap();
    let path = spec_path("sim", Shape::Circle).unwrap();
    for nan in [false, true] {
        let t = track(&robot, &mut Broken { nan, dof: 3 }, &path).unwrap();
        assert_eq!(t.failures, 399);
        // The start is held throughout; errors are the distances from p_0.
        assert!(t.joints.iter().all(|q| q == &t.joints[0]));
        for k in 0..400 {
            let want = distance(path.points[0], path.points[k]);
            assert!((t.errors_m[k] - want).abs() < 1e-12);
        }
        let m = metrics("sim", "circle", "broken", &t);
        assert!(m.ise.is_finite() && m.max_mm.is_finite());
        assert_eq!(m.max_step_rad, 0.0);
        assert_eq!(m.failures, 399);
        // The farthest point of a 0.08 m circle from its start is 0.16 m away.
        assert!((m.max_mm - 160.0).abs() < 1e-9);
    }
    let err = track(&robot, &mut Broken { nan: false, dof: 4 }, &path).unwrap_err();
    assert!(
        matches!(
            err,
            EvalError::DofMismatch {
                solver_dof: 4,
                robot_dof: 3,
                ..
            }
        ),
        "{err}"
    );
}

#[test]
fn unreachable_points_mid_path_are_failures_not_aborts() {
    let robot = preset("sim").unwrap();
    let mut path = spec_path("sim", Shape::Circle).unwrap();
    path.points[10] = [5.0, 5.0, 5.0];
    let mut cf = ClosedForm::new(&robot).unwrap();
    let t = track(&robot, &mut cf, &path).unwrap();
    assert_eq!(t.failures, 1);
    assert_eq!(t.joints[10], t.joints[9]);
    assert!(t.errors_m[11] < 1e-12);

    let mut bad_start = spec_path("sim", Shape::Circle).unwrap();
    bad_start.points[0] = [5.0, 5.0, 5.0];
    let err = track(&robot, &mut cf, &bad_start).unwrap_err();
    assert!(matches!(err, EvalError::StartUnreachable { .. }), "{err}");
    let empty = Path {
        name: "none".into(),
        points: vec![],
        closed: false,
    };
    assert!(matches!(
        track(&robot, &mut cf, &empty),
        Err(EvalError::EmptyPath { .. })
    ));
    let mut nan = spec_path("sim", Shape::Circle).unwrap();
    nan.points[3][1] = f64::NAN;
    assert!(matches!(
        track(&robot, &mut cf, &nan),
        Err(EvalError::NonFinitePoint { index: 3, .. })
    ));
}
