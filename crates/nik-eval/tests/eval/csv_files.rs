//! Path CSV files: exact round trips and bad files rejected with file and
//! line.

use super::*;

// ---------------------------------------------------------------- CSV

#[test]
fn csv_round_trip_is_exact() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("star.csv");
    let mut path = spec_path("real", Shape::Star).unwrap();
    path.points[1] = [-0.0, 1e-300, -123456.789e-20];
    path.points[2] = [0.1 + 0.2, f64::MIN_POSITIVE, 1.0 / 3.0];
    write_csv(&path, &file).unwrap();
    let back = read_csv(&file).unwrap();
    assert_eq!(back.name, "star");
    assert!(!back.closed);
    assert_eq!(back.points.len(), path.points.len());
    for (a, b) in back.points.iter().zip(&path.points) {
        for i in 0..3 {
            assert_eq!(a[i].to_bits(), b[i].to_bits(), "{a:?} vs {b:?}");
        }
    }
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    let mut nan = path.clone();
    nan.points[5][2] = f64::INFINITY;
    assert!(matches!(
        write_csv(&nan, &file),
        Err(EvalError::NonFinitePoint { index: 5, .. })
    ));
    // A failed write leaves the old file intact.
    assert_eq!(read_csv(&file).unwrap().points, back.points);
}

fn csv_error(text: &str) -> String {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("user.csv");
    std::fs::write(&file, text).unwrap();
    let err = read_csv(&file).unwrap_err();
    assert!(matches!(err, EvalError::Csv { .. }), "{err:?}");
    let msg = err.to_string();
    assert!(msg.contains("user.csv"), "{msg}");
    msg
}

#[test]
fn bad_csv_files_are_rejected_with_file_and_line() {
    let ok = "x,y,z\n0.1,0.2,0.3\n0.1,0.2,0.4\n";
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("good.csv");
    std::fs::write(&file, ok).unwrap();
    assert_eq!(
        read_csv(&file).unwrap().points,
        vec![[0.1, 0.2, 0.3], [0.1, 0.2, 0.4]]
    );

    let m = csv_error("x,y\n1,2\n");
    assert!(m.contains("line 1") && m.contains("x,y,z"), "{m}");
    let m = csv_error("z,y,x\n1,2,3\n");
    assert!(m.contains("line 1"), "{m}");
    let m = csv_error("x,y,z\n0.1,0.2,0.3\n0.1,nan,0.3\n");
    assert!(m.contains("line 3") && m.contains("`y`"), "{m}");
    let m = csv_error("x,y,z\n0.1,0.2,0.3\n0.1,0.2,inf\n");
    assert!(m.contains("line 3") && m.contains("finite"), "{m}");
    let m = csv_error("x,y,z\n0.1,,0.3\n");
    assert!(m.contains("line 2") && m.contains("missing"), "{m}");
    let m = csv_error("x,y,z\n0.1,0.2\n");
    assert!(m.contains("line 2") && m.contains("expected 3"), "{m}");
    let m = csv_error("x,y,z\n0.1,0.2,0.3,0.4\n");
    assert!(m.contains("line 2"), "{m}");
    let m = csv_error("x,y,z\n0.1,abc,0.3\n");
    assert!(m.contains("line 2") && m.contains("abc"), "{m}");
    let m = csv_error("x,y,z\n");
    assert!(m.contains("no points"), "{m}");
    let m = csv_error("");
    assert!(m.contains("x,y,z"), "{m}");
    let missing = read_csv(std::path::Path::new("/nonexistent/dir/p.csv")).unwrap_err();
    assert!(
        missing.to_string().contains("/nonexistent/dir/p.csv"),
        "{missing}"
    );
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(64))]
    #[test]
    fn csv_round_trips_any_finite_points(
        pts in proptest::collection::vec(proptest::array::uniform3(proptest::num::f64::NORMAL | proptest::num::f64::SUBNORMAL | proptest::num::f64::ZERO), 1..20)
    ) {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("p.csv");
        let path = Path { name: "p".into(), points: pts.clone(), closed: false };
        write_csv(&path, &file).unwrap();
        let back = read_csv(&file).unwrap();
        proptest::prop_assert_eq!(back.points.len(), pts.len());
        for (a, b) in back.points.iter().zip(&pts) {
            for i in 0..3 {
                proptest::prop_assert_eq!(a[i].to_bits(), b[i].to_bits());
            }
        }
    }
}
