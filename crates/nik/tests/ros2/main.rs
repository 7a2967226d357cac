//! The ROS 2 node over real DDS, end to end.
//!
//! The network rule: every DDS process here runs inside a network
//! namespace that the test creates (`unshare --net`, only `lo`, brought
//! up with multicast inside) and that vanishes with it, and nik runs with
//! `--loopback-only`. Nothing is ever started in the host's namespace.
//!
//! Three kinds of test:
//! - nik against nik (mock arm + IK node + `nik ros2 target`/`draw`):
//!   needs only `unshare`;
//! - nik against an independent DDS implementation, Eclipse Cyclone DDS
//!   through its Python binding (`crates/nik/tests/ros2_peer/ros2_peer.py`),
//!   which checks every field of what nik sends;
//! - nik against a real ROS 2 client, rclpy over Fast DDS
//!   (`crates/nik/tests/ros2_peer/rclpy_peer.py`, the pip ROS wheels).
//!
//! Every test here needs a peer (namespace rights, Python packages), so
//! each is `#[ignore]` with the reason: a plain `cargo test` shows them as
//! ignored, never as passed. `scripts/test` installs the peers and runs
//! them with `--include-ignored`; run that way, a missing prerequisite is
//! a failure.
//!
//! They stay in the `nik` package although they test `nik-ros2`: they run
//! the `nik` binary, which only this package's tests can name
//! (`CARGO_BIN_EXE_nik`); `nik-ros2` cannot depend on `nik` (a cycle).

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::{Mutex, OnceLock};

#[path = "../common/mod.rs"]
mod common;
use common::{nik, nik_bin, repo_file};

mod nik_to_nik;
mod peers;
mod urdf_poses;

/// DDS tests run one at a time: they share two cores and the loopback.
fn serial() -> std::sync::MutexGuard<'static, ()> {
    static LOCK: Mutex<()> = Mutex::new(());
    LOCK.lock().unwrap_or_else(|e| e.into_inner())
}

/// An ignored test that was asked to run fails when its peer is missing.
fn need(ok: bool, why: &str) {
    assert!(ok, "cannot run: {why} (scripts/test installs the peers)");
}

fn need_netns() {
    need(netns_ok(), "`unshare --net` is not permitted here");
}

/// Whether this process may create a network namespace.
fn netns_ok() -> bool {
    Command::new("unshare")
        .args(["--net", "--", "true"])
        .status()
        .is_ok_and(|s| s.success())
}

fn python_imports(modules: &str) -> bool {
    Command::new("python3")
        .args(["-c", &format!("import {modules}")])
        .status()
        .is_ok_and(|s| s.success())
}

/// A model for the sim arm, trained once per test run (a few seconds).
fn model() -> PathBuf {
    static MODEL: OnceLock<(tempfile::TempDir, PathBuf)> = OnceLock::new();
    MODEL
        .get_or_init(|| {
            let dir = tempfile::tempdir().unwrap();
            let data = dir.path().join("d.parquet");
            let model = dir.path().join("m.nikm");
            let run = |args: &[&str]| {
                let out = Command::new(nik_bin())
                    .args(args)
                    .env("NIK_LOG", "warn")
                    .output()
                    .unwrap();
                assert!(
                    out.status.success(),
                    "{args:?}: {}",
                    String::from_utf8_lossy(&out.stderr)
                );
            };
            run(&[
                "dataset",
                "sim",
                "--grid",
                "20",
                "--samples",
                "5",
                "-q",
                "--out",
                data.to_str().unwrap(),
            ]);
            run(&[
                "train",
                "sim",
                "--epochs",
                "30",
                "-q",
                "--data",
                data.to_str().unwrap(),
                "--out",
                model.to_str().unwrap(),
            ]);
            (dir, model)
        })
        .1
        .clone()
}

/// Runs `script` (sh) inside a fresh network namespace with `lo` up;
/// `$NIK` and `$MODEL` are set. Returns (status ok, stdout+stderr).
fn in_netns(script: &str, work: &Path) -> (bool, String) {
    in_netns_with(script, work, &model())
}

/// [`in_netns`] with `$MODEL` set to `model`.
fn in_netns_with(script: &str, work: &Path, model: &Path) -> (bool, String) {
    let full = format!(
        "set -u\nip link set lo up || exit 90\nip link set lo multicast on || exit 90\ncd '{}'\n{script}",
        work.display()
    );
    let out = Command::new("timeout")
        .args([
            "-s",
            "KILL",
            "240",
            "unshare",
            "--net",
            "--fork",
            "--kill-child",
            "--",
            "sh",
            "-c",
            &full,
        ])
        .env("NIK", nik_bin())
        .env("MODEL", model)
        .env("NIK_LOG", "info,rustdds=off,ros2_client=error")
        .output()
        .unwrap();
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    (out.status.success(), text)
}

/// Parses the mock arm's `tool at (x, y, z)` lines.
fn reached_points(log: &str) -> Vec<[f64; 3]> {
    log.lines()
        .filter_map(|l| l.split("tool at (").nth(1))
        .map(|rest| {
            let inner = rest.trim_end_matches(')');
            let v: Vec<f64> = inner
                .split(',')
                .map(|s| s.trim().parse().unwrap())
                .collect();
            [v[0], v[1], v[2]]
        })
        .collect()
}

/// A file the script left in the work directory ("" if none).
fn read(work: &Path, name: &str) -> String {
    std::fs::read_to_string(work.join(name)).unwrap_or_default()
}

/// The IK node's per-target log lines (`target (x, y, z) -> joints ...`).
fn solved_lines(ik_log: &str) -> Vec<&str> {
    ik_log
        .lines()
        .filter(|l| l.contains("target (") && l.contains("-> joints"))
        .collect()
}
