//! Helpers shared by the CLI test binaries.
//!
//! Each test binary compiles this module and uses a subset of it.
#![allow(dead_code)]

use std::path::{Path, PathBuf};

use assert_cmd::Command;
use serde_json::Value;

/// The `nik` binary under test, logging warnings only.
pub fn nik() -> Command {
    let mut cmd = Command::cargo_bin("nik").unwrap();
    cmd.env("NIK_LOG", "warn");
    cmd
}

/// The path of the `nik` binary, for tests that spawn it themselves.
pub fn nik_bin() -> PathBuf {
    PathBuf::from(env!("CARGO_BIN_EXE_nik"))
}

/// A file of the repository (`robots/desk-arm.toml`), absolute.
pub fn repo_file(rel: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(rel)
        .canonicalize()
        .unwrap_or_else(|e| panic!("{rel}: {e}"))
        .display()
        .to_string()
}

/// The stdout of a command that must succeed.
pub fn stdout_of(cmd: &mut Command) -> String {
    let out = cmd.assert().success().get_output().stdout.clone();
    String::from_utf8(out).unwrap()
}

/// The one JSON value a command that must succeed prints.
pub fn json_of(cmd: &mut Command) -> Value {
    let out = cmd.assert().success().get_output().stdout.clone();
    serde_json::from_slice(&out)
        .unwrap_or_else(|e| panic!("not JSON ({e}): {}", String::from_utf8_lossy(&out)))
}

/// JSON objects, one per non-empty line (`eval --json`).
pub fn json_lines(text: &str) -> Vec<Value> {
    text.lines()
        .filter(|l| !l.trim().is_empty())
        .map(|l| serde_json::from_str(l).unwrap_or_else(|e| panic!("not JSON ({e}): {l}")))
        .collect()
}

/// The JSON lines a command that must succeed prints.
pub fn json_lines_of(cmd: &mut Command) -> Vec<Value> {
    json_lines(&stdout_of(cmd))
}

/// A named pipe at `path`: an output nik must refuse to replace.
pub fn mkfifo(path: &Path) {
    let ok = std::process::Command::new("mkfifo")
        .arg(path)
        .status()
        .unwrap();
    assert!(ok.success(), "mkfifo {}", path.display());
}

/// A JSON array of numbers.
pub fn vec_of(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap_or_else(|| panic!("not an array: {v}"))
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

/// Numbers as one comma-separated command-line value, every digit kept.
pub fn csv(v: &[f64]) -> String {
    v.iter()
        .map(|x| format!("{x:.17}"))
        .collect::<Vec<_>>()
        .join(",")
}

/// `nik fk ROBOT q… --json`: (position, orientation quaternion).
pub fn fk_pose(robot: &str, q: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let mut cmd = nik();
    cmd.args(["fk", robot, "--json", "--"]);
    cmd.args(q.iter().map(|v| format!("{v:.17}")));
    let v = json_of(&mut cmd);
    (vec_of(&v["position"]), vec_of(&v["orientation"]))
}

/// A small sim dataset and a model trained on it, once per test binary.
pub fn trained() -> &'static (tempfile::TempDir, std::path::PathBuf, std::path::PathBuf) {
    static T: std::sync::OnceLock<(tempfile::TempDir, std::path::PathBuf, std::path::PathBuf)> =
        std::sync::OnceLock::new();
    T.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap();
        let data = dir.path().join("d.parquet");
        let model = dir.path().join("m.nikm");
        nik()
            .args(["dataset", "sim", "--grid", "8", "--samples", "2", "--out"])
            .arg(&data)
            .assert()
            .success();
        nik()
            .args([
                "train", "sim", "--epochs", "5", "--hidden", "32,32", "-q", "--data",
            ])
            .arg(&data)
            .arg("--out")
            .arg(&model)
            .assert()
            .success();
        (dir, data, model)
    })
}

/// The rotation angle between unit quaternions `a` and `b`, rad:
/// `4 atan2(|a - b|, |a + b|)` with `b` in `a`'s hemisphere, exact to
/// rounding at small angles (`2 acos |a . b|` cannot tell apart angles
/// below about 3e-8 rad).
pub fn angle_between(a: &[f64], b: &[f64]) -> f64 {
    let dot: f64 = a.iter().zip(b).map(|(x, y)| x * y).sum();
    let s = if dot < 0.0 { -1.0 } else { 1.0 };
    let norm = |sign: f64| {
        a.iter()
            .zip(b)
            .map(|(x, y)| (x + sign * s * y).powi(2))
            .sum::<f64>()
            .sqrt()
    };
    4.0 * norm(-1.0).atan2(norm(1.0))
}

/// Copies the folder `from` to `to`, recursively.
pub fn copy_tree(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for entry in std::fs::read_dir(from).unwrap() {
        let entry = entry.unwrap();
        if entry.file_type().unwrap().is_dir() {
            copy_tree(&entry.path(), &to.join(entry.file_name()));
        } else {
            std::fs::copy(entry.path(), to.join(entry.file_name())).unwrap();
        }
    }
}
