//! Issue 11's findings of data loss and damage: outputs that are FIFOs,
//! symlinks or the input, and partial results after a failed step.

use super::*;

// ---------------------------------------------------------------------
// Data loss and damage

#[cfg(unix)]
#[test]
fn out_that_is_a_fifo_is_refused_not_replaced() {
    use std::os::unix::fs::FileTypeExt;
    let dir = tempfile::tempdir().unwrap();
    let fifo = dir.path().join("out.onnx");
    mkfifo(&fifo);
    nik()
        .args(["model", "export"])
        .arg(sim_model())
        .arg("--onnx")
        .arg(&fifo)
        .assert()
        .failure()
        .stderr(predicate::str::contains("FIFO").and(predicate::str::contains("out.onnx")));
    let csv = dir.path().join("d.csv");
    mkfifo(&csv);
    nik()
        .args(["dataset", "sim", "--grid", "3", "--out"])
        .arg(&csv)
        .assert()
        .failure()
        .stderr(predicate::str::contains("FIFO"));
    nik()
        .args(["path", "sim", "circle", "--out"])
        .arg(&csv)
        .assert()
        .failure()
        .stderr(predicate::str::contains("FIFO"));
    for p in [&fifo, &csv] {
        assert!(fs::symlink_metadata(p).unwrap().file_type().is_fifo());
    }
    assert_eq!(names(dir.path()), ["d.csv", "out.onnx"]);
}

#[cfg(unix)]
#[test]
fn out_that_is_a_symlink_replaces_its_target_and_stays_a_link() {
    let dir = tempfile::tempdir().unwrap();
    let real = dir.path().join("v1.csv");
    fs::write(&real, "old").unwrap();
    let link = dir.path().join("latest.csv");
    std::os::unix::fs::symlink(&real, &link).unwrap();
    nik()
        .args(["path", "sim", "star", "--out"])
        .arg(&link)
        .assert()
        .success();
    assert!(
        fs::symlink_metadata(&link)
            .unwrap()
            .file_type()
            .is_symlink()
    );
    assert!(fs::read_to_string(&real).unwrap().starts_with("x,y,z\n"));
    // A dangling link is refused: nik creates no file the user did not name.
    let dangling = dir.path().join("dangling.csv");
    std::os::unix::fs::symlink(dir.path().join("nowhere.csv"), &dangling).unwrap();
    nik()
        .args(["path", "sim", "star", "--out"])
        .arg(&dangling)
        .assert()
        .failure()
        .stderr(predicate::str::contains("does not exist"));
    assert!(!dir.path().join("nowhere.csv").exists());
}

#[test]
fn train_out_equal_to_data_is_refused_and_the_data_kept() {
    let dir = tempfile::tempdir().unwrap();
    let data = small_data(dir.path(), "X.csv");
    let before = fs::read(&data).unwrap();
    nik()
        .args(["train", "sim", "--epochs", "1", "--data"])
        .arg(&data)
        .arg("--out")
        .arg(&data)
        .assert()
        .failure()
        .stderr(predicate::str::contains("it is the input"));
    // The data as a companion of the model (`m-history.csv`) is refused too.
    let companion = small_data(dir.path(), "m-history.csv");
    nik()
        .args(["train", "sim", "--epochs", "1", "--data"])
        .arg(&companion)
        .arg("--out")
        .arg(dir.path().join("m.nikm"))
        .assert()
        .failure()
        .stderr(predicate::str::contains("it is the input"));
    assert_eq!(fs::read(&data).unwrap(), before);
    assert_eq!(names(dir.path()), ["X.csv", "m-history.csv"]);
}

#[test]
fn train_leaves_no_model_when_a_later_output_fails() {
    let dir = tempfile::tempdir().unwrap();
    let data = small_data(dir.path(), "d.parquet");
    // The training picture cannot be written: a directory has its name.
    fs::create_dir(dir.path().join("m-training.png")).unwrap();
    nik()
        .args(["train", "sim", "--epochs", "1", "--data"])
        .arg(&data)
        .arg("--out")
        .arg(dir.path().join("m.nikm"))
        .assert()
        .failure()
        .stderr(predicate::str::contains("m-training.png"));
    assert_eq!(names(dir.path()), ["d.parquet", "m-training.png"]);
}

#[test]
fn eval_out_leaves_nothing_when_a_later_picture_fails() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("eval");
    fs::create_dir(&out).unwrap();
    // The last picture of the circle cannot be written.
    fs::create_dir(out.join("error-circle.svg")).unwrap();
    nik()
        .args([
            "eval", "sim", "--path", "circle", "--solver", "analytic", "--out",
        ])
        .arg(&out)
        .assert()
        .failure()
        .stderr(predicate::str::contains("error-circle.svg"));
    assert_eq!(names(&out), ["error-circle.svg"]);
    // A folder eval created is gone again after a failure.
    let fresh = dir.path().join("fresh/deeper");
    nik()
        .args([
            "eval", "sim", "--path", "circle", "--solver", "net", "--out",
        ])
        .arg(&fresh)
        .assert()
        .failure();
    assert_eq!(names(dir.path()), ["eval"]);
}

#[test]
fn eval_out_writes_every_picture_and_metrics() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("eval");
    nik()
        .args([
            "eval",
            "sim",
            "--path",
            "star",
            "--solver",
            "analytic,dls",
            "--out",
        ])
        .arg(&out)
        .assert()
        .success();
    assert_eq!(
        names(&out),
        [
            "error-star.png",
            "error-star.svg",
            "joints-star-analytic.csv",
            "joints-star-dls.csv",
            "metrics.json",
            "track-star-analytic.png",
            "track-star-analytic.svg",
            "track-star-dls.png",
            "track-star-dls.svg",
            "view.html",
        ]
    );
}

#[test]
fn demo_leaves_no_partial_results_when_a_step_fails() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("demo");
    fs::create_dir(&out).unwrap();
    // The very last output, the report, cannot be written.
    fs::create_dir(out.join("report.md")).unwrap();
    nik()
        .args(["demo", "--grid", "5", "--epochs", "1", "--out"])
        .arg(&out)
        .assert()
        .failure()
        .stderr(predicate::str::contains("report.md"));
    assert_eq!(names(&out), ["report.md"]);
}
