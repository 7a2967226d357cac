//! Fuzz: mutated dataset files (CSV text and Parquet bytes, plus Parquet
//! tables with hostile columns and values) fed to `nik_data::read` and
//! `nik_data::load`. No panic; a refusal carries a message naming the file;
//! a dataset that reads has only finite values, and one that loads has
//! rows whose FK error is finite too (no 1e308 that turns into inf).

#[path = "../../nik-kinematics/tests/fuzz_common/mod.rs"]
mod fuzz_common;

use std::path::Path;
use std::sync::OnceLock;

use fuzz_common::{apply, config, mutations, text_mutations};
use nik_data::{Dataset, DatasetConfig, Sampling, column_names, generate};
use proptest::prelude::*;

/// The seed files' bytes: (csv, parquet) of a small sim dataset.
fn seeds() -> &'static (Vec<u8>, Vec<u8>) {
    static SEEDS: OnceLock<(Vec<u8>, Vec<u8>)> = OnceLock::new();
    SEEDS.get_or_init(|| {
        let robot = nik_kinematics::preset("sim").unwrap();
        let data = generate(
            &robot,
            &DatasetConfig {
                sampling: Sampling::Grid {
                    points_per_joint: 3,
                    samples: 2,
                },
                eps: 0.2,
                seed: 1,
            },
        )
        .unwrap();
        let dir = tempfile::tempdir().unwrap();
        let (c, p) = (dir.path().join("s.csv"), dir.path().join("s.parquet"));
        nik_data::write(&data, &c).unwrap();
        nik_data::write(&data, &p).unwrap();
        (std::fs::read(c).unwrap(), std::fs::read(p).unwrap())
    })
}

fn check_read(path: &Path, what: &str) -> Result<(), TestCaseError> {
    let name = path.file_name().unwrap().to_string_lossy().into_owned();
    match nik_data::read(path) {
        Err(e) => {
            let msg = e.to_string();
            prop_assert!(!msg.trim().is_empty(), "{what}: empty message");
            prop_assert!(
                msg.contains(&name),
                "{what}: `{msg}` does not name the file"
            );
        }
        Ok(d) => check_values(&d, what)?,
    }
    match nik_data::load(path) {
        Err(e) => {
            let msg = e.to_string();
            prop_assert!(
                msg.contains(&name),
                "{what}: load: `{msg}` does not name the file"
            );
        }
        Ok(d) => {
            check_values(&d, what)?;
            prop_assert!(d.rows() > 0, "{what}: load accepted a dataset without rows");
            // Used as data: FK of the targets against the positions.
            if d.dof() == 3 {
                let robot = nik_kinematics::preset("sim").unwrap();
                for i in 0..d.rows() {
                    let p = robot.fk(d.targets(i)).unwrap();
                    let r = d.row(i);
                    let err = nik_kinematics::distance(p, [r[0], r[1], r[2]]);
                    prop_assert!(err.is_finite(), "{what}: row {i} {r:?}: FK error {err}");
                }
            }
        }
    }
    Ok(())
}

fn check_values(d: &Dataset, what: &str) -> Result<(), TestCaseError> {
    prop_assert_eq!(d.values().len(), d.rows() * d.width(), "{}: shape", what);
    prop_assert_eq!(d.column_names(), column_names(d.dof()), "{}: columns", what);
    if let Some((i, v)) = d.values().iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(TestCaseError::fail(format!(
            "{what}: value {i} is {v} in an accepted dataset"
        )));
    }
    Ok(())
}

fn write_and_check(bytes: &[u8], ext: &str) -> Result<(), TestCaseError> {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join(format!("fuzz.{ext}"));
    std::fs::write(&path, bytes).unwrap();
    check_read(
        &path,
        &format!(
            "{ext} {:?}",
            String::from_utf8_lossy(&bytes[..bytes.len().min(400)])
        ),
    )
}

/// A column name: a right one, a near miss or garbage.
fn column() -> impl Strategy<Value = String> {
    prop_oneof![
        prop::sample::select(column_names(3)),
        prop::sample::select(vec![
            "q4".to_string(),
            "q0_in".into(),
            "X".into(),
            "".into(),
            "x ".into(),
            "q1_in\u{0}".into(),
            "w".into(),
        ]),
    ]
}

fn value() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => -3.0..3.0f64,
        1 => prop::sample::select(vec![
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            1e308,
            -1e308,
            f64::MAX,
            f64::MIN_POSITIVE,
            5e-324,
            -0.0,
            1e9,
            1e5,
        ]),
    ]
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn mutated_csv_datasets_are_refused_or_finite(muts in mutations()) {
        write_and_check(&apply(&seeds().0, &muts), "csv")?;
    }

    #[test]
    fn csv_datasets_with_hostile_numbers_are_refused_or_finite(muts in text_mutations()) {
        write_and_check(&apply(&seeds().0, &muts), "csv")?;
    }

    #[test]
    fn mutated_parquet_bytes_are_refused_or_finite(muts in mutations()) {
        write_and_check(&apply(&seeds().1, &muts), "parquet")?;
    }

    #[test]
    fn parquet_tables_with_hostile_columns_and_values_are_refused_or_finite(
        names in prop::collection::vec(column(), 1..12),
        rows in 0..6usize,
        seed_values in prop::collection::vec(value(), 0..72),
    ) {
        let width = names.len();
        let values: Vec<f64> = (0..rows * width)
            .map(|i| seed_values.get(i).copied().unwrap_or(0.5))
            .collect();
        let dir = tempfile::tempdir().unwrap();
        for ext in ["parquet", "csv"] {
            let path = dir.path().join(format!("table.{ext}"));
            // Written with nik's own table writer (it takes any names and values).
            if nik_data::write_table(&path, &names, &values).is_ok() {
                check_read(&path, &format!("{ext} table {names:?} {values:?}"))?;
            }
        }
    }
}
