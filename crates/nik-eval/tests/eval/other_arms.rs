//! Other arms: a redundant arm, the desk arm's closed form, renamed presets
//! and an arm at full stretch.

use super::*;

// ---------------------------------------------------------------- other arms

/// The desk arm of `robots/` (yaw, pitch, pitch; a closed form applies).
const YPP: &str = include_str!("../../../../robots/desk-arm.toml");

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
