//! Issue 11's findings of messages that mislead.

use super::*;

// ---------------------------------------------------------------------
// Messages that mislead

fn five_joint_arm(dir: &Path) -> PathBuf {
    let mut text = String::from("name = \"five\"\nhome = [0.0, 0.0, 0.0, 0.0, 0.0]\n");
    for _ in 0..5 {
        text.push_str(
            "[[joint]]\na = 0.1\nalpha = 1.5707963267948966\nd = 0.0\noffset = 0.0\nmin = -1.0\nmax = 1.0\n",
        );
    }
    let file = dir.join("five.toml");
    fs::write(&file, text).unwrap();
    file
}

#[test]
fn plot_workspace_of_a_5_joint_arm_refuses_with_the_figure_and_offers_random() {
    let dir = tempfile::tempdir().unwrap();
    let arm = five_joint_arm(dir.path());
    let out = dir.path().join("pictures");
    nik()
        .args(["plot", "workspace"])
        .arg(&arm)
        .arg("--out")
        .arg(&out)
        .assert()
        .failure()
        .stderr(
            predicate::str::contains("24300000 points")
                .and(predicate::str::contains("GiB"))
                .and(predicate::str::contains("--random")),
        );
    assert!(!out.exists());
    // The offered sampling exists and works.
    nik()
        .args(["plot", "workspace"])
        .arg(&arm)
        .args(["--random", "5000", "--out"])
        .arg(&out)
        .assert()
        .success();
    assert_eq!(names(&out), ["workspace.png", "workspace.svg"]);
}

#[test]
fn predict_names_no_1_joint_dataset() {
    let dir = tempfile::tempdir().unwrap();
    let xyz = dir.path().join("xyz.csv");
    fs::write(&xyz, "x,y,z\n0.1,0.2,0.0\n").unwrap();
    nik()
        .arg("predict")
        .arg(sim_model())
        .arg("--data")
        .arg(&xyz)
        .arg("--out")
        .arg(dir.path().join("p.csv"))
        .assert()
        .failure()
        .stderr(
            predicate::str::contains("1-joint")
                .not()
                .and(predicate::str::contains("3 + 2n")),
        );
}

#[test]
fn dataset_out_directory_says_directory_not_extension() {
    let dir = tempfile::tempdir().unwrap();
    nik()
        .args(["dataset", "sim", "--grid", "3", "--out"])
        .arg(dir.path())
        .assert()
        .failure()
        .stderr(
            predicate::str::contains("is a directory")
                .and(predicate::str::contains("extension").not()),
        );
    assert!(names(dir.path()).is_empty());
}

/// Found by the long CLI fuzz run: SGD under the one-cycle peak diverged to
/// NaN and the command still wrote the (348 rad) model and exited 0. (nik's
/// protocol now clips SGD's gradient, so the divergence is provoked under
/// the seed's protocol, unclipped, with a learning rate far too large.)
#[test]
fn a_training_that_diverges_fails_and_writes_no_model() {
    let dir = tempfile::tempdir().unwrap();
    // Two rows per grid point: the data this divergence was found on.
    let data = dir.path().join("d.parquet");
    nik()
        .args(["dataset", "sim", "--grid", "5", "--samples", "2", "--out"])
        .arg(&data)
        .assert()
        .success();
    let model = dir.path().join("out.nikm");
    nik()
        .args([
            "train",
            "sim",
            "--epochs",
            "2",
            "--hidden=8",
            "--batch",
            "64",
        ])
        .args([
            "--optimizer",
            "sgd",
            "--protocol",
            "seed",
            "--lr",
            "1000",
            "--data",
        ])
        .arg(&data)
        .arg("--out")
        .arg(&model)
        .assert()
        .failure()
        .stderr(predicates::str::contains("diverged"));
    assert!(!model.exists());
    assert!(!dir.path().join("out-history.csv").exists());
}

/// Found by the long CLI fuzz run of 2026-12-15: the CPU engine sized its
/// buffers by `--batch`, so `--batch 1000000000` aborted on a 12 GB
/// allocation. A batch beyond the training rows is one batch of all of
/// them.
#[test]
fn a_batch_larger_than_the_data_is_one_batch_not_an_abort() {
    let dir = tempfile::tempdir().unwrap();
    let data = small_data(dir.path(), "d.parquet");
    let model = dir.path().join("out.nikm");
    nik()
        .args(["train", "sim", "--epochs", "2", "--hidden=8"])
        .args(["--batch", "1000000000", "--data"])
        .arg(&data)
        .arg("--out")
        .arg(&model)
        .assert()
        .success();
    let show = nik()
        .args(["model", "show", "--json"])
        .arg(&model)
        .output()
        .unwrap();
    let meta: Value = serde_json::from_slice(&show.stdout).unwrap();
    assert_eq!(meta["metrics"]["epochs_run"], 2, "{meta}");
    assert_eq!(meta["training"]["batch"], 1_000_000_000u64, "{meta}");
}
