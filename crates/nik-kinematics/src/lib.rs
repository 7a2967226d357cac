//! Kinematics of serial arms: the foundation every other nik crate builds
//! on.
//!
//! Two ways to describe an arm, one [`Robot`]:
//!
//! - A DH robot: revolute joints in standard (distal) Denavit–Hartenberg
//!   form behind a fixed base rotation ([`DhTable`]), loaded from a TOML
//!   robot file or taken from the built-in presets (`sim`, `real`; SPEC
//!   1). Its FK, positional Jacobian and limits run on the DH table
//!   directly (the numbers every dataset and model was made with).
//! - A chain robot: the general joint model [`Chain`] — fixed transforms
//!   (URDF `origin` xyz + rpy) and revolute, continuous or prismatic
//!   joints about any unit axis, with limits — read from URDF files
//!   ([`Robot::from_urdf_file`], [`Urdf`]: base and tip links chosen by
//!   name, fixed joints folded in, mimic joints refused). Every DH robot
//!   converts to one ([`Robot::to_chain`], equal to the DH path to 1e-12).
//!
//! Everything downstream (datasets, training, models, evaluation, ROS 2)
//! takes a [`Robot`] and never asks which kind it is, except where the
//! form itself matters: the closed form needs a DH table, and a robot
//! file is written only for DH robots (a model file stores either,
//! [`RobotFile`]).
//!
//! Both give the full tool pose ([`Pose`]: rotation + translation) and the
//! 6×n Jacobian through the [`Kinematics`] trait. Inverse kinematics is
//! behind one [`Solver`] trait: the exact [`ClosedForm`] solver (any
//! 3-joint arm whose first axis is perpendicular to two parallel ones,
//! which includes both presets), the [`Dls`] damped-least-squares position
//! solver (any DH chain), the pose solvers [`PoseDls`] (Levenberg–Marquardt
//! on the weighted 6-D error, limit-aware) and [`Global`] (seeded,
//! stratified restarts) for any [`Kinematics`]; the learned solver
//! implements the same trait elsewhere, and [`Cascade`] chains any primary
//! solver with stepping and a DLS last resort (what the arm runs).
//!
//! This crate must not depend on machine learning, plotting, ROS, or file
//! formats other than TOML and URDF (read with `roxmltree`, a small
//! dependency-free XML parser); it is pure f64 geometry, allocation-free
//! on the per-query paths. Its modules depend in one direction: `bounds`
//! and `trig` (sine and cosine, the same bits on every CPU) are leaves,
//! `lanes` (one number or four side by side) and `transform` build on
//! `trig`, `chain` on them (its batch FK runs four rows per vector), `urdf` on `chain`,
//! `robot` on `chain` and `urdf`, and the FK paths, solvers and presets on
//! `robot` and `chain`.

mod analytic;
mod bounds;
mod cascade;
mod chain;
mod dh;
mod dls;
mod error;
mod global;
mod kinematics;
mod lanes;
mod presets;
mod robot;
mod sanity;
mod solver;
#[doc(hidden)]
pub mod testing;
pub mod transform;
pub mod trig;
mod urdf;

pub use analytic::ClosedForm;
pub use bounds::{LIMIT_SLACK_RAD, MAX_ANGLE_RAD, MAX_LENGTH_M, MAX_POSITION_M};
pub use cascade::{
    CASCADE_MAX_ERROR_M, Cascade, FALLBACK_RESTARTS, MAX_STEPS, STEP_FRACTION, Stage,
};
pub use chain::{CONTINUOUS_LIMIT_RAD, Chain, ChainJoint, JointKind, MAX_FIXED_M, MAX_JOINTS};
pub use dls::{Dls, DlsConfig, PoseDls, PoseDlsConfig};
pub use error::{IkError, RobotError};
pub use global::{Global, GlobalConfig};
pub use kinematics::Kinematics;
pub use presets::{PRESETS, preset};
pub use robot::{
    ChainJointSpec, ChainSpec, DhTable, Joint, JointSpec, Robot, RobotFile, RobotSpec,
};
pub use solver::{PoseSolveInfo, Solution, SolveInfo, Solver, check_pose_query, check_query};
pub use transform::{Mat3, Pose};
pub use urdf::{BadAttribute, Urdf, UrdfError};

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
