//! URDF robots on the command line: every command that takes a ROBOT takes
//! a `.urdf` file (with `--base` / `--tip`). FK is checked against the
//! URDF's transforms composed by hand, DH robots round-trip through
//! `robot show --urdf`, every IK answer is checked by a second `nik fk`, a
//! 6-joint arm runs dataset, training, IK with its model and evaluation,
//! and bad input fails with an empty stdout and a message that says why.

use std::path::Path;

use predicates::prelude::*;
use serde_json::Value;

#[path = "../common/mod.rs"]
mod common;
use common::{angle_between, csv, fk_pose as fk, json_of, nik, repo_file, stdout_of, vec_of};

mod by_hand;
mod fk_ik;
mod issue22;
mod pipeline;
mod refusals;

type M3 = [[f64; 3]; 3];

fn six_axis() -> String {
    repo_file("robots/six-axis.urdf")
}
