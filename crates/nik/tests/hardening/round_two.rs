//! Issue 22's findings (hardening, round two): pose networks, every solver,
//! cold-start tables and help, answers judged by FK in-process.

use super::*;

// ---------------------------------------------------------------------
// Issue 22: hardening, round two. Answers are judged by FK in-process
// (nik-kinematics), an oracle independent of the command's own report.

fn six_axis_file() -> String {
    repo_file("robots/six-axis.urdf")
}

fn six_axis_robot() -> Robot {
    Robot::from_urdf_file(Path::new(&six_axis_file()), None, None).unwrap()
}

/// `lo + (hi - lo) * t` for each joint of `robot`, `t` in [0, 1].
fn inside(robot: &Robot, t: &[f64]) -> Vec<f64> {
    robot
        .limits()
        .zip(t)
        .map(|((lo, hi), t)| lo + (hi - lo) * t)
        .collect()
}

/// A pose network for six-axis in `dir/name`: `standing` answers the
/// current joints (right exactly where they already are), else random
/// weights (far off nearly everywhere); with `table` cold-start rows
/// inside the limits (none for 0).
fn pose_model(dir: &Path, name: &str, standing: bool, table: usize) -> PathBuf {
    let robot = six_axis_robot();
    let mut m = nik_infer::testing::random_model_for(
        &robot,
        Target::Pose,
        &[16],
        Activation::Tanh,
        OutputMode::Residual,
        7,
    );
    if standing {
        let last = m.layers.last_mut().unwrap();
        last.weight.fill(0.0);
        last.bias.fill(0.0);
        m.meta.normalisation.output_mean.fill(0.0);
    }
    if table > 0 {
        m.meta.cold_start = Some(ColdStartMeta {
            rows: table,
            seed: 0,
            held_out_success: 0.5,
        });
        let mut joints = Vec::new();
        for k in 0..table {
            let t: Vec<f64> = (0..robot.dof())
                .map(|j| ((k * 7 + j * 3) % 11) as f64 / 10.0)
                .collect();
            joints.extend(inside(&robot, &t).iter().map(|&v| v as f32));
        }
        m.cold_start_joints = Some(joints);
    }
    let path = dir.join(name);
    m.save(&path).unwrap();
    path
}

/// FK's position and orientation errors of `q` from `(p, quaternion)`.
fn pose_miss(robot: &Robot, q: &[f64], p: &[f64], o: &[f64]) -> (f64, f64) {
    let target = Pose::from_quaternion([p[0], p[1], p[2]], [o[0], o[1], o[2], o[3]]).unwrap();
    let reached = robot.fk_pose(q).unwrap();
    (
        distance(reached.translation, target.translation),
        angle_between(&target.rotation, &reached.rotation),
    )
}

/// An answers CSV: (joints, residual_m, residual_rad, converged) per row.
type Row = (Vec<f64>, Option<f64>, Option<f64>, bool);

fn answers(file: &Path, dof: usize) -> Vec<Row> {
    let text = fs::read_to_string(file).unwrap();
    let num = |s: &str| (!s.is_empty()).then(|| s.parse::<f64>().unwrap());
    text.lines()
        .skip(1)
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            (
                f[..dof].iter().map(|s| s.parse().unwrap()).collect(),
                num(f[dof]),
                num(f[dof + 1]),
                f[dof + 2].parse().unwrap(),
            )
        })
        .collect()
}

fn csv_of(v: &[f64]) -> String {
    v.iter()
        .map(|x| format!("{x:?}"))
        .collect::<Vec<_>>()
        .join(",")
}

/// Found in issue 22: a batch with `--solver net` of a pose network said
/// `converged=true` on every row, 0.13-0.84 m and 1.2-3.0 rad off.
#[test]
fn a_pose_network_batch_calls_only_answers_within_the_tolerances_converged() {
    let dir = tempfile::tempdir().unwrap();
    let robot = six_axis_robot();
    let urdf = six_axis_file();
    let model = pose_model(dir.path(), "standing.nikm", true, 0);
    // Each target twice: from its own joints (the standing network is
    // right there) and from 0.3 rad away (it answers the start: a miss).
    let mut text = "x,y,z,qx,qy,qz,qw,q1_in,q2_in,q3_in,q4_in,q5_in,q6_in\n".to_string();
    let mut targets = Vec::new();
    for t in [
        [0.5, 0.4, 0.6, 0.5, 0.3, 0.5],
        [0.3, 0.7, 0.2, 0.6, 0.6, 0.4],
    ] {
        let q = inside(&robot, &t);
        let pose = robot.fk_pose(&q).unwrap();
        let (p, o) = (pose.translation.to_vec(), pose.quaternion().to_vec());
        for offset in [0.0, 0.3] {
            let mut start: Vec<f64> = q.iter().map(|v| v + offset).collect();
            robot.clamp(&mut start);
            text += &format!("{},{},{}\n", csv_of(&p), csv_of(&o), csv_of(&start));
            targets.push((p.clone(), o.clone(), offset == 0.0));
        }
    }
    let file = dir.path().join("poses.csv");
    fs::write(&file, text).unwrap();
    for (solver, tol_m, tol_rad) in [
        ("net", 1e-3, 1e-2),
        ("net+refine", 1e-10, 1e-10),
        ("cascade", 1e-10, 1e-10),
    ] {
        let out = dir.path().join(format!("{solver}.csv"));
        let summary = json_of(
            nik()
                .args(["ik", &urdf, "--model"])
                .arg(&model)
                .args(["--solver", solver, "--json", "--targets"])
                .arg(&file)
                .arg("--out")
                .arg(&out),
        );
        let rows = answers(&out, 6);
        assert_eq!(rows.len(), targets.len());
        let mut solved = 0;
        for ((q, m, rad, converged), (p, o, at_start)) in rows.iter().zip(&targets) {
            let (fk_m, fk_rad) = pose_miss(&robot, q, p, o);
            assert!((m.unwrap() - fk_m).abs() < 1e-12 && (rad.unwrap() - fk_rad).abs() < 1e-12);
            let within = fk_m <= tol_m && fk_rad <= tol_rad;
            assert_eq!(*converged, within, "{solver}: {fk_m} m, {fk_rad} rad");
            if solver == "net" {
                assert_eq!(*converged, *at_start, "{solver}: {fk_m} m, {fk_rad} rad");
            }
            solved += usize::from(*converged);
        }
        assert_eq!(summary["solved"], solved, "{solver}: {summary}");
    }
}

/// Found in issue 22: single `--solver net+refine` with a pose model
/// exited 0 on a miss where every other solver exited 1.
#[test]
fn every_solver_s_single_form_fails_on_a_miss_with_one_message_shape() {
    let dir = tempfile::tempdir().unwrap();
    let urdf = six_axis_file();
    let model = pose_model(dir.path(), "standing.nikm", true, 64);
    // Inside the summed reach, out of the arm's reach with this orientation.
    let unreachable = ["--target", "0,0,-0.9", "--orientation", "0,0,0,1"];
    for solver in ["dls", "global", "cold", "net", "net+refine", "cascade"] {
        let mut cmd = nik();
        cmd.args(["ik", &urdf, "--solver", solver, "--json"])
            .args(unreachable);
        if solver != "dls" && solver != "global" {
            cmd.arg("--model").arg(&model);
        }
        cmd.assert()
            .failure()
            .stdout(predicate::str::is_empty())
            .stderr(
                predicate::str::contains(" did not converge: best position error residual_m = ")
                    .and(predicate::str::contains(
                        "and orientation error residual_rad = ",
                    ))
                    .and(predicate::str::contains("(tolerances ")),
            );
    }
    // A position network alone, far from its start: a miss, in the same
    // words, unless the tolerance asked for covers it.
    let far = ["ik", "sim", "--target", "0.1,-0.2,0.25", "--solver", "net"];
    nik()
        .args(far)
        .arg("--model")
        .arg(sim_model())
        .assert()
        .failure()
        .stderr(
            predicate::str::contains("net did not converge: best position error residual_m = ")
                .and(predicate::str::contains("(tolerance 1.0e-3 m)")),
        );
    let v = json_of(
        nik()
            .args(far)
            .args(["--json", "--tolerance", "1", "--model"])
            .arg(sim_model()),
    );
    let q: Vec<f64> = v["joints"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    let sim = nik_kinematics::preset("sim").unwrap();
    let miss = distance(sim.fk(&q).unwrap(), [0.1, -0.2, 0.25]);
    assert!(miss > 1e-3 && (miss - v["residual_m"].as_f64().unwrap()).abs() < 1e-12);
}

/// Found in issue 22: `nik predict` panicked on any pose model (a 22-value
/// row assert in the network's batch pass).
#[test]
fn predict_with_a_pose_model_answers_pose_rows_and_refuses_position_rows() {
    let dir = tempfile::tempdir().unwrap();
    let robot = six_axis_robot();
    let urdf = six_axis_file();
    let model = pose_model(dir.path(), "random.nikm", false, 0);
    let poses = dir.path().join("poses.csv");
    nik()
        .args(["dataset", &urdf, "--random", "12", "--pose", "--out"])
        .arg(&poses)
        .assert()
        .success();
    let out = dir.path().join("pred.csv");
    nik()
        .arg("predict")
        .arg(&model)
        .arg("--data")
        .arg(&poses)
        .arg("--out")
        .arg(&out)
        .assert()
        .success()
        .stderr(predicate::str::contains("panicked").not());
    let text = fs::read_to_string(&out).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (q1, err_m, err_rad) = (col("q1_pred"), col("err_m"), col("err_rad"));
    assert_eq!((err_m, err_rad), (q1 + 6, q1 + 7), "{header:?}");
    let mut rows = 0;
    for line in lines {
        let v: Vec<f64> = line.split(',').map(|s| s.parse().unwrap()).collect();
        let q = &v[q1..q1 + 6];
        assert!(robot.within_limits(q, 1e-12), "{q:?}");
        let (m, rad) = pose_miss(&robot, q, &v[..3], &v[3..7]);
        assert!((v[err_m] - m).abs() < 1e-9, "{} vs {m}", v[err_m]);
        assert!((v[err_rad] - rad).abs() < 1e-9, "{} vs {rad}", v[err_rad]);
        rows += 1;
    }
    assert!(rows > 0);
    // Position rows for a pose network: refused in words, nothing written.
    let positions = dir.path().join("positions.csv");
    nik()
        .args(["dataset", &urdf, "--random", "12", "--out"])
        .arg(&positions)
        .assert()
        .success();
    let refused = dir.path().join("refused.csv");
    nik()
        .arg("predict")
        .arg(&model)
        .arg("--data")
        .arg(&positions)
        .arg("--out")
        .arg(&refused)
        .assert()
        .failure()
        .stderr(
            predicate::str::contains("a pose network")
                .and(predicate::str::contains("x, y, z, qx, qy, qz, qw"))
                .and(predicate::str::contains("position targets"))
                .and(predicate::str::contains("positions.csv"))
                .and(predicate::str::contains("panicked").not()),
        );
    assert!(!refused.exists());
}

/// Found in issue 22: a cold-start table of 1e30 joint values loaded.
#[test]
fn a_cold_start_table_outside_the_joint_limits_is_refused_naming_row_and_joint() {
    let dir = tempfile::tempdir().unwrap();
    let good = pose_model(dir.path(), "good.nikm", true, 8);
    // Row 3, joint 2 holds a marker value; swap its bytes for 1e30.
    let mut m = nik_infer::Model::load(&good).unwrap();
    let marker = 0.123_456_79f32;
    m.cold_start_joints.as_mut().unwrap()[3 * 6 + 1] = marker;
    let marked = dir.path().join("marked.nikm");
    m.save(&marked).unwrap();
    let mut bytes = fs::read(&marked).unwrap();
    let at: Vec<usize> = bytes
        .windows(4)
        .enumerate()
        .filter(|(_, w)| *w == marker.to_le_bytes())
        .map(|(i, _)| i)
        .collect();
    assert_eq!(at.len(), 1, "the marker is unique in the file");
    bytes[at[0]..at[0] + 4].copy_from_slice(&1e30f32.to_le_bytes());
    let bad = dir.path().join("bad.nikm");
    fs::write(&bad, &bytes).unwrap();
    let named = || {
        predicate::str::contains("bad.nikm")
            .and(predicate::str::contains("cold_start.joints"))
            .and(predicate::str::contains("row 3, joint 2"))
            .and(predicate::str::contains("outside the joint's limits"))
    };
    nik()
        .args(["model", "show"])
        .arg(&bad)
        .assert()
        .failure()
        .stderr(named());
    nik()
        .args(["ik", &six_axis_file(), "--solver", "cold", "--model"])
        .arg(&bad)
        .args(["--target", "0.3,0.2,0.4", "--orientation", "0,0,0,1"])
        .assert()
        .failure()
        .stderr(named());
}

/// The option blocks of a `--help` text, by flag (`--model` -> its lines).
fn help_blocks(help: &str) -> std::collections::HashMap<String, String> {
    let mut blocks = std::collections::HashMap::new();
    let mut current: Option<(String, String)> = None;
    for line in help.lines() {
        let t = line.trim_start();
        if let Some(flag) = t
            .strip_prefix("--")
            .map(|r| r.split([' ', '=', '[', '<']).next())
        {
            if let Some((k, v)) = current.take() {
                blocks.insert(k, v);
            }
            current = Some((format!("--{}", flag.unwrap_or_default()), String::new()));
        }
        if let Some((_, v)) = &mut current {
            v.push_str(line);
            v.push('\n');
        }
    }
    if let Some((k, v)) = current {
        blocks.insert(k, v);
    }
    blocks
}

/// Found in issue 22: `nik ik --help` left cold out of the solvers that
/// need --model.
#[test]
fn ik_help_names_every_solver_that_needs_a_model() {
    let needs: Vec<&str> = SolverKind::ALL
        .iter()
        .filter(|k| k.needs_model())
        .map(|k| k.name())
        .collect();
    assert!(needs.contains(&"cold"), "{needs:?}");
    let words = |text: &str| -> Vec<String> {
        text.split(|c: char| !(c.is_ascii_alphanumeric() || c == '+'))
            .map(String::from)
            .collect()
    };
    for (command, flags) in [("ik", &["--solver", "--model"][..]), ("eval", &["--model"])] {
        let help = common::stdout_of(nik().args([command, "--help"]));
        let blocks = help_blocks(&help);
        for flag in flags {
            let block = &blocks[*flag];
            let w = words(block);
            for name in &needs {
                assert!(
                    w.iter().any(|x| x == name),
                    "nik {command} --help: {flag} does not name `{name}`:\n{block}"
                );
            }
        }
    }
}

/// Found in issue 22: the README said a pose network refuses a position
/// target, but cold and cascade accepted one. One rule for every solver
/// of a pose network: full poses only, single and batch form alike.
#[test]
fn every_solver_of_a_pose_network_refuses_a_position_target() {
    let dir = tempfile::tempdir().unwrap();
    let urdf = six_axis_file();
    let model = pose_model(dir.path(), "standing.nikm", true, 16);
    let positions = dir.path().join("positions.csv");
    fs::write(&positions, "x,y,z\n0.3,0.2,0.4\n").unwrap();
    for kind in SolverKind::ALL.iter().filter(|k| k.needs_model()) {
        let why = format!(
            "{} needs the target's orientation with model {}",
            kind.name(),
            model.display()
        );
        nik()
            .args(["ik", &urdf, "--solver", kind.name(), "--model"])
            .arg(&model)
            .args(["--target", "0.3,0.2,0.4"])
            .assert()
            .failure()
            .stderr(predicate::str::contains(why.as_str()));
        let out = dir.path().join("answers.csv");
        nik()
            .args(["ik", &urdf, "--solver", kind.name(), "--model"])
            .arg(&model)
            .arg("--targets")
            .arg(&positions)
            .arg("--out")
            .arg(&out)
            .assert()
            .failure()
            .stderr(predicate::str::contains(why.as_str()));
        assert!(!out.exists());
    }
}
