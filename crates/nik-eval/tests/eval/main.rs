//! Behaviour of the evaluation crate against independent oracles: hand
//! computed metrics, the SPEC 4 definitions, the closed-form solver and
//! round trips.
//!
//! One oracle per metric and solver, grouped by topic in the submodules,
//! so that every SPEC 4 definition is checked in this one test binary.

use std::f64::consts::{FRAC_PI_2, PI, TAU};

use nik_eval::{
    EvalError, Metrics, Path, SPEC_POINTS, Shape, Tracking, U3, V3, auto_path, check_reachable,
    matches_preset, metrics, path_for, read_csv, spec_path, start_joints, table, track, write_csv,
    write_metrics_json,
};
use nik_kinematics::{
    ClosedForm, Dls, DlsConfig, IkError, Robot, SolveInfo, Solver, Vec3, distance, preset,
};

mod csv_files;
mod hand_metrics;
mod other_arms;
mod spec_paths;
mod tracking;

fn dot(a: Vec3, b: Vec3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn sub(a: Vec3, b: Vec3) -> Vec3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
