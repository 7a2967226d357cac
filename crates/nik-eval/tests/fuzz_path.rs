//! Fuzz: mutated path CSV files fed to `read_csv` (the format) and
//! `load_csv` (the format and physical sanity, what tracking uses), and
//! what loads tracked by the exact and the DLS solvers. No panic; a
//! refusal carries a message naming the file; a path that reads has
//! finite points; one that loads is non-empty with points whose squares
//! are finite too, and its metrics (ISE, errors, steps) are finite.

#[path = "../../nik-kinematics/tests/fuzz_common/mod.rs"]
mod fuzz_common;

use std::sync::OnceLock;

use fuzz_common::{apply, config, mutations, text_mutations};
use nik_eval::{Shape, evaluate, load_csv, read_csv, spec_path, write_csv};
use nik_kinematics::{ClosedForm, Dls, DlsConfig, Solver, preset};
use proptest::prelude::*;

/// The seed: the sim arm's SPEC circle, shortened to 40 points (speed).
fn seed() -> &'static Vec<u8> {
    static SEED: OnceLock<Vec<u8>> = OnceLock::new();
    SEED.get_or_init(|| {
        let mut path = spec_path("sim", Shape::Circle).unwrap();
        path.points.truncate(40);
        let dir = tempfile::tempdir().unwrap();
        let f = dir.path().join("seed.csv");
        write_csv(&path, &f).unwrap();
        std::fs::read(f).unwrap()
    })
}

fn check(bytes: &[u8]) -> Result<(), TestCaseError> {
    let what = String::from_utf8_lossy(&bytes[..bytes.len().min(300)]).into_owned();
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("fuzz-path.csv");
    std::fs::write(&file, bytes).unwrap();
    match read_csv(&file) {
        Err(e) => {
            let msg = e.to_string();
            prop_assert!(
                msg.contains("fuzz-path.csv"),
                "`{msg}` does not name the file:\n{what}"
            );
        }
        Ok(p) => {
            for (i, q) in p.points.iter().enumerate() {
                prop_assert!(
                    q.iter().all(|v| v.is_finite()),
                    "point {i} {q:?} read:\n{what}"
                );
            }
        }
    }
    let path = match load_csv(&file) {
        Err(e) => {
            let msg = e.to_string();
            prop_assert!(
                msg.contains("fuzz-path.csv"),
                "`{msg}` does not name the file:\n{what}"
            );
            return Ok(());
        }
        Ok(p) => p,
    };
    prop_assert!(
        !path.points.is_empty(),
        "a path without points was accepted:\n{what}"
    );
    for (i, p) in path.points.iter().enumerate() {
        prop_assert!(
            p.iter().all(|v| v.is_finite() && (v * v).is_finite()),
            "point {i} {p:?} accepted:\n{what}"
        );
    }
    let robot = preset("sim").unwrap();
    let solvers: Vec<Box<dyn Solver>> = vec![
        Box::new(ClosedForm::new(&robot).unwrap()),
        Box::new(Dls::new(&robot, DlsConfig::default())),
    ];
    for mut s in solvers {
        match evaluate(&robot, s.as_mut(), &path) {
            Err(e) => prop_assert!(!e.to_string().trim().is_empty()),
            Ok((_, m)) => {
                for (name, v) in [
                    ("ise", m.ise),
                    ("rmse_mm", m.rmse_mm),
                    ("mean_mm", m.mean_mm),
                    ("max_mm", m.max_mm),
                    ("success_1mm", m.success_1mm),
                    ("success_0_01mm", m.success_0_01mm),
                    ("max_step_rad", m.max_step_rad),
                ] {
                    prop_assert!(v.is_finite(), "{}: {name} = {v}:\n{what}", m.solver);
                }
            }
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn mutated_path_files_are_refused_or_finite(muts in mutations()) {
        check(&apply(seed(), &muts))?;
    }

    #[test]
    fn path_files_with_hostile_numbers_are_refused_or_finite(muts in text_mutations()) {
        check(&apply(seed(), &muts))?;
    }
}
