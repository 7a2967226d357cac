pub mod check;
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
pub mod view;

pub use crate::args::load_robot;

/// Prints one JSON object on stdout.
pub fn print_json(value: &serde_json::Value) {
    println!("{value}");
}
#[cfg(test)]
mod same_solver;
