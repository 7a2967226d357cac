//! Physical sanity of datasets and their files (issue 11): absurd eps,
//! header-only files, 1e308 rows, directory outputs, output sets.

use std::fs;

use nik_data::{
    DataError, DatasetConfig, MAX_EPS, Sampling, generate, load, read, write, write_into,
};
use nik_kinematics::preset;

/// The error and its sources, as `{:#}` would print them.
fn chain(e: &dyn std::error::Error) -> String {
    let mut s = e.to_string();
    let mut at = e.source();
    while let Some(x) = at {
        s.push_str(": ");
        s.push_str(&x.to_string());
        at = x.source();
    }
    s
}

fn small() -> nik_data::Dataset {
    let cfg = DatasetConfig {
        sampling: Sampling::Grid {
            points_per_joint: 3,
            samples: 1,
        },
        ..DatasetConfig::default()
    };
    generate(&preset("sim").unwrap(), &cfg).unwrap()
}

#[test]
fn dataset_eps_1e308_is_refused() {
    let sim = preset("sim").unwrap();
    for eps in [1e308, 7.0, -0.1, f64::NAN] {
        let cfg = DatasetConfig {
            eps,
            ..DatasetConfig::default()
        };
        let err = generate(&sim, &cfg).unwrap_err();
        assert!(
            matches!(err, DataError::Config { field: "eps", .. }),
            "{err}"
        );
        let msg = err.to_string();
        assert!(msg.contains("2π"), "{msg}");
        // The value is shown readably, not as 309 digits.
        assert!(msg.len() < 300, "{msg}");
    }
    let cfg = DatasetConfig {
        eps: MAX_EPS,
        sampling: Sampling::Random {
            targets: 3,
            samples: 1,
        },
        seed: 0,
    };
    generate(&sim, &cfg).unwrap();
}

#[test]
fn predict_on_a_header_only_file_fails_in_load() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("empty.csv");
    fs::write(&path, "x,y,z,q1_in,q2_in,q3_in,q1,q2,q3\n").unwrap();
    // The format reader accepts it (an empty table round-trips) ...
    assert_eq!(read(&path).unwrap().rows(), 0);
    // ... but data to use must have rows.
    let err = load(&path).unwrap_err();
    assert!(matches!(err, DataError::NoRows { .. }), "{err}");
    assert!(err.to_string().contains("empty.csv"), "{err}");
}

#[test]
fn rows_with_1e308_are_refused_in_load() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("far.csv");
    fs::write(
        &path,
        "x,y,z,q1_in,q2_in,q3_in,q1,q2,q3\n0.1,0.2,0,0,1,1,0,1,1\n1e308,0,0,0,1,1,0,1,1\n",
    )
    .unwrap();
    let err = load(&path).unwrap_err();
    assert!(
        matches!(&err, DataError::Implausible { row: 1, column, .. } if column == "x"),
        "{err}"
    );
    let msg = err.to_string();
    assert!(msg.contains("far.csv") && msg.contains("1e308"), "{msg}");
    fs::write(&path, "x,y,z,q1_in,q1\n0.1,0.2,0,0,1\n0.1,0.2,0,0,1e6\n").unwrap();
    let err = load(&path).unwrap_err();
    assert!(
        matches!(&err, DataError::Implausible { row: 1, column, .. } if column == "q1"),
        "{err}"
    );
    // A generated dataset passes.
    let ok = dir.path().join("ok.parquet");
    write(&small(), &ok).unwrap();
    assert_eq!(load(&ok).unwrap().rows(), 27);
}

#[test]
fn dataset_out_directory_says_directory_not_extension() {
    let dir = tempfile::tempdir().unwrap();
    let msg = chain(&write(&small(), dir.path()).unwrap_err());
    assert!(msg.contains("directory"), "{msg}");
    assert!(!msg.contains("extension"), "{msg}");
}

#[test]
fn columns_message_names_no_1_joint_dataset() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("xyz.csv");
    fs::write(&path, "x,y,z\n1,2,3\n").unwrap();
    let msg = read(&path).unwrap_err().to_string();
    assert!(!msg.contains("1-joint"), "{msg}");
    assert!(msg.contains("3 + 2n columns"), "{msg}");
}

#[cfg(unix)]
#[test]
fn dataset_out_fifo_is_refused_not_replaced() {
    let dir = tempfile::tempdir().unwrap();
    let fifo = dir.path().join("d.csv");
    assert!(
        std::process::Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .unwrap()
            .success()
    );
    let msg = chain(&write(&small(), &fifo).unwrap_err());
    assert!(msg.contains("FIFO"), "{msg}");
    use std::os::unix::fs::FileTypeExt;
    assert!(fs::symlink_metadata(&fifo).unwrap().file_type().is_fifo());
}

#[test]
fn write_into_waits_for_the_commit() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("d.parquet");
    let mut set = nik_fs::OutputSet::new();
    write_into(&mut set, &small(), &path).unwrap();
    assert!(!path.exists());
    set.commit().unwrap();
    assert_eq!(read(&path).unwrap().rows(), 27);
    // Dropped without a commit: nothing.
    let other = dir.path().join("e.csv");
    let mut set = nik_fs::OutputSet::new();
    write_into(&mut set, &small(), &other).unwrap();
    drop(set);
    assert!(!other.exists());
    let names: Vec<_> = fs::read_dir(dir.path()).unwrap().collect();
    assert_eq!(names.len(), 1);
}
