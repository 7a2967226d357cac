//! Kinematics of serial revolute arms: the foundation every other nik crate
//! builds on.
//!
//! A [`Robot`] is a chain of revolute joints in standard (distal)
//! Denavit–Hartenberg form behind a fixed base rotation, loaded from a TOML
//! robot file or taken from the built-in presets (`sim`, `real`; SPEC 1).
//! It answers forward kinematics, the positional Jacobian and joint-limit
//! questions. Inverse kinematics is behind one [`Solver`] trait, implemented
//! here by the exact [`ClosedForm`] solver (any 3-joint arm whose first axis is
//! perpendicular to two parallel ones, which includes both presets) and the
//! [`Dls`] damped-least-squares solver (any chain); the learned solver
//! implements the same trait elsewhere, and [`Cascade`] chains any primary
//! solver with stepping and a DLS last resort (what the arm runs).
//!
//! This crate must not depend on machine learning, plotting, file formats
//! other than TOML, or ROS: it is pure f64 geometry, allocation-free on the
//! per-query paths. Its modules depend in one direction: `bounds` is a
//! leaf, `robot` builds on it, the FK paths (`dh`), solvers and presets on
//! `robot`.

mod analytic;
mod bounds;
mod cascade;
mod chain;
mod dh;
mod dls;
mod error;
mod presets;
mod robot;
mod sanity;
mod solver;

pub use analytic::ClosedForm;
pub use bounds::{LIMIT_SLACK_RAD, MAX_ANGLE_RAD, MAX_LENGTH_M, MAX_POSITION_M};
pub use cascade::{
    CASCADE_MAX_ERROR_M, Cascade, FALLBACK_RESTARTS, MAX_STEPS, STEP_FRACTION, Stage,
};
pub use chain::MAX_JOINTS;
pub use dls::{Dls, DlsConfig};
pub use error::{IkError, RobotError};
pub use presets::{PRESETS, preset};
pub use robot::{Joint, JointSpec, Robot, RobotSpec};
pub use solver::{Solution, SolveInfo, Solver, check_query};

/// A point or vector in world coordinates, metres.
pub type Vec3 = [f64; 3];

/// Euclidean distance between two points.
pub fn distance(a: Vec3, b: Vec3) -> f64 {
    let d = [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
    (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt()
}

/// Wraps an angle into `(-pi, pi]`.
pub fn wrap_angle(a: f64) -> f64 {
    let tau = std::f64::consts::TAU;
    let mut w = a.rem_euclid(tau);
    if w > std::f64::consts::PI {
        w -= tau;
    }
    w
}
