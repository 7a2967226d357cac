//! nik's learned pose IK on the pose-IK peer benchmark's poses
//! (scripts/bench-pose-ik.sh), every answer written to a CSV that the
//! peers' script judges with Pinocchio's FK exactly as it judges the peers:
//!
//!   cargo run --release -p nik-train --example pose_model_csv -- \
//!       ARM.urdf TIP (MODEL.nikm | --table TABLE.f64) POSES.csv ANSWERS.csv [POSES.csv ANSWERS.csv ...]
//!   cargo run --release -p nik-train --example pose_model_csv -- ARM.urdf TIP --grow ROWS TABLE.f64
//!   cargo run --release -p nik-train --example pose_model_csv -- --kernel
//!
//! `--grow ROWS TABLE.f64` learns a cold-start table for an arm without a
//! model and writes it (row-major little-endian f64): [`grow_table`] with
//! [`TableConfig::for_rows`] at seed 0, the table `nik train --cold-start`
//! stores in a model trained with the default seed. The sitting grows it on every core before
//! the timed runs, which then load it with `--table`.
//!
//! (`--kernel` prints the network kernel this process would use:
//! `nik_infer::Kernel::from_env()`, i.e. `NIK_KERNEL` or the best this CPU
//! runs.) POSES.csv and ANSWERS.csv are `pose_rows`'s (shared with pose_csv).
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

mod pose_rows;

use std::fmt::Write as _;
use std::time::Instant;

use nik_infer::{
    ColdStart, ColdTable, Kernel, Model, Network, SolverKind, SolverOptions, SolverSettings, Target,
};
use nik_kinematics::{GlobalConfig, Robot, Solver};
use nik_train::{TableConfig, grow_table};

/// `kind` on full poses as the registry builds it, at `(m, rad)`: the
/// solver `nik ik --solver KIND --tolerance M --orientation-tolerance RAD`
/// runs.
fn settings(kind: SolverKind, (m, rad): (f64, f64), refine: Option<usize>) -> SolverSettings {
    let options = SolverOptions {
        tolerance_m: Some(m),
        tolerance_rad: Some(rad),
        refine,
        ..SolverOptions::default()
    };
    SolverSettings::new(kind, Target::Pose, &options).unwrap()
}

/// The cold start's tolerances: the judge's (1e-5 m, 1e-4 rad).
const COLD_TOL: (f64, f64) = (1e-5, 1e-4);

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
    let (model, joints, table_source) = if from_table {
        let bytes = std::fs::read(&args[4]).unwrap_or_else(|e| panic!("{}: {e}", args[4]));
        let joints: Vec<f64> = bytes
            .chunks_exact(8)
            .map(|b| f64::from_le_bytes(b.try_into().unwrap()))
            .collect();
        (None, joints, "grown")
    } else {
        let model = Model::load(std::path::Path::new(&args[3]))
            .unwrap_or_else(|e| panic!("{}: {e}", args[3]));
        model.check_robot(&robot).unwrap();
        let joints = model
            .cold_start_joints
            .as_ref()
            .unwrap_or_else(|| panic!("{}: no cold-start table", args[3]))
            .iter()
            .map(|&v| v as f64)
            .collect();
        (Some(model), joints, "model")
    };
    // `cold` as the registry builds it, over this table.
    let cold_settings = settings(SolverKind::Cold, COLD_TOL, None);
    let table = ColdTable::new(&robot, &joints).unwrap();
    let mut cold = nik_infer::cold_start(&robot, table, &cold_settings).unwrap();
    for pair in pairs.chunks(2) {
        let rows = pose_rows::read(&pair[0], &robot);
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
        &TableConfig::for_rows(rows, 0),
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
    rows: &[pose_rows::Row],
    answers: &str,
) {
    let n = robot.dof();
    let mut body = pose_rows::header(robot);
    let mut out = vec![0.0; n];

    let cold_tol = COLD_TOL;
    // The sittings before the registry ran GlobalConfig's defaults: the
    // registry's `cold` at the judge's tolerances is that same solver.
    assert_eq!(
        settings(SolverKind::Cold, COLD_TOL, None).global,
        GlobalConfig::default(),
        "the registry's cold at 1e-5 m / 1e-4 rad is the benchmarked cold start"
    );
    let mut table = 0usize;
    for (i, r) in rows.iter().enumerate() {
        let t0 = Instant::now();
        let info = cold.solve_pose_into(&r.target, &r.cold, &mut out).unwrap();
        let us = t0.elapsed().as_secs_f64() * 1e6;
        table += (cold.stage() == Some("table")) as usize;
        pose_rows::answer(&mut body, ("nik-cold", "cold"), i, us, &info, &out);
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
            let build = |kind, tol, refine| {
                nik_infer::build(robot, Some(model), &settings(kind, tol, refine)).unwrap()
            };
            let mut net = build(SolverKind::NetRefine, warm_tol, Some(refine));
            let mut alone = build(SolverKind::Net, net_tol, None);
            write!(
                meta,
                ", \"kernel\": \"{}\", \"refine\": {refine}, \"warm_tol\": [{:e}, {:e}], \
                 \"net_tol\": [{:e}, {:e}]",
                Network::new(model).kernel(),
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
                    pose_rows::answer(&mut body, (name, "warm"), i, us, &info, &out);
                }
            }
        }
    }
    let text = format!("# {{{meta}}}\n{body}");
    std::fs::write(answers, text).unwrap_or_else(|e| panic!("{answers}: {e}"));
}
