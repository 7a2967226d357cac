//! Issue 11's and issue 22's findings through the `nik` command: no user
//! file lost or damaged, no absurd input accepted, no misleading message,
//! no answer called solved that misses. Each test is named after its
//! finding.
//!
//! The tests are grouped by kind of finding in the submodules, each list
//! reading as the checklist; this file holds the shared helpers.

use std::fs;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use nik_infer::{Activation, ColdStartMeta, OutputMode, SolverKind, Target};
use nik_kinematics::{Pose, Robot, distance, transform::angle_between};
use predicates::prelude::*;
use serde_json::Value;

#[path = "../common/mod.rs"]
mod common;
use common::{json_of, mkfifo, nik, repo_file};

mod absurd_input;
mod data_loss;
mod messages;
mod round_two;

fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

/// A small sim model (grid 6, two epochs), trained once per test process.
fn sim_model() -> &'static Path {
    static MODEL: OnceLock<PathBuf> = OnceLock::new();
    MODEL.get_or_init(|| {
        let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
            .join(format!("hardening-{}", std::process::id()));
        fs::create_dir_all(&dir).unwrap();
        let data = dir.join("small.parquet");
        nik()
            .args(["dataset", "sim", "--grid", "6", "--samples", "2", "--out"])
            .arg(&data)
            .assert()
            .success();
        let model = dir.join("small.nikm");
        nik()
            .args(["train", "sim", "--epochs", "2", "--data"])
            .arg(&data)
            .arg("--out")
            .arg(&model)
            .assert()
            .success();
        model
    })
}

/// A small sim dataset in `dir`.
fn small_data(dir: &Path, name: &str) -> PathBuf {
    let data = dir.join(name);
    nik()
        .args(["dataset", "sim", "--grid", "5", "--samples", "1", "--out"])
        .arg(&data)
        .assert()
        .success();
    data
}
