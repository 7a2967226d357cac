//! Shared test helpers: robots and seeded random queries.
#![allow(dead_code)]

use nik_infer::SplitMix64;
use nik_kinematics::{Robot, preset};

/// A 5-joint arm (odd input width 8, output width 5).
pub const FIVE_JOINT_TOML: &str = r#"
name = "five"
home = [0.0, 0.3, -0.4, 0.2, 0.0]

[[joint]]
a = 0.0
alpha = 1.5707963
d = 0.10
offset = 0.0
min = -2.5
max = 2.5

[[joint]]
a = 0.20
alpha = 0.0
d = 0.0
offset = 0.3
min = -1.5
max = 1.5

[[joint]]
a = 0.15
alpha = 0.0
d = 0.0
offset = 0.0
sign = -1
min = -2.0
max = 2.0

[[joint]]
a = 0.0
alpha = 1.5707963
d = 0.0
offset = 0.0
min = -1.8
max = 1.8

[[joint]]
a = 0.0
alpha = 0.0
d = 0.06
offset = 0.0
min = -3.0
max = 3.0
"#;

pub fn five_joint() -> Robot {
    Robot::from_toml_str(FIVE_JOINT_TOML, "five.toml").expect("test robot is valid")
}

pub fn robots() -> Vec<Robot> {
    vec![
        preset("sim").unwrap(),
        preset("real").unwrap(),
        five_joint(),
    ]
}

/// A query row: a point in a 1 m box (times `spread`) and joints within
/// their limits widened by 0.1 rad (times `spread`).
pub fn random_input(robot: &Robot, rng: &mut SplitMix64, spread: f64) -> Vec<f64> {
    let mut v: Vec<f64> = (0..3).map(|_| spread * rng.uniform(-0.5, 0.5)).collect();
    for (min, max) in robot.limits() {
        let mid = 0.5 * (min + max);
        let half = 0.5 * (max - min) + 0.1;
        v.push(mid + spread * rng.uniform(-half, half));
    }
    v
}

pub fn to_f32(v: &[f64]) -> Vec<f32> {
    v.iter().map(|&x| x as f32).collect()
}
