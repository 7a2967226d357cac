//! Issue 11's findings of absurd input accepted with exit 0.

use super::*;

// ---------------------------------------------------------------------
// Absurd input accepted with exit 0

#[test]
fn ik_model_target_1e308_is_refused() {
    nik()
        .args(["ik", "sim", "--json", "--target", "1e308,0,0", "--model"])
        .arg(sim_model())
        .assert()
        .failure()
        .stdout(predicate::str::is_empty())
        .stderr(predicate::str::contains("unreachable"));
}

#[test]
fn ik_model_target_17_m_away_is_an_error_not_a_warning() {
    nik()
        .args(["ik", "sim", "--json", "--target", "17,0,0", "--model"])
        .arg(sim_model())
        .assert()
        .failure()
        .stdout(predicate::str::is_empty())
        .stderr(
            predicate::str::contains("17.0000 m from the base")
                .and(predicate::str::contains("reach 0.4500 m")),
        );
}

#[test]
fn ik_tolerance_inf_is_refused() {
    for tol in ["inf", "0", "-1", "NaN"] {
        nik()
            .args(["ik", "sim", "--solver", "dls", "--target", "0.1,0.2,0.05"])
            .arg(format!("--tolerance={tol}"))
            .assert()
            .failure()
            .stdout(predicate::str::is_empty())
            .stderr(predicate::str::contains("tolerance"));
    }
}

#[test]
fn ik_current_far_outside_the_limits_is_refused() {
    for solver in ["analytic", "dls"] {
        for current in ["100,100,100", "0,1,3"] {
            nik()
                .args(["ik", "sim", "--target", "0.1,0.2,0.05", "--solver", solver])
                .args(["--current", current])
                .assert()
                .failure()
                .stdout(predicate::str::is_empty())
                .stderr(predicate::str::contains("--current"));
        }
    }
}

#[test]
fn a_model_for_another_arm_is_refused_unless_allowed() {
    let desk = repo_file("robots/desk-arm.toml");
    // A point desk-arm reaches, from its home.
    let target = json_of(nik().args(["fk", &desk, "--json", "--", "0.2", "0.9", "-1.1"]));
    let t: Vec<String> = target["position"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.to_string())
        .collect();
    let t = t.join(",");
    nik()
        .args(["ik", &desk, "--target", &t, "--model"])
        .arg(sim_model())
        .assert()
        .failure()
        .stderr(
            predicate::str::contains("--allow-other-robot")
                .and(predicate::str::contains("geometry")),
        );
    nik()
        .args(["eval", &desk, "--path", "circle", "--model"])
        .arg(sim_model())
        .assert()
        .failure()
        .stderr(predicate::str::contains("--allow-other-robot"));
    // Allowed: the residual is measured on desk-arm, the requested robot.
    let answer = json_of(
        nik()
            .args([
                "ik",
                &desk,
                "--target",
                &t,
                "--refine",
                "--json",
                "--allow-other-robot",
                // Another arm's network misses: accept any answer to
                // compare its residual (a miss is an error, issue 22).
                "--tolerance",
                "1",
            ])
            .arg("--model")
            .arg(sim_model()),
    );
    let q: Vec<String> = answer["joints"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.to_string())
        .collect();
    let mut fk = nik();
    fk.args(["fk", &desk, "--json", "--"]).args(&q);
    let p = json_of(&mut fk)["position"].clone();
    let p: Vec<f64> = p
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    let want: Vec<f64> = target["position"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    let on_desk = (0..3).map(|i| (p[i] - want[i]).powi(2)).sum::<f64>().sqrt();
    let reported = answer["residual_m"].as_f64().unwrap();
    assert!(
        (reported - on_desk).abs() < 1e-9,
        "residual {reported} reported, {on_desk} on desk-arm"
    );
}

#[test]
fn eval_path_file_with_1e308_points_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("far.csv");
    fs::write(&file, "x,y,z\n0,0.3,0\n1e308,0,0\n").unwrap();
    nik()
        .args(["eval", "sim", "--solver", "analytic", "--json", "--path"])
        .arg(&file)
        .assert()
        .failure()
        .stdout(predicate::str::is_empty())
        .stderr(predicate::str::contains("far.csv").and(predicate::str::contains("line 3")));
}

#[test]
fn eval_dls_counts_an_unreachable_point_as_a_failure() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("circle.csv");
    nik()
        .args(["path", "sim", "circle", "--out"])
        .arg(&file)
        .assert()
        .success();
    let text = fs::read_to_string(&file).unwrap();
    let mut lines: Vec<&str> = text.lines().collect();
    lines[200] = "8,0,0"; // 8 m from a 0.45 m arm
    fs::write(&file, lines.join("\n") + "\n").unwrap();
    for solver in ["dls", "analytic"] {
        let m = json_of(
            nik()
                .args(["eval", "sim", "--json", "--solver", solver, "--path"])
                .arg(&file),
        );
        assert_eq!(m["failures"].as_u64(), Some(1), "{solver}: {m}");
        assert!(m["max_mm"].as_f64().unwrap() > 7000.0, "{solver}: {m}");
    }
}

#[test]
fn predict_on_a_header_only_file_fails() {
    let dir = tempfile::tempdir().unwrap();
    let empty = dir.path().join("empty.csv");
    fs::write(&empty, "x,y,z,q1_in,q2_in,q3_in,q1,q2,q3\n").unwrap();
    let out = dir.path().join("p.csv");
    nik()
        .arg("predict")
        .arg(sim_model())
        .arg("--data")
        .arg(&empty)
        .arg("--out")
        .arg(&out)
        .assert()
        .failure()
        .stderr(
            predicate::str::contains("no rows").and(predicate::str::contains("0.0000 mm").not()),
        );
    assert!(!out.exists());
}

#[test]
fn predict_rows_with_1e308_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let far = dir.path().join("far.csv");
    fs::write(
        &far,
        "x,y,z,q1_in,q2_in,q3_in,q1,q2,q3\n1e308,0,0,0,1.5,1.5,0,1.5,1.5\n",
    )
    .unwrap();
    let out = dir.path().join("p.csv");
    nik()
        .arg("predict")
        .arg(sim_model())
        .arg("--data")
        .arg(&far)
        .arg("--out")
        .arg(&out)
        .assert()
        .failure()
        .stderr(predicate::str::contains("implausible").and(predicate::str::contains("`x`")));
    assert!(!out.exists());
}

fn sim_file_with(dir: &Path, edit: &str, with: &str) -> PathBuf {
    let text = String::from_utf8(
        nik()
            .args(["robot", "show", "sim", "--toml"])
            .assert()
            .success()
            .get_output()
            .stdout
            .clone(),
    )
    .unwrap();
    assert!(text.contains(edit), "{text}");
    let file = dir.join("odd.toml");
    fs::write(&file, text.replacen(edit, with, 1)).unwrap();
    file
}

#[test]
fn robot_file_with_1e308_link_length_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let file = sim_file_with(dir.path(), "a = 0.25", "a = 1e308");
    nik()
        .args(["fk"])
        .arg(&file)
        .args(["0", "1.5", "1.5"])
        .assert()
        .failure()
        .stdout(predicate::str::is_empty())
        .stderr(predicate::str::contains("joint[2].a").and(predicate::str::contains("odd.toml")));
}

#[test]
fn robot_file_with_1e308_limits_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let file = sim_file_with(dir.path(), "min = -1.5707963267948966", "min = -1e308");
    nik()
        .args(["robot", "show"])
        .arg(&file)
        .assert()
        .failure()
        .stdout(predicate::str::is_empty())
        .stderr(predicate::str::contains("joint[1].min").and(predicate::str::contains("4π")));
}

#[test]
fn dataset_eps_1e308_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("d.csv");
    nik()
        .args(["dataset", "sim", "--grid", "3", "--eps", "1e308", "--out"])
        .arg(&out)
        .assert()
        .failure()
        .stderr(predicate::str::contains("eps").and(predicate::str::contains("2π")));
    assert!(!out.exists());
}
