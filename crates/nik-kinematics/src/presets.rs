//! The two built-in arms of SPEC 1, in the DH form of SPEC 1.3.

use std::f64::consts::{FRAC_PI_2, PI};

use std::path::Path;

use crate::error::RobotError;
use crate::robot::{JointSpec, Robot, RobotSpec};

/// Names of the built-in robots.
pub const PRESETS: &[&str] = &["sim", "real"];

fn deg(v: f64) -> f64 {
    v.to_radians()
}

fn joint(a: f64, alpha: f64, d: f64, offset: f64, sign: i64, min: f64, max: f64) -> JointSpec {
    JointSpec {
        a,
        alpha,
        d,
        offset,
        sign: Some(sign),
        min: deg(min),
        max: deg(max),
    }
}

/// The spec of a built-in robot.
pub fn preset_spec(name: &str) -> Option<RobotSpec> {
    let names = Some(vec!["joint1".into(), "joint2".into(), "joint3".into()]);
    match name {
        // SPEC 1.1: first joint about world x, second joint reversed.
        "sim" => Some(RobotSpec {
            name: "sim".into(),
            joint_names: names,
            home: vec![deg(0.0), deg(90.0), deg(90.0)],
            base_rotation: Some([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]]),
            tool: Some([0.0; 3]),
            joint: vec![
                joint(0.0, FRAC_PI_2, 0.0, 0.0, 1, -90.0, 90.0),
                joint(0.25, 0.0, 0.0, FRAC_PI_2, 1, 0.0, 180.0),
                joint(0.20, 0.0, 0.0, PI, -1, 20.0, 170.0),
            ],
        }),
        // SPEC 1.2: the hobby-servo hardware arm.
        "real" => Some(RobotSpec {
            name: "real".into(),
            joint_names: names,
            home: vec![deg(-45.0), deg(0.0), deg(45.0)],
            base_rotation: Some([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]),
            tool: Some([0.0; 3]),
            joint: vec![
                joint(0.0, FRAC_PI_2, 0.0, PI, 1, -90.0, 90.0),
                joint(0.16, 0.0, 0.08, 0.0, 1, -90.0, 90.0),
                joint(0.14, 0.0, 0.0, 0.0, 1, -90.0, 90.0),
            ],
        }),
        _ => None,
    }
}

/// A built-in robot by name.
pub fn preset(name: &str) -> Option<Robot> {
    preset_spec(name)
        .map(|spec| Robot::from_spec(spec, &format!("<preset {name}>")).expect("presets are valid"))
}

// Here rather than in `robot` so that `robot` does not depend on the presets.
impl Robot {
    /// A preset name or the path of a robot file.
    pub fn load(name_or_path: &str) -> Result<Robot, RobotError> {
        if let Some(robot) = preset(name_or_path) {
            return Ok(robot);
        }
        let path = Path::new(name_or_path);
        if path.exists() {
            return Robot::from_file(path);
        }
        Err(RobotError::Unknown {
            name: name_or_path.to_string(),
            presets: PRESETS.join(", "),
        })
    }
}
