//! A 6-joint URDF arm through dataset, training, IK with its model and
//! evaluation.

use super::by_hand::{max_diff, six_axis_by_hand};
use super::refusals::refused;
use super::*;

/// A 6-joint URDF arm through the whole pipeline: a dataset sampled at
/// random in joint space (checked row by row against the URDF's
/// transforms composed by hand), a network trained on it, and that
/// network solving, evaluated and refused for another arm.
#[test]
fn a_urdf_arm_runs_the_learning_pipeline() {
    let urdf = six_axis();
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("d.csv");
    let model = dir.path().join("m.nikm");
    nik()
        .args([
            "dataset",
            &urdf,
            "--random",
            "400",
            "--samples",
            "2",
            "--seed",
            "3",
        ])
        .arg("--out")
        .arg(&data)
        .assert()
        .success();
    let text = std::fs::read_to_string(&data).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next().unwrap(),
        "x,y,z,q1_in,q2_in,q3_in,q4_in,q5_in,q6_in,q1,q2,q3,q4,q5,q6"
    );
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 800);
    for row in &rows {
        let q: [f64; 6] = row[9..15].try_into().unwrap();
        let p = six_axis_by_hand(&q).1;
        assert!(max_diff(&row[..3], &p) < 1e-12, "{row:?}");
        // The inputs are the targets perturbed by at most eps/2 = 0.1 rad.
        assert!(max_diff(&row[3..9], &q) <= 0.1 + 1e-12, "{row:?}");
    }
    nik()
        .args([
            "train", &urdf, "--epochs", "3", "--hidden", "16,16", "-q", "--data",
        ])
        .arg(&data)
        .arg("--out")
        .arg(&model)
        .assert()
        .success();
    let m = model.to_str().unwrap();
    let shown = stdout_of(nik().args(["model", "show", m]));
    assert!(shown.contains("robot six-axis (6 joints)"), "{shown}");
    // The network with refinement steps from a nearby start (a 3-epoch
    // network alone is far off): checked by a second FK.
    let q = [0.3, 0.2, 0.9, -0.5, 0.6, 0.4];
    let (p, _) = fk(&urdf, &q);
    let near: Vec<f64> = q.iter().map(|v| v + 0.05).collect();
    let v = json_of(nik().args([
        "ik",
        &urdf,
        "--target",
        &csv(&p),
        "--current",
        &csv(&near),
        "--model",
        m,
        "--solver",
        "cascade",
        "--json",
    ]));
    // The cascade accepts the network's refined answer within 1 mm
    // (CASCADE_MAX_ERROR_M); the residual it reports is the true miss.
    let (reached, _) = fk(&urdf, &vec_of(&v["joints"]));
    let miss = reached
        .iter()
        .zip(&p)
        .map(|(a, b)| (a - b) * (a - b))
        .sum::<f64>()
        .sqrt();
    assert!(miss <= 1e-3, "{v}: misses by {miss:e} m");
    assert!(
        (v["residual_m"].as_f64().unwrap() - miss).abs() < 1e-12,
        "{v}: misses by {miss:e} m"
    );
    // Evaluation on the paths derived for an arbitrary arm.
    let lines = common::json_lines_of(nik().args(["eval", &urdf, "--model", m, "--json"]));
    assert!(!lines.is_empty());
    for l in &lines {
        assert_eq!(l["robot"], "six-axis", "{l}");
    }
    assert!(
        lines
            .iter()
            .any(|l| l["solver"] == "net+refine" && l["failures"] == 0),
        "{lines:?}"
    );
    // The demo on it, with random targets (a 6-joint grid is too large):
    // the report, the metrics of every path and solver, the pictures.
    let demo = dir.path().join("demo");
    nik()
        .args([
            "demo", "--robot", &urdf, "--random", "300", "--epochs", "2", "-q", "--out",
        ])
        .arg(&demo)
        .assert()
        .success();
    let report = std::fs::read_to_string(demo.join("report.md")).unwrap();
    assert!(report.contains("# nik demo: robot `six-axis`"), "{report}");
    assert!(
        report.contains("1500 rows (300 random targets, 5 samples"),
        "{report}"
    );
    let metrics: Value =
        serde_json::from_str(&std::fs::read_to_string(demo.join("metrics.json")).unwrap()).unwrap();
    let text = metrics.to_string();
    for want in ["six-axis", "circle", "ellipse", "star", "net+refine", "dls"] {
        assert!(text.contains(want), "no {want} in {text}");
    }
    for picture in ["workspace.png", "workspace.svg", "track-star-net.png"] {
        assert!(demo.join(picture).is_file(), "{picture}");
    }
    refused(
        &["demo", "--robot", &urdf, "--random", "300", "--grid", "4"],
        "cannot be used with",
    );
    // The model is for this chain: the sim arm refuses it.
    refused(
        &["ik", "sim", "--target", "0.1,0.2,0.1", "--model", m],
        "was trained for robot `six-axis` with 6 joints, but robot `sim` has 3",
    );
}
