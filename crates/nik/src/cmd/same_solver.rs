//! One solver name, one solver: every entry point that runs solvers
//! (`nik ik` single and batch, `nik eval`, `nik demo`, the ROS 2 node)
//! turns its flags into the registry's settings, and for the same flags
//! they are the same settings and give the same answers, bit for bit.
//! (The benchmark programs build from the registry directly.)

use clap::Parser;
use nik_infer::{OutputMode, SolverKind, SolverSettings, Target};
use nik_kinematics::{Pose, Robot};

use crate::{Cli, Command};

fn parse(args: &[&str]) -> Command {
    Cli::try_parse_from(args)
        .unwrap_or_else(|e| panic!("{args:?}: {e}"))
        .command
}

fn six_axis() -> Robot {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../robots/six-axis.urdf");
    Robot::from_urdf_file(std::path::Path::new(path), None, None).unwrap()
}

const SIX_AXIS: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../robots/six-axis.urdf");

/// A pose or position network for `robot` (random weights: the solvers'
/// later stages answer where it misses), with a small cold-start table.
fn model(robot: &Robot, target: Target) -> nik_infer::Model {
    let mut m = nik_infer::testing::random_model_for(
        robot,
        target,
        &[16, 16],
        nik_infer::Activation::Tanh,
        OutputMode::Absolute,
        3,
    );
    let mut rng = nik_infer::SplitMix64::new(7);
    let rows: Vec<f32> = (0..64)
        .flat_map(|_| robot.limits().collect::<Vec<_>>())
        .map(|(lo, hi)| rng.uniform(lo, hi) as f32)
        .collect();
    m.cold_start_joints = Some(rows);
    m.meta.cold_start = Some(nik_infer::ColdStartMeta {
        rows: 64,
        seed: 7,
        held_out_success: 0.0,
    });
    m
}

/// `nik ik`'s settings for these flags (single form; the batch form
/// reaches the same function with --targets).
fn ik(args: &[&str], kind: SolverKind, pose: bool) -> SolverSettings {
    let Command::Ik(a) = parse(args) else {
        panic!("not ik")
    };
    assert_eq!(super::kin::solver_kind(&a, &six_axis(), pose), kind);
    super::kin::settings(&a, kind, pose).unwrap()
}

fn eval(args: &[&str], kind: SolverKind, target: Target) -> SolverSettings {
    let Command::Eval(a) = parse(args) else {
        panic!("not eval")
    };
    super::eval::settings_of(&a, kind, target).unwrap()
}

/// The node's settings for position and for pose targets.
fn node(args: &[&str], model: Option<&nik_infer::Model>) -> [SolverSettings; 2] {
    let Command::Ros2(super::ros2::Ros2Command::Ik(a)) = parse(args) else {
        panic!("not ros2 ik")
    };
    a.motion.settings(model).unwrap()
}

#[test]
fn every_entry_point_builds_the_same_settings_for_a_solver_name() {
    let urdf = SIX_AXIS;
    for kind in SolverKind::ALL {
        for target in [Target::Position, Target::Pose] {
            if kind == SolverKind::Analytic {
                continue; // no closed form for a six-joint arm
            }
            let pose = target == Target::Pose;
            let name = kind.name();
            let mut ik_args = vec![
                "nik",
                "ik",
                urdf,
                "--target",
                "0.3,0.1,0.4",
                "--solver",
                name,
            ];
            let mut eval_args = vec!["nik", "eval", urdf, "--solver", name];
            if pose {
                ik_args.extend(["--orientation", "0,0,0,1"]);
            }
            if kind.needs_model() {
                ik_args.extend(["--model", "m.nikm"]);
                eval_args.extend(["--model", "m.nikm"]);
            }
            let want = SolverSettings::defaults(kind, target);
            assert_eq!(ik(&ik_args, kind, pose), want, "nik ik {name} {target}");
            let mut batch = vec!["nik", "ik", urdf, "--targets", "t.csv", "--out", "a.csv"];
            batch.extend(&ik_args[5..]);
            let batch: Vec<&str> = batch
                .into_iter()
                .filter(|a| !a.starts_with("--orientation") && *a != "0,0,0,1")
                .collect();
            assert_eq!(
                ik(&batch, kind, pose),
                want,
                "nik ik --targets {name} {target}"
            );
            assert_eq!(
                eval(&eval_args, kind, target),
                want,
                "nik eval {name} {target}"
            );
            // The demo runs net, net+refine and the exact solver on positions.
            if target == Target::Position
                && matches!(
                    kind,
                    SolverKind::Net | SolverKind::NetRefine | SolverKind::Dls
                )
            {
                assert_eq!(super::demo::settings_of(kind), want, "nik demo {name}");
            }
        }
    }
    // The node runs `global` without a model and a model's `cascade` for
    // the kind of target its network answers.
    let robot = six_axis();
    let node_args = ["nik", "ros2", "ik", urdf, "--model", "m.nikm"];
    let posed = model(&robot, Target::Pose);
    let placed = model(&robot, Target::Position);
    use SolverKind::{Cascade, Global};
    for (args, model, expected) in [
        (&node_args[..4], None, [Global, Global]),
        (&node_args[..], Some(&posed), [Global, Cascade]),
        (&node_args[..], Some(&placed), [Cascade, Global]),
    ] {
        let [position, pose] = node(args, model);
        assert_eq!(
            [position, pose],
            [
                SolverSettings::defaults(expected[0], Target::Position),
                SolverSettings::defaults(expected[1], Target::Pose)
            ],
            "{args:?}, expected {expected:?}"
        );
    }
}

#[test]
fn the_same_flags_give_the_same_settings_everywhere_they_exist() {
    let urdf = SIX_AXIS;
    let flags = [
        "--refine",
        "5",
        "--tolerance",
        "1e-6",
        "--orientation-tolerance",
        "1e-5",
    ];
    let mut ik_args = vec![
        "nik",
        "ik",
        urdf,
        "--target",
        "0.3,0.1,0.4",
        "--orientation",
        "0,0,0,1",
        "--solver",
        "cascade",
        "--model",
        "m.nikm",
    ];
    ik_args.extend(flags);
    let from_ik = ik(&ik_args, SolverKind::Cascade, true);
    assert_eq!(
        (from_ik.refine, from_ik.tolerance_m, from_ik.tolerance_rad),
        (5, 1e-6, 1e-5)
    );
    let mut node_args = vec!["nik", "ros2", "ik", urdf, "--model", "m.nikm"];
    node_args.extend(flags);
    let robot = six_axis();
    let [_, from_node] = node(&node_args, Some(&model(&robot, Target::Pose)));
    assert_eq!(from_node, from_ik);
    // eval has --refine for the solvers (its --tolerance judges answers).
    let from_eval = eval(
        &[
            "nik", "eval", urdf, "--solver", "cascade", "--model", "m.nikm", "--refine", "5",
        ],
        SolverKind::Cascade,
        Target::Pose,
    );
    let from_ik = ik(&ik_args[..ik_args.len() - 4], SolverKind::Cascade, true);
    assert_eq!(from_eval, from_ik);
}

#[test]
fn the_node_and_nik_ik_give_the_same_answers_bit_for_bit() {
    // Pose targets through the learned pose cascade, and position targets
    // through `global`, from starts near and far.
    let robot = six_axis();
    let posed = model(&robot, Target::Pose);
    let [position, pose] = node(
        &["nik", "ros2", "ik", SIX_AXIS, "--model", "m.nikm"],
        Some(&posed),
    );
    let mut node_pose = nik_infer::build(&robot, Some(&posed), &pose).unwrap();
    let mut node_position = nik_infer::build(&robot, Some(&posed), &position).unwrap();
    let ik_pose_settings = ik(
        &[
            "nik",
            "ik",
            SIX_AXIS,
            "--target",
            "0,0,0",
            "--orientation",
            "0,0,0,1",
            "--solver",
            "cascade",
            "--model",
            "m.nikm",
        ],
        SolverKind::Cascade,
        true,
    );
    let ik_position_settings = ik(
        &[
            "nik", "ik", SIX_AXIS, "--target", "0,0,0", "--solver", "global",
        ],
        SolverKind::Global,
        false,
    );
    let mut ik_pose = crate::solvers::build(&robot, Some(&posed), &ik_pose_settings).unwrap();
    let mut ik_position = crate::solvers::build(&robot, None, &ik_position_settings).unwrap();
    let mut rng = nik_infer::SplitMix64::new(11);
    let mut draw = || -> Vec<f64> { robot.limits().map(|(lo, hi)| rng.uniform(lo, hi)).collect() };
    for _ in 0..20 {
        let (goal, start) = (draw(), draw());
        let target: Pose = robot.fk_pose(&goal).unwrap();
        let a = node_pose.solve_pose(&target, &start).unwrap();
        let b = ik_pose.solve_pose(&target, &start).unwrap();
        assert_eq!(a.0, b.0);
        assert_eq!(a.1, b.1);
        assert_eq!(node_pose.stage(), ik_pose.stage());
        let a = node_position.solve(target.translation, &start).unwrap();
        let b = ik_position.solve(target.translation, &start).unwrap();
        assert_eq!(a, b);
    }
}
