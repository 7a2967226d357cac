//! Behaviour of the evaluation crate against independent oracles: hand
//! computed metrics, the SPEC 4 definitions, the closed-form solver and
//! round trips.
//!
//! Over 600 lines on purpose: one oracle per metric and solver, kept together
//! so that every SPEC 4 definition is checked in one place.

use std::f64::consts::{FRAC_PI_2, PI, TAU};

use nik_eval::{
    EvalError, Metrics, Path, SPEC_POINTS, Shape, Tracking, U3, V3, auto_path, check_reachable,
    matches_preset, metrics, path_for, read_csv, spec_path, start_joints, table, track, write_csv,
    write_metrics_json,
};
use nik_kinematics::{
    ClosedForm, Dls, DlsConfig, IkError, Robot, SolveInfo, Solver, Vec3, distance, preset,
};

fn dot(a: Vec3, b: Vec3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn sub(a: Vec3, b: Vec3) -> Vec3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

// ---------------------------------------------------------------- metrics

/// Four points with errors 0, 3, 4 and 12 mm; joints with a largest step of 0.5 rad.
fn tiny_tracking() -> Tracking {
    Tracking {
        joints: vec![
            vec![0.0, 1.0],
            vec![0.1, 1.2],
            vec![0.6, 1.1],
            vec![0.3, 0.8],
        ],
        achieved: vec![[0.0; 3]; 4],
        errors_m: vec![0.0, 0.003, 0.004, 0.012],
        orientation_errors_rad: Vec::new(),
        failures: 1,
        solve_seconds: 3e-6,
        solves: 3,
    }
}

#[test]
fn metrics_match_hand_computation() {
    let m = metrics("arm", "square", "fake", &tiny_tracking());
    // (0 + 9 + 16 + 144) e-6 / 4 = 42.25e-6 m²; sqrt = 6.5 mm.
    assert!((m.ise - 42.25e-6).abs() < 1e-18, "{}", m.ise);
    assert!((m.rmse_mm - 6.5).abs() < 1e-12, "{}", m.rmse_mm);
    assert!((m.mean_mm - 4.75).abs() < 1e-12, "{}", m.mean_mm);
    assert!((m.max_mm - 12.0).abs() < 1e-12, "{}", m.max_mm);
    // Only e_0 = 0 is below 1 mm (and below 0.01 mm).
    assert_eq!(m.success_1mm, 0.25);
    assert_eq!(m.success_0_01mm, 0.25);
    assert!((m.max_step_rad - 0.5).abs() < 1e-15, "{}", m.max_step_rad);
    assert!((m.us_per_solve - 1.0).abs() < 1e-9, "{}", m.us_per_solve);
    assert_eq!(m.failures, 1);
    assert_eq!(
        (m.robot.as_str(), m.path.as_str(), m.solver.as_str()),
        ("arm", "square", "fake")
    );
}

#[test]
fn success_counts_strictly_below_the_threshold() {
    let mut t = tiny_tracking();
    t.errors_m = vec![0.0, 0.999e-3, 1e-3, 0.5e-5];
    let m = metrics("a", "p", "s", &t);
    assert_eq!(m.success_1mm, 0.75);
    assert_eq!(m.success_0_01mm, 0.5);
}

#[test]
fn metrics_json_has_the_agreed_keys() {
    let m = metrics("arm", "square", "fake", &tiny_tracking());
    let v = serde_json::to_value(&m).unwrap();
    for key in [
        "robot",
        "path",
        "solver",
        "ise",
        "rmse_mm",
        "mean_mm",
        "max_mm",
        "success_1mm",
        "max_step_rad",
        "us_per_solve",
        "success_0_01mm",
        "failures",
    ] {
        assert!(v.get(key).is_some(), "missing {key} in {v}");
    }
    assert_eq!(v["rmse_mm"].as_f64().unwrap(), m.rmse_mm);
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("metrics.json");
    write_metrics_json(std::slice::from_ref(&m), &file).unwrap();
    let back: Vec<Metrics> =
        serde_json::from_str(&std::fs::read_to_string(&file).unwrap()).unwrap();
    assert_eq!(back, vec![m]);
    // Only the final file remains (the temporary one was renamed).
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
}

#[test]
fn table_lists_every_row_with_its_figures() {
    let mut tiny = tiny_tracking();
    tiny.errors_m = vec![0.0, 1e-15, 2e-15, 3e-15];
    let a = metrics("sim", "circle", "analytic", &tiny);
    let b = metrics("real", "star", "dls", &tiny_tracking());
    let text = table(&[a.clone(), b]);
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 4, "{text}");
    for col in [
        "robot",
        "ISE m²",
        "RMSE mm",
        "≤1 mm %",
        "≤0.01 mm %",
        "max step rad",
        "µs/solve",
    ] {
        assert!(lines[0].contains(col), "{}", lines[0]);
    }
    assert!(lines[1].starts_with("| ---"), "{}", lines[1]);
    // Every row has the same number of cells as the header.
    let cells = |l: &str| l.matches('|').count();
    assert!(lines.iter().all(|l| cells(l) == cells(lines[0])), "{text}");
    // The tiny figures are in scientific notation; ISE = 14/4 e-30 = 3.50e-30.
    assert!(lines[2].contains("3.50e-30"), "{}", lines[2]);
    assert!(
        lines[3].contains(" 6.500 |") && lines[3].contains(" 4.22e-5 |"),
        "{}",
        lines[3]
    );
    assert!(lines[3].contains("25.0"), "{}", lines[3]);
}

// ---------------------------------------------------------------- SPEC paths

struct Ring {
    robot: &'static str,
    shape: Shape,
    c: Vec3,
    a: f64,
    b: f64,
    u: Vec3,
    v: Vec3,
}

fn rings() -> Vec<Ring> {
    let (ex, ey, ez) = ([1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]);
    vec![
        Ring {
            robot: "sim",
            shape: Shape::Circle,
            c: [0.0, 0.30, 0.0],
            a: 0.08,
            b: 0.08,
            u: ex,
            v: ez,
        },
        Ring {
            robot: "sim",
            shape: Shape::Ellipse,
            c: [0.0, 0.28, 0.05],
            a: 0.10,
            b: 0.05,
            u: U3,
            v: V3,
        },
        Ring {
            robot: "real",
            shape: Shape::Circle,
            c: [0.06, -0.06, 0.25],
            a: 0.05,
            b: 0.05,
            u: ex,
            v: ey,
        },
        Ring {
            robot: "real",
            shape: Shape::Ellipse,
            c: [0.06, -0.06, 0.25],
            a: 0.06,
            b: 0.03,
            u: U3,
            v: V3,
        },
    ]
}

#[test]
fn u3_v3_are_orthonormal() {
    assert!((dot(U3, U3) - 1.0).abs() < 1e-15);
    assert!((dot(V3, V3) - 1.0).abs() < 1e-15);
    assert!(dot(U3, V3).abs() < 1e-15);
}

#[test]
fn circles_and_ellipses_follow_the_spec_formula() {
    for r in rings() {
        let path = spec_path(r.robot, r.shape).unwrap();
        assert_eq!(path.points.len(), 400);
        assert!(path.closed);
        assert_eq!(path.name, r.shape.to_string());
        let normal = [
            r.u[1] * r.v[2] - r.u[2] * r.v[1],
            r.u[2] * r.v[0] - r.u[0] * r.v[2],
            r.u[0] * r.v[1] - r.u[1] * r.v[0],
        ];
        for (k, p) in path.points.iter().enumerate() {
            let d = sub(*p, r.c);
            // In the plane, and at the SPEC parameter s = k / N.
            assert!(dot(d, normal).abs() < 1e-15, "{} {k}", r.robot);
            let (x, y) = (dot(d, r.u), dot(d, r.v));
            let t = TAU * k as f64 / 400.0;
            assert!((x - r.a * t.cos()).abs() < 1e-15 && (y - r.b * t.sin()).abs() < 1e-15);
            // The implicit equation of the ellipse (circle when a = b).
            assert!(((x / r.a).powi(2) + (y / r.b).powi(2) - 1.0).abs() < 1e-12);
        }
        // The semi-axes lie along u (s = 0) and v (s = 1/4).
        assert!(
            distance(
                path.points[0],
                std::array::from_fn(|i| r.c[i] + r.a * r.u[i])
            ) < 1e-15
        );
        assert!(
            distance(
                path.points[100],
                std::array::from_fn(|i| r.c[i] + r.b * r.v[i])
            ) < 1e-15
        );
        // Closed: from the last point back to the first is one ordinary step.
        let step = distance(path.points[0], path.points[1]);
        let wrap = distance(path.points[399], path.points[0]);
        if r.a == r.b {
            assert!((wrap - step).abs() < 1e-15);
        }
    }
    assert!(spec_path("ur5", Shape::Circle).is_none());
}

#[test]
fn stars_are_sampled_by_arc_length_from_vertex_zero() {
    let (ex, ey, ez) = ([1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]);
    let cases = [
        ("sim", [0.02, 0.26, 0.02], 0.10, ex, ez),
        ("real", [0.06, -0.06, 0.25], 0.06, ex, ey),
    ];
    for (robot, c, outer, u, v) in cases {
        let path = spec_path(robot, Shape::Star).unwrap();
        assert_eq!(path.points.len(), 400);
        assert!(path.closed);
        let inner = 0.382 * outer;
        // Independent vertices from the SPEC sentence.
        let vertices: Vec<Vec3> = (0..10usize)
            .map(|j| {
                let ang = FRAC_PI_2 + j as f64 * PI / 5.0;
                let rad = if j.is_multiple_of(2) { outer } else { inner };
                std::array::from_fn(|i| c[i] + rad * ang.cos() * u[i] + rad * ang.sin() * v[i])
            })
            .collect();
        // First point is vertex 0, at angle pi/2: straight along v.
        assert!(distance(path.points[0], vertices[0]) < 1e-15);
        assert!(distance(path.points[0], std::array::from_fn(|i| c[i] + outer * v[i])) < 1e-15);
        // Arc-length positions of the vertices.
        let seg: Vec<f64> = (0..10)
            .map(|j| distance(vertices[j], vertices[(j + 1) % 10]))
            .collect();
        let total: f64 = seg.iter().sum();
        let mut cum = vec![0.0];
        for s in &seg {
            cum.push(cum.last().unwrap() + s);
        }
        let h = total / 400.0;
        let mut shorter = 0;
        for k in 0..400 {
            let (s0, s1) = (k as f64 * h, (k + 1) as f64 * h);
            let d = distance(path.points[k], path.points[(k + 1) % 400]);
            let vertex_inside = cum[1..10]
                .iter()
                .any(|&cv| cv > s0 + 1e-12 && cv < s1 - 1e-12);
            if vertex_inside {
                assert!(d < h, "{robot} {k}: chord {d} across a vertex");
                shorter += 1;
            } else {
                assert!((d - h).abs() < 1e-12, "{robot} {k}: {d} vs {h}");
            }
            // Every point lies on the polygon: on the segment holding its arc position.
            let j = (0..10).rev().find(|&j| cum[j] <= s0 + 1e-12).unwrap();
            let (a, b) = (vertices[j], vertices[(j + 1) % 10]);
            let t = (s0 - cum[j]) / seg[j];
            let want: Vec3 = std::array::from_fn(|i| a[i] + t * (b[i] - a[i]));
            assert!(distance(path.points[k], want) < 1e-14, "{robot} {k}");
        }
        // The ten sides are equal, so each gets 40 samples and every vertex is a sample.
        assert_eq!(shorter, 0);
        for (j, vert) in vertices.iter().enumerate() {
            assert!(
                distance(path.points[40 * j], *vert) < 1e-14,
                "{robot} vertex {j}"
            );
        }
    }
}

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

// ---------------------------------------------------------------- CSV

#[test]
fn csv_round_trip_is_exact() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("star.csv");
    let mut path = spec_path("real", Shape::Star).unwrap();
    path.points[1] = [-0.0, 1e-300, -123456.789e-20];
    path.points[2] = [0.1 + 0.2, f64::MIN_POSITIVE, 1.0 / 3.0];
    write_csv(&path, &file).unwrap();
    let back = read_csv(&file).unwrap();
    assert_eq!(back.name, "star");
    assert!(!back.closed);
    assert_eq!(back.points.len(), path.points.len());
    for (a, b) in back.points.iter().zip(&path.points) {
        for i in 0..3 {
            assert_eq!(a[i].to_bits(), b[i].to_bits(), "{a:?} vs {b:?}");
        }
    }
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    let mut nan = path.clone();
    nan.points[5][2] = f64::INFINITY;
    assert!(matches!(
        write_csv(&nan, &file),
        Err(EvalError::NonFinitePoint { index: 5, .. })
    ));
    // A failed write leaves the old file intact.
    assert_eq!(read_csv(&file).unwrap().points, back.points);
}

fn csv_error(text: &str) -> String {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("user.csv");
    std::fs::write(&file, text).unwrap();
    let err = read_csv(&file).unwrap_err();
    assert!(matches!(err, EvalError::Csv { .. }), "{err:?}");
    let msg = err.to_string();
    assert!(msg.contains("user.csv"), "{msg}");
    msg
}

#[test]
fn bad_csv_files_are_rejected_with_file_and_line() {
    let ok = "x,y,z\n0.1,0.2,0.3\n0.1,0.2,0.4\n";
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("good.csv");
    std::fs::write(&file, ok).unwrap();
    assert_eq!(
        read_csv(&file).unwrap().points,
        vec![[0.1, 0.2, 0.3], [0.1, 0.2, 0.4]]
    );

    let m = csv_error("x,y\n1,2\n");
    assert!(m.contains("line 1") && m.contains("x,y,z"), "{m}");
    let m = csv_error("z,y,x\n1,2,3\n");
    assert!(m.contains("line 1"), "{m}");
    let m = csv_error("x,y,z\n0.1,0.2,0.3\n0.1,nan,0.3\n");
    assert!(m.contains("line 3") && m.contains("`y`"), "{m}");
    let m = csv_error("x,y,z\n0.1,0.2,0.3\n0.1,0.2,inf\n");
    assert!(m.contains("line 3") && m.contains("finite"), "{m}");
    let m = csv_error("x,y,z\n0.1,,0.3\n");
    assert!(m.contains("line 2") && m.contains("missing"), "{m}");
    let m = csv_error("x,y,z\n0.1,0.2\n");
    assert!(m.contains("line 2") && m.contains("expected 3"), "{m}");
    let m = csv_error("x,y,z\n0.1,0.2,0.3,0.4\n");
    assert!(m.contains("line 2"), "{m}");
    let m = csv_error("x,y,z\n0.1,abc,0.3\n");
    assert!(m.contains("line 2") && m.contains("abc"), "{m}");
    let m = csv_error("x,y,z\n");
    assert!(m.contains("no points"), "{m}");
    let m = csv_error("");
    assert!(m.contains("x,y,z"), "{m}");
    let missing = read_csv(std::path::Path::new("/nonexistent/dir/p.csv")).unwrap_err();
    assert!(
        missing.to_string().contains("/nonexistent/dir/p.csv"),
        "{missing}"
    );
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(64))]
    #[test]
    fn csv_round_trips_any_finite_points(
        pts in proptest::collection::vec(proptest::array::uniform3(proptest::num::f64::NORMAL | proptest::num::f64::SUBNORMAL | proptest::num::f64::ZERO), 1..20)
    ) {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("p.csv");
        let path = Path { name: "p".into(), points: pts.clone(), closed: false };
        write_csv(&path, &file).unwrap();
        let back = read_csv(&file).unwrap();
        proptest::prop_assert_eq!(back.points.len(), pts.len());
        for (a, b) in back.points.iter().zip(&pts) {
            for i in 0..3 {
                proptest::prop_assert_eq!(a[i].to_bits(), b[i].to_bits());
            }
        }
    }
}

// ---------------------------------------------------------------- other arms

/// The desk arm of `robots/` (yaw, pitch, pitch; a closed form applies).
const YPP: &str = include_str!("../../../robots/desk-arm.toml");

const FOUR: &str = r#"
name = "four"
home = [0.2, 0.6, -0.9, -0.5]
base_rotation = [[0, 0, 1], [1, 0, 0], [0, 1, 0]]
tool = [0.03, 0.0, 0.0]

[[joint]]
a = 0.0
alpha = 1.5707963267948966
d = 0.10
offset = 0.0
min = -3.0
max = 3.0

[[joint]]
a = 0.20
alpha = 0.0
d = 0.0
offset = 0.0
min = -0.5
max = 2.5

[[joint]]
a = 0.16
alpha = 0.0
d = 0.0
offset = 0.0
sign = -1
min = -2.5
max = 0.5

[[joint]]
a = 0.08
alpha = 0.0
d = 0.0
offset = 0.0
min = -2.0
max = 2.0
"#;

#[test]
fn unfamiliar_arms_get_reachable_automatic_paths() {
    for text in [YPP, FOUR] {
        let robot = Robot::from_toml_str(text, "test.toml").unwrap();
        assert!(!matches_preset(&robot));
        let reach = robot.summed_reach();
        let centre = robot.fk(robot.home()).unwrap();
        for shape in Shape::ALL {
            let path = path_for(&robot, shape).unwrap();
            let label = format!("{} {shape}", robot.name());
            assert_eq!(path.points.len(), SPEC_POINTS, "{label}");
            assert!(path.closed && path.name == shape.name());
            // Around the home tool point, sized relative to the arm.
            let mean: Vec3 = std::array::from_fn(|i| {
                path.points.iter().map(|p| p[i]).sum::<f64>() / path.points.len() as f64
            });
            let size = path
                .points
                .iter()
                .map(|p| distance(*p, centre))
                .fold(0.0, f64::max);
            // The farthest point from the centre is the size (radius, major semi-axis, outer radius).
            let factor = size / (nik_eval::AUTO_SIZE_FRACTION * reach);
            assert!(
                nik_eval::AUTO_SHRINK
                    .iter()
                    .any(|f| (f - factor).abs() < 1e-9),
                "{label}: size {size} = {factor} x 12 % of reach"
            );
            if shape != Shape::Star {
                assert!(distance(mean, centre) < 1e-12, "{label}");
            }
            // Planar (points 0, 40, 80: vertices 0, 1, 2 of a star; 0, 1, 3 are
            // nearly collinear in a 0.382 star).
            let (a, b) = (
                sub(path.points[40], path.points[0]),
                sub(path.points[80], path.points[0]),
            );
            let n = [
                a[1] * b[2] - a[2] * b[1],
                a[2] * b[0] - a[0] * b[2],
                a[0] * b[1] - a[1] * b[0],
            ];
            let nn = dot(n, n).sqrt();
            for p in &path.points {
                let off = (dot(sub(*p, path.points[0]), n) / nn).abs();
                assert!(off < 1e-12, "{label}: {off} off the plane");
            }
            // DLS tracks it to < 1e-9 m inside the limits.
            let mut dls = Dls::new(&robot, DlsConfig::default());
            let t = track(&robot, &mut dls, &path).unwrap();
            assert!(t.errors_m.iter().all(|&e| e < 1e-9), "{label}");
            assert!(
                t.joints.iter().all(|q| robot.within_limits(q, 0.0)),
                "{label}"
            );
        }
    }
}

#[test]
fn dls_start_on_a_redundant_arm_is_exact_or_an_error() {
    let robot = Robot::from_toml_str(FOUR, "four.toml").unwrap();
    assert!(ClosedForm::new(&robot).is_err());
    // A point the arm reaches at known joints: the start reproduces it.
    let target = robot.fk(&[0.5, 1.0, -1.2, 0.3]).unwrap();
    let q0 = start_joints(&robot, target).unwrap();
    assert!(distance(robot.fk(&q0).unwrap(), target) < 1e-9);
    assert!(robot.within_limits(&q0, 0.0));
    // Beyond the summed reach: no start, and the error names the robot.
    let err = start_joints(&robot, [2.0, 0.0, 0.0]).unwrap_err();
    assert!(matches!(err, EvalError::StartUnreachable { .. }), "{err}");
    assert!(err.to_string().contains("four"), "{err}");
}

#[test]
fn the_yaw_pitch_pitch_arm_agrees_with_its_closed_form() {
    let robot = Robot::from_toml_str(YPP, "ypp.toml").unwrap();
    let mut cf = ClosedForm::new(&robot).unwrap();
    for shape in Shape::ALL {
        let path = path_for(&robot, shape).unwrap();
        let t = track(&robot, &mut cf, &path).unwrap();
        assert_eq!(t.failures, 0);
        assert!(t.errors_m.iter().all(|&e| e < 1e-10));
    }
}

#[test]
fn renamed_or_altered_presets_get_automatic_paths() {
    // Same geometry under another name: not the SPEC path.
    let mut spec = preset("sim").unwrap().to_spec().unwrap();
    spec.name = "sim-copy".into();
    let copy = Robot::from_spec(spec.clone(), "copy").unwrap();
    assert!(!matches_preset(&copy));
    assert_ne!(
        path_for(&copy, Shape::Circle).unwrap(),
        spec_path("sim", Shape::Circle).unwrap()
    );
    // Named "sim" but with a longer forearm: also derived.
    spec.name = "sim".into();
    spec.joint[2].a = 0.3;
    let longer = Robot::from_spec(spec, "longer").unwrap();
    assert!(!matches_preset(&longer));
    let p = path_for(&longer, Shape::Star).unwrap();
    assert_eq!(p, auto_path(&longer, Shape::Star).unwrap());
    assert!(check_reachable(&longer, &p).is_ok());
}

#[test]
fn an_arm_at_full_stretch_asks_for_a_csv_path() {
    // Home straight out: every shape around the tool point leaves the workspace.
    let text = YPP.replace("home = [0.0, 0.8, -1.2]", "home = [0.0, 0.8, 0.0]");
    let robot = Robot::from_toml_str(&text, "stretched.toml").unwrap();
    let err = path_for(&robot, Shape::Circle).unwrap_err();
    assert!(matches!(err, EvalError::NoAutoPath { .. }), "{err}");
    let msg = err.to_string();
    assert!(
        msg.contains("CSV") && msg.contains("desk-arm") && msg.contains("circle"),
        "{msg}"
    );
}
