//! Metrics against hand computation: errors, success counts, the JSON keys
//! and the table.

use super::*;

// ---------------------------------------------------------------- metrics

/// Four points with errors 0, 3, 4 and 12 mm; joints with a largest step of 0.5 rad.
fn tiny_tracking() -> Tracking {
    Tracking {
        joints: vec![
            vec![0.0, 1.0],
            vec![0.1, 1.2],
            vec![0.6, 1.1],
            vec![0.3, 0.8],
        ],
        achieved: vec![[0.0; 3]; 4],
        errors_m: vec![0.0, 0.003, 0.004, 0.012],
        orientation_errors_rad: Vec::new(),
        stages: Vec::new(),
        failures: 1,
        solve_seconds: 3e-6,
        solves: 3,
    }
}

#[test]
fn metrics_match_hand_computation() {
    let m = metrics("arm", "square", "fake", &tiny_tracking());
    // (0 + 9 + 16 + 144) e-6 / 4 = 42.25e-6 m²; sqrt = 6.5 mm.
    assert!((m.ise - 42.25e-6).abs() < 1e-18, "{}", m.ise);
    assert!((m.rmse_mm - 6.5).abs() < 1e-12, "{}", m.rmse_mm);
    assert!((m.mean_mm - 4.75).abs() < 1e-12, "{}", m.mean_mm);
    assert!((m.max_mm - 12.0).abs() < 1e-12, "{}", m.max_mm);
    // Only e_0 = 0 is below 1 mm (and below 0.01 mm).
    assert_eq!(m.success_1mm, 0.25);
    assert_eq!(m.success_0_01mm, 0.25);
    assert!((m.max_step_rad - 0.5).abs() < 1e-15, "{}", m.max_step_rad);
    assert!((m.us_per_solve - 1.0).abs() < 1e-9, "{}", m.us_per_solve);
    assert_eq!(m.failures, 1);
    assert_eq!(
        (m.robot.as_str(), m.path.as_str(), m.solver.as_str()),
        ("arm", "square", "fake")
    );
}

#[test]
fn success_counts_strictly_below_the_threshold() {
    let mut t = tiny_tracking();
    t.errors_m = vec![0.0, 0.999e-3, 1e-3, 0.5e-5];
    let m = metrics("a", "p", "s", &t);
    assert_eq!(m.success_1mm, 0.75);
    assert_eq!(m.success_0_01mm, 0.5);
}

#[test]
fn metrics_json_has_the_agreed_keys() {
    let m = metrics("arm", "square", "fake", &tiny_tracking());
    let v = serde_json::to_value(&m).unwrap();
    for key in [
        "robot",
        "path",
        "solver",
        "ise",
        "rmse_mm",
        "mean_mm",
        "max_mm",
        "success_1mm",
        "max_step_rad",
        "us_per_solve",
        "success_0_01mm",
        "failures",
    ] {
        assert!(v.get(key).is_some(), "missing {key} in {v}");
    }
    assert_eq!(v["rmse_mm"].as_f64().unwrap(), m.rmse_mm);
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("metrics.json");
    write_metrics_json(std::slice::from_ref(&m), &file).unwrap();
    let back: Vec<Metrics> =
        serde_json::from_str(&std::fs::read_to_string(&file).unwrap()).unwrap();
    assert_eq!(back, vec![m]);
    // Only the final file remains (the temporary one was renamed).
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
}

#[test]
fn table_lists_every_row_with_its_figures() {
    let mut tiny = tiny_tracking();
    tiny.errors_m = vec![0.0, 1e-15, 2e-15, 3e-15];
    let a = metrics("sim", "circle", "analytic", &tiny);
    let b = metrics("real", "star", "dls", &tiny_tracking());
    let text = table(&[a.clone(), b]);
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 4, "{text}");
    for col in [
        "robot",
        "ISE m²",
        "RMSE mm",
        "≤1 mm %",
        "≤0.01 mm %",
        "max step rad",
        "µs/solve",
    ] {
        assert!(lines[0].contains(col), "{}", lines[0]);
    }
    assert!(lines[1].starts_with("| ---"), "{}", lines[1]);
    // Every row has the same number of cells as the header.
    let cells = |l: &str| l.matches('|').count();
    assert!(lines.iter().all(|l| cells(l) == cells(lines[0])), "{text}");
    // The tiny figures are in scientific notation; ISE = 14/4 e-30 = 3.50e-30.
    assert!(lines[2].contains("3.50e-30"), "{}", lines[2]);
    assert!(
        lines[3].contains(" 6.500 |") && lines[3].contains(" 4.22e-5 |"),
        "{}",
        lines[3]
    );
    assert!(lines[3].contains("25.0"), "{}", lines[3]);
}
