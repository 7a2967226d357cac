//! nik's side of the pose-IK peer benchmark (scripts/bench-pose-ik.sh):
//! the poses, warm and cold starts that scripts/peers/pose_ik_peers.py drew
//! for the peers, solved by nik, every answer written to a CSV that the
//! peers' script judges with Pinocchio's FK exactly as it judges the peers:
//!
//!   cargo run --release -p nik-train --example pose_csv -- \
//!       ARM.urdf TIP POSES.csv ANSWERS.csv
//!
//! POSES.csv and ANSWERS.csv are `pose_rows`'s (shared with
//! pose_model_csv). Runs, both built by the solver registry as `nik ik
//! --solver S --tolerance M --orientation-tolerance RAD` builds them: cold,
//! `global` at 1e-5 m / 1e-4 rad (seeded stratified restarts) from
//! `cold_*` (`nik-global`); warm, `dls` at 1e-9 m / 1e-9 rad from
//! `warm_*` (`nik-pose-dls`). Plain f64 arithmetic, no SIMD kernel.
//! ANSWERS.csv's first line is `# {json}` (what ran). Nothing is judged
//! here: nik's FK is not the oracle.

mod pose_rows;

use std::time::Instant;

use nik_infer::{SolverKind, SolverOptions, SolverSettings, Target};
use nik_kinematics::Robot;

/// `kind` on full poses as the registry builds it, at `(m, rad)`.
fn settings(kind: SolverKind, (m, rad): (f64, f64)) -> SolverSettings {
    let options = SolverOptions {
        tolerance_m: Some(m),
        tolerance_rad: Some(rad),
        ..SolverOptions::default()
    };
    SolverSettings::new(kind, Target::Pose, &options).unwrap()
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if args.len() != 5 {
        eprintln!("usage: pose_csv ARM.urdf TIP POSES.csv ANSWERS.csv");
        std::process::exit(2);
    }
    let robot = Robot::from_urdf_file(std::path::Path::new(&args[1]), None, Some(&args[2]))
        .unwrap_or_else(|e| panic!("{}: {e}", args[1]));
    let rows = pose_rows::read(&args[3], &robot);
    let (warm_tol, cold_tol) = ((1e-9, 1e-9), (1e-5, 1e-4));
    let mut warm = nik_infer::build(&robot, None, &settings(SolverKind::Dls, warm_tol)).unwrap();
    let mut cold = nik_infer::build(&robot, None, &settings(SolverKind::Global, cold_tol)).unwrap();
    let mut text = format!(
        "# {{\"program\": \"pose_csv\", \"kernel\": \"f64 scalar\", \"cold_tol\": [{:e}, {:e}], \
         \"warm_tol\": [{:e}, {:e}]}}\n",
        cold_tol.0, cold_tol.1, warm_tol.0, warm_tol.1
    );
    text.push_str(&pose_rows::header(&robot));
    let mut out = vec![0.0; robot.dof()];
    for (mode, solver, name) in [
        ("cold", &mut cold, "nik-global"),
        ("warm", &mut warm, "nik-pose-dls"),
    ] {
        for (i, r) in rows.iter().enumerate() {
            let from = if mode == "warm" { &r.warm } else { &r.cold };
            let t0 = Instant::now();
            let info = solver.solve_pose_into(&r.target, from, &mut out).unwrap();
            let us = t0.elapsed().as_secs_f64() * 1e6;
            pose_rows::answer(&mut text, (name, mode), i, us, &info, &out);
        }
    }
    std::fs::write(&args[4], text).unwrap_or_else(|e| panic!("{}: {e}", args[4]));
}
