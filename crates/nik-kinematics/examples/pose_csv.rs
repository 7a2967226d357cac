//! nik's side of the pose-IK peer benchmark (scripts/bench-pose-ik.sh):
//! the poses, warm and cold starts that scripts/peers/pose_ik_peers.py drew
//! for the peers, solved by nik, every answer written to a CSV that the
//! peers' script judges with Pinocchio's FK exactly as it judges the peers:
//!
//!   cargo run --release -p nik-kinematics --example pose_csv -- \
//!       ARM.urdf TIP POSES.csv ANSWERS.csv
//!
//! POSES.csv's columns: `x,y,z,qx,qy,qz,qw`, then `warm_<joint>` and
//! `cold_<joint>` for every joint of the chain (the names must be the
//! chain's, in its order); other columns are ignored. Runs: cold,
//! [`Global`] (defaults: 1e-5 m / 1e-4 rad, seeded stratified restarts)
//! from `cold_*` (`nik-global`); warm, [`PoseDls`] from `warm_*` at
//! 1e-9 m / 1e-9 rad (`nik-pose-dls`). Plain f64 arithmetic, no SIMD
//! kernel.
//!
//! ANSWERS.csv: a first line `# {json}` (what ran), then the header
//! `solver,mode,pose,time_us,claimed,iterations,q_<joint>...` and one row
//! per solve: the pose's row number (0-based), the solve's wall time alone
//! (µs), the solver's own `converged` flag (1 or 0: the judge counts where
//! it disagrees with Pinocchio), its iterations and the answer's joints.
//! Nothing is judged here: nik's FK is not the oracle.

use std::fmt::Write as _;
use std::time::Instant;

use nik_kinematics::{Chain, Global, GlobalConfig, Pose, PoseDls, PoseDlsConfig, Solver};

struct Row {
    target: Pose,
    warm: Vec<f64>,
    cold: Vec<f64>,
}

fn read(path: &str, chain: &Chain) -> Vec<Row> {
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
        chain
            .joints()
            .iter()
            .map(|j| col(&format!("{prefix}_{}", j.name)))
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

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if args.len() != 5 {
        eprintln!("usage: pose_csv ARM.urdf TIP POSES.csv ANSWERS.csv");
        std::process::exit(2);
    }
    let chain =
        Chain::from_urdf_file(std::path::Path::new(&args[1]), None, Some(&args[2])).unwrap();
    let rows = read(&args[3], &chain);
    let warm_tol = (1e-9, 1e-9);
    let mut warm = PoseDls::new(
        chain.clone(),
        PoseDlsConfig {
            position_tolerance: warm_tol.0,
            orientation_tolerance: warm_tol.1,
            ..PoseDlsConfig::default()
        },
    );
    let config = GlobalConfig::default();
    let cold_tol = (
        config.local.position_tolerance,
        config.local.orientation_tolerance,
    );
    let mut cold = Global::new(chain.clone(), config).unwrap();
    let mut text = format!(
        "# {{\"program\": \"pose_csv\", \"kernel\": \"f64 scalar\", \"cold_tol\": [{:e}, {:e}], \
         \"warm_tol\": [{:e}, {:e}]}}\nsolver,mode,pose,time_us,claimed,iterations",
        cold_tol.0, cold_tol.1, warm_tol.0, warm_tol.1
    );
    for j in chain.joints() {
        write!(text, ",q_{}", j.name).unwrap();
    }
    text.push('\n');
    let mut out = vec![0.0; chain.dof()];
    for (mode, solver, name) in [
        ("cold", &mut cold as &mut dyn Solver, "nik-global"),
        ("warm", &mut warm as &mut dyn Solver, "nik-pose-dls"),
    ] {
        for (i, r) in rows.iter().enumerate() {
            let from = if mode == "warm" { &r.warm } else { &r.cold };
            let t0 = Instant::now();
            let info = solver.solve_pose_into(&r.target, from, &mut out).unwrap();
            let us = t0.elapsed().as_secs_f64() * 1e6;
            write!(
                text,
                "{name},{mode},{i},{us:.3},{},{}",
                info.converged as u8, info.iterations
            )
            .unwrap();
            for q in &out {
                write!(text, ",{q}").unwrap();
            }
            text.push('\n');
        }
    }
    std::fs::write(&args[4], text).unwrap_or_else(|e| panic!("{}: {e}", args[4]));
}
