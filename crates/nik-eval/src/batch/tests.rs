//! Unit tests of the batch reader, solver and writer: the reader's refusals,
//! one case each, and the summary.

use super::*;
use nik_kinematics::{ClosedForm, Robot, distance, preset};

fn sim() -> Robot {
    preset("sim").unwrap()
}

fn read(text: &str, arm: &dyn Kinematics) -> (tempfile::TempDir, Result<Vec<Target>, EvalError>) {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("targets.csv");
    std::fs::write(&file, text).unwrap();
    let r = read_targets(&file, arm);
    (dir, r)
}

/// The error's text, which must name the file.
fn error_of(text: &str, arm: &dyn Kinematics) -> String {
    let (_dir, r) = read(text, arm);
    let e = r.expect_err(text).to_string();
    assert!(e.contains("targets.csv"), "{e}");
    e
}

#[test]
fn reads_position_pose_and_current_columns() {
    let robot = sim();
    let (_d, r) = read("x,y,z\n0.1,0.2,0.05\n 0.2 , 0 ,0.1\n", &robot);
    let t = r.unwrap();
    assert_eq!(t.len(), 2);
    assert_eq!(t[1].position, [0.2, 0.0, 0.1]);
    assert_eq!(t[1].line, 3);
    assert!(t[0].orientation.is_none() && t[0].current.is_none());

    let (_d, r) = read(
        "x,y,z,qx,qy,qz,qw,q1_in,q2_in,q3_in\n0.1,0.2,0.05,0,0,0,2,0.2,1.2,1.6\n",
        &robot,
    );
    let t = r.unwrap();
    assert_eq!(t[0].orientation, Some([0.0, 0.0, 0.0, 1.0]));
    assert_eq!(t[0].current, Some(vec![0.2, 1.2, 1.6]));

    let (_d, r) = read(
        "x,y,z,q1_in,q2_in,q3_in\n0.1,0.2,0.05,0.2,1.2,1.6\n",
        &robot,
    );
    let t = r.unwrap();
    assert!(t[0].orientation.is_none());
    assert_eq!(t[0].current, Some(vec![0.2, 1.2, 1.6]));
}

#[test]
fn bad_input_names_the_line_and_the_column() {
    let robot = sim();
    let cases = [
        (
            "x,y,z\n0.1,0.2,0.05\n0.1,abc,0.05\n",
            "line 3, column 2 (`y`)",
        ),
        ("x,y,z\n0.1,0.2\n", "line 2, column 3 (`z`)"),
        ("x,y,z\n0.1,0.2,\n", "line 2, column 3 (`z`)"),
        ("x,y,z\n0.1,0.2,0.05,7\n", "line 2, column 4"),
        ("x,y\n0.1,0.2\n", "line 1, column 3 (`z`)"),
        ("x,y,w\n0.1,0.2,0.3\n", "line 1, column 3 (`w`)"),
        ("x,y,z\nNaN,0.2,0.05\n", "line 2, column 1 (`x`)"),
        ("x,y,z\n0.1,inf,0.05\n", "line 2, column 2 (`y`)"),
        ("x,y,z\n0.1,0.2,2e4\n", "line 2, column 3 (`z`)"),
        ("x,y,z,qx,qy,qz\n", "line 1, column 7 (`qw`)"),
        (
            "x,y,z,qx,qy,qz,qw\n0.1,0.2,0.05,0,0,0,1\n0.1,0.2,0.05,0,0,0,0\n",
            "line 3, column 4 (`qx,qy,qz,qw`)",
        ),
        ("x,y,z,q1_in,q2_in\n", "line 1, column 6 (`q3_in`)"),
        (
            "x,y,z,q1_in,q2_in,q3_in,q4_in\n",
            "line 1, column 7 (`q4_in`)",
        ),
        ("x,y,z,q2_in\n", "line 1, column 4 (`q2_in`)"),
        (
            "x,y,z,q1_in,q2_in,q3_in\n0.1,0.2,0.05,0.2,1.2,9\n",
            "line 2, column 6 (`q3_in`)",
        ),
        ("x,y,z\n", "line 2"),
        ("", "line 1"),
    ];
    for (text, want) in cases {
        let e = error_of(text, &robot);
        assert!(e.contains(want), "{text:?}: {e} (want {want})");
    }
}

#[test]
fn closed_form_batch_on_sim_is_fk_consistent() {
    let robot = sim();
    let joints = [[0.3, 1.0, 1.2], [-0.5, 0.8, 1.6], [1.0, 1.3, 0.9]];
    let mut targets: Vec<Target> = joints
        .iter()
        .map(|q| Target::position(robot.fk(q).unwrap()))
        .collect();
    // One from given current joints.
    targets[2].current = Some(vec![1.0, 1.3, 0.9]);
    let mut solver = ClosedForm::new(&robot).unwrap();
    let answers = solve_batch(&mut solver, &targets, robot.home(), &robot, 1e-10, 1e-10);
    assert_eq!(answers.len(), 3);
    for (a, t) in answers.iter().zip(&targets) {
        let q = a.joints.as_ref().unwrap();
        let r = distance(robot.fk(q).unwrap(), t.position);
        assert!(r < 1e-9 && a.converged, "{a:?}");
        assert!((a.residual_m.unwrap() - r).abs() < 1e-12);
        assert!(a.residual_rad.is_none() && a.us >= 0.0);
    }
    let s = BatchSummary::of(&answers);
    assert_eq!((s.n, s.solved, s.success_rate), (3, 3, 1.0));

    // Beyond the reach: no joints, not converged, still an answer.
    let far = solve_batch(
        &mut solver,
        &[Target::position([17.0, 0.0, 0.0])],
        robot.home(),
        &robot,
        1e-10,
        1e-10,
    );
    assert!(!far[0].converged && far[0].joints.is_none() && far[0].error.is_some());
    let csv = answers_csv(&far, 3);
    assert_eq!(
        csv,
        format!(
            "q1,q2,q3,residual_m,residual_rad,converged,us\n,,,,,false,{:.3}\n",
            far[0].us
        )
    );
}

/// A solver that answers the current joints and claims every answer
/// converged.
struct Boastful(usize);

impl Solver for Boastful {
    fn name(&self) -> &str {
        "boastful"
    }
    fn dof(&self) -> usize {
        self.0
    }
    fn solve_into(
        &mut self,
        _: Vec3,
        current: &[f64],
        out: &mut [f64],
    ) -> Result<nik_kinematics::SolveInfo, nik_kinematics::IkError> {
        out.copy_from_slice(current);
        Ok(nik_kinematics::SolveInfo {
            residual: 0.0,
            iterations: 0,
            converged: true,
        })
    }
    fn solve_pose_into(
        &mut self,
        _: &Pose,
        current: &[f64],
        out: &mut [f64],
    ) -> Result<nik_kinematics::PoseSolveInfo, nik_kinematics::IkError> {
        out.copy_from_slice(current);
        Ok(nik_kinematics::PoseSolveInfo {
            residual_m: 0.0,
            residual_rad: 0.0,
            iterations: 0,
            converged: true,
        })
    }
}

#[test]
fn a_claim_of_convergence_is_judged_by_fk_and_the_tolerances() {
    let robot = sim();
    let home = robot.home().to_vec();
    let at_home = robot.fk_pose(&home).unwrap();
    let q = [0.3, 1.0, 1.2];
    let elsewhere = robot.fk_pose(&q).unwrap();
    let pose = |p: &Pose| Target {
        orientation: Some(p.quaternion()),
        ..Target::position(p.translation)
    };
    let targets = [
        Target::position(at_home.translation),
        Target::position(elsewhere.translation),
        pose(&at_home),
        pose(&elsewhere),
        // Home's position with another orientation: the position
        // alone meets its tolerance, the pose does not.
        Target {
            orientation: Some(elsewhere.quaternion()),
            ..Target::position(at_home.translation)
        },
    ];
    let answers = solve_batch(&mut Boastful(3), &targets, &home, &robot, 1e-6, 1e-6);
    let converged: Vec<bool> = answers.iter().map(|a| a.converged).collect();
    assert_eq!(converged, [true, false, true, false, false]);
    let miss = distance(elsewhere.translation, at_home.translation);
    assert!((answers[1].residual_m.unwrap() - miss).abs() < 1e-12 && miss > 0.01);
    assert!(answers[4].residual_m.unwrap() < 1e-12);
    assert!(answers[4].residual_rad.unwrap() > 0.01, "{:?}", answers[4]);
    assert_eq!(BatchSummary::of(&answers).solved, 2);
    // A looser tolerance accepts the same answers.
    let loose = solve_batch(&mut Boastful(3), &targets, &home, &robot, 1.0, 3.2);
    assert!(loose.iter().all(|a| a.converged), "{loose:?}");
}

#[test]
fn summary_percentiles_on_known_numbers() {
    let answer = |us: f64, converged: bool| Answer {
        joints: None,
        residual_m: None,
        residual_rad: None,
        converged,
        us,
        error: None,
        stage: None,
    };
    let answers: Vec<Answer> = (1..=100)
        .rev()
        .map(|k| answer(k as f64, k % 4 != 0))
        .collect();
    let s = BatchSummary::of(&answers);
    assert_eq!(s.n, 100);
    assert_eq!(s.solved, 75);
    assert_eq!(s.success_rate, 0.75);
    assert_eq!(s.median_us, 50.5);
    assert_eq!(s.p99_us, 99.0);
    let s = BatchSummary::of(&[answer(3.0, true), answer(1.0, false), answer(2.0, true)]);
    assert_eq!((s.median_us, s.p99_us), (2.0, 3.0));
    assert_eq!(BatchSummary::of(&[]).n, 0);
}

#[test]
fn the_parallel_batch_answers_as_one_solver_does() {
    use nik_kinematics::{Global, GlobalConfig, Solver};
    let robot = preset("sim").unwrap();
    // Reachable targets from seeded joints, each from the home joints:
    // `global` restarts on many of them, so the answers depend on its
    // seeded starts, the same in every chunk.
    let mut rng = nik_rng::SplitMix64::new(7);
    let targets: Vec<Target> = (0..500)
        .map(|_| {
            let q: Vec<f64> = (0..robot.dof())
                .map(|i| {
                    let (lo, hi) = robot.limit(i);
                    lo + (hi - lo) * rng.unit()
                })
                .collect();
            Target::position(robot.fk_pose(&q).unwrap().translation)
        })
        .collect();
    let make = || -> Result<Box<dyn Solver + Send>, nik_kinematics::IkError> {
        let mut config = GlobalConfig::default();
        config.local.position_tolerance = 1e-10;
        Ok(Box::new(Global::new(robot.clone(), config)?))
    };
    let mut one = make().unwrap();
    let sequential = solve_batch(one.as_mut(), &targets, robot.home(), &robot, 1e-9, 1e-9);
    for threads in [1, 3] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let mut solvers: Vec<_> = (0..threads).map(|_| make().unwrap()).collect();
        let parallel = pool.install(|| {
            solve_batch_parallel(&mut solvers, &targets, robot.home(), &robot, 1e-9, 1e-9)
        });
        assert_eq!(parallel.len(), sequential.len());
        for (k, (p, s)) in parallel.iter().zip(&sequential).enumerate() {
            assert_eq!(
                (&p.joints, p.converged, p.stage),
                (&s.joints, s.converged, s.stage),
                "target {k}, {threads} threads"
            );
        }
    }
    let solved = sequential.iter().filter(|a| a.converged).count();
    assert!(solved > 450, "{solved} of 500 solved");
    assert!(sequential.iter().any(|a| a.stage == Some("restart")));
}
