pub mod dataset;
pub mod demo;
pub mod eval;
pub mod kin;
pub mod model;
pub mod plot;
pub mod robot;
pub mod ros2;
pub mod search;
pub mod train;

use anyhow::{Context, Result};
use nik_kinematics::Robot;

/// Loads a preset or robot file, with the argument in the error.
pub fn load_robot(name_or_path: &str) -> Result<Robot> {
    Robot::load(name_or_path).with_context(|| format!("cannot load robot `{name_or_path}`"))
}

/// Prints one JSON object on stdout.
pub fn print_json(value: &serde_json::Value) {
    println!("{value}");
}
