//! nik's learned pose IK on the pose-IK peer benchmark's poses
//! (scripts/bench-pose-ik.sh), every answer written to a CSV that the
//! peers' script judges with Pinocchio's FK exactly as it judges the peers:
//!
//!   cargo run --release -p nik-infer --example pose_model_csv -- \
//!       ARM.urdf TIP (MODEL.nikm | --table TABLE.f64) POSES.csv ANSWERS.csv [POSES.csv ANSWERS.csv ...]
//!   cargo run --release -p nik-infer --example pose_model_csv -- ARM.urdf TIP --grow ROWS TABLE.f64
//!   cargo run --release -p nik-infer --example pose_model_csv -- --kernel
//!
//! `--grow ROWS TABLE.f64` learns a cold-start table for an arm without a
//! model and writes it (row-major little-endian f64): [`grow_table`] with
//! [`TableConfig`]'s defaults but `rows` (seed 0, a quarter of the rows
//! probed per round), the table `nik train --cold-start` stores in a model
//! trained with the default seed. The sitting grows it on every core before
//! the timed runs, which then load it with `--table`.
//!
//! (`--kernel` prints the network kernel this process would use:
//! `nik_infer::Kernel::from_env()`, i.e. `NIK_KERNEL` or the best this CPU
//! runs.) POSES.csv is pose_csv's (nik-kinematics' example):
//! `x,y,z,qx,qy,qz,qw`, then `warm_<joint>` and `cold_<joint>` per joint.
//! Runs:
//!
//! - `nik-cold` (cold, 1e-5 m / 1e-4 rad): the learned cold start
//!   ([`ColdStart`]: the model's table, or one grown here with `--grow`)
//!   from the `cold_*` joints, fallback included; the first line records
//!   the share the table alone solved (`table_share`).
//! - with a pose network, `nik-net+refine` (warm, 1e-9 / 1e-9): the
//!   network from `warm_*`, then [`PoseDls`](nik_kinematics::PoseDls)
//!   steps (the refinement `nik ik --solver net+refine` runs, more steps
//!   allowed so that a rare slow one still counts: `refine` in the first
//!   line), and `nik-net` (warm, the network alone, `nik ik --solver net`;
//!   judged at 1 mm and 0.5°).
//!
//! ANSWERS.csv: a first line `# {json}` (what ran: kernel, table size and
//! share, refine steps, tolerances), then the header
//! `solver,mode,pose,time_us,claimed,iterations,q_<joint>...` and one row
//! per solve (pose row number, wall time alone in µs, the solver's own
//! `converged` flag at the run's tolerances, iterations, joints). Nothing
//! is judged here: nik's FK is not the oracle.

use std::fmt::Write as _;
use std::time::Instant;

use nik_infer::{
    ColdStage, ColdStart, ColdTable, Kernel, Model, NetSolver, TableConfig, grow_table,
};
use nik_kinematics::{GlobalConfig, Pose, PoseSolveInfo, Robot, Solver};

struct Row {
    target: Pose,
    warm: Vec<f64>,
    cold: Vec<f64>,
}

fn read(path: &str, robot: &Robot) -> Vec<Row> {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{path}: {e}"));
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().expect("a header").split(',').collect();
    let col = |name: &str| {
        header
            .iter()
            .position(|h| *h == name)
            .unwrap_or_else(|| panic!("{path}: no column {name}"))
    };
    let pose_cols: Vec<usize> = ["x", "y", "z", "qx", "qy", "qz", "qw"]
        .iter()
        .map(|c| col(c))
        .collect();
    let joint_cols = |prefix: &str| -> Vec<usize> {
        robot
            .joint_names()
            .iter()
            .map(|j| col(&format!("{prefix}_{j}")))
            .collect()
    };
    let (warm_cols, cold_cols) = (joint_cols("warm"), joint_cols("cold"));
    lines
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|s| s.trim().parse().unwrap()).collect();
            let p = |i: usize| v[pose_cols[i]];
            Row {
                target: Pose::from_quaternion([p(0), p(1), p(2)], [p(3), p(4), p(5), p(6)])
                    .unwrap(),
                warm: warm_cols.iter().map(|&c| v[c]).collect(),
                cold: cold_cols.iter().map(|&c| v[c]).collect(),
            }
        })
        .collect()
}

/// One answer row of ANSWERS.csv.
fn answer(
    text: &mut String,
    run: (&str, &str),
    i: usize,
    us: f64,
    info: &PoseSolveInfo,
    q: &[f64],
) {
    let (name, mode) = run;
    write!(
        text,
        "{name},{mode},{i},{us:.3},{},{}",
        info.converged as u8, info.iterations
    )
    .unwrap();
    for v in q {
        write!(text, ",{v}").unwrap();
    }
    text.push('\n');
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if args.len() == 2 && args[1] == "--kernel" {
        match Kernel::from_env() {
            Ok(k) => println!("{k}"),
            Err(e) => {
                eprintln!("{e}");
                std::process::exit(1);
            }
        }
        return;
    }
    let usage = "usage: pose_model_csv ARM.urdf TIP (MODEL.nikm | --table TABLE.f64) POSES.csv ANSWERS.csv [POSES.csv ANSWERS.csv ...]\n       pose_model_csv ARM.urdf TIP --grow ROWS TABLE.f64\n       pose_model_csv --kernel";
    if args.len() < 5 {
        eprintln!("{usage}");
        std::process::exit(2);
    }
    let robot = Robot::from_urdf_file(std::path::Path::new(&args[1]), None, Some(&args[2]))
        .unwrap_or_else(|e| panic!("{}: {e}", args[1]));
    if args[3] == "--grow" {
        if args.len() != 6 {
            eprintln!("{usage}");
            std::process::exit(2);
        }
        grow(&robot, args[4].parse().expect("ROWS"), &args[5]);
        return;
    }
    let from_table = args[3] == "--table";
    let pairs = &args[if from_table { 5 } else { 4 }..];
    if pairs.is_empty() || !pairs.len().is_multiple_of(2) {
        eprintln!("{usage}");
        std::process::exit(2);
    }
    let (model, mut cold, table_source) = if from_table {
        let bytes = std::fs::read(&args[4]).unwrap_or_else(|e| panic!("{}: {e}", args[4]));
        let joints: Vec<f64> = bytes
            .chunks_exact(8)
            .map(|b| f64::from_le_bytes(b.try_into().unwrap()))
            .collect();
        let table = ColdTable::new(&robot, &joints).unwrap();
        let cold = ColdStart::new(
            &robot,
            table,
            nik_infer::COLD_CANDIDATES,
            GlobalConfig::default(),
        )
        .unwrap();
        (None, cold, "grown")
    } else {
        let model = Model::load(std::path::Path::new(&args[3]))
            .unwrap_or_else(|e| panic!("{}: {e}", args[3]));
        model.check_robot(&robot).unwrap();
        let cold = ColdStart::from_model(&model, &robot, GlobalConfig::default()).unwrap();
        (Some(model), cold, "model")
    };
    for pair in pairs.chunks(2) {
        let rows = read(&pair[0], &robot);
        run(
            &robot,
            model.as_ref(),
            &mut cold,
            table_source,
            &rows,
            &pair[1],
        );
    }
}

/// Grows the cold-start table `nik train --cold-start` learns with the
/// default seed (`rows` rows) and writes its joints to `out` (row-major
/// little-endian f64), printing one JSON line: rows, held-out success,
/// seconds.
fn grow(robot: &Robot, rows: usize, out: &str) {
    let t0 = Instant::now();
    let grown = grow_table(
        robot,
        &TableConfig {
            rows,
            probes_per_round: rows / 4,
            ..TableConfig::default()
        },
        &mut |have, failures| eprintln!("table {have} rows: {failures} probes failed"),
    )
    .unwrap();
    let bytes: Vec<u8> = grown.joints.iter().flat_map(|v| v.to_le_bytes()).collect();
    std::fs::write(out, bytes).unwrap_or_else(|e| panic!("{out}: {e}"));
    println!(
        "{{\"rows\": {rows}, \"seed\": 0, \"held_out_success\": {}, \"seconds\": {:.1}}}",
        grown.held_out_success,
        t0.elapsed().as_secs_f64()
    );
}

/// Every run on one poses file, written to `answers`.
fn run(
    robot: &Robot,
    model: Option<&Model>,
    cold: &mut ColdStart,
    table_source: &str,
    rows: &[Row],
    answers: &str,
) {
    let n = robot.dof();
    let mut body = String::from("solver,mode,pose,time_us,claimed,iterations");
    for j in robot.joint_names() {
        write!(body, ",q_{j}").unwrap();
    }
    body.push('\n');
    let mut out = vec![0.0; n];

    let cold_tol = (1e-5, 1e-4);
    let config = GlobalConfig::default();
    assert_eq!(
        (
            config.local.position_tolerance,
            config.local.orientation_tolerance
        ),
        cold_tol,
        "the cold start's tolerances are GlobalConfig's defaults"
    );
    let mut table = 0usize;
    for (i, r) in rows.iter().enumerate() {
        let t0 = Instant::now();
        let info = cold.solve_pose_into(&r.target, &r.cold, &mut out).unwrap();
        let us = t0.elapsed().as_secs_f64() * 1e6;
        table += (cold.last_stage() == Some(ColdStage::Table)) as usize;
        answer(&mut body, ("nik-cold", "cold"), i, us, &info, &out);
    }
    let share = table as f64 / rows.len().max(1) as f64;
    let mut meta = format!(
        "\"program\": \"pose_model_csv\", \"table_rows\": {}, \"table_share\": {share}, \
         \"table_source\": \"{table_source}\", \"cold_tol\": [{:e}, {:e}]",
        cold.table().rows(),
        cold_tol.0,
        cold_tol.1
    );

    match model.filter(|m| m.target() == nik_infer::Target::Pose) {
        None => meta.push_str(", \"kernel\": \"none (no pose network)\""),
        Some(model) => {
            let warm_tol = (1e-9, 1e-9);
            let net_tol = (1e-3, 0.5f64.to_radians());
            let refine = 8;
            let mut net = NetSolver::for_robot(model, robot, refine)
                .unwrap()
                .with_tolerances(warm_tol.0, warm_tol.1)
                .unwrap();
            let mut alone = NetSolver::for_robot(model, robot, 0)
                .unwrap()
                .with_tolerances(net_tol.0, net_tol.1)
                .unwrap();
            write!(
                meta,
                ", \"kernel\": \"{}\", \"refine\": {refine}, \"warm_tol\": [{:e}, {:e}], \
                 \"net_tol\": [{:e}, {:e}]",
                net.network().kernel(),
                warm_tol.0,
                warm_tol.1,
                net_tol.0,
                net_tol.1
            )
            .unwrap();
            for (name, solver) in [("nik-net+refine", &mut net), ("nik-net", &mut alone)] {
                for (i, r) in rows.iter().enumerate() {
                    let t0 = Instant::now();
                    let info = solver
                        .solve_pose_into(&r.target, &r.warm, &mut out)
                        .unwrap();
                    let us = t0.elapsed().as_secs_f64() * 1e6;
                    answer(&mut body, (name, "warm"), i, us, &info, &out);
                }
            }
        }
    }
    let text = format!("# {{{meta}}}\n{body}");
    std::fs::write(answers, text).unwrap_or_else(|e| panic!("{answers}: {e}"));
}
