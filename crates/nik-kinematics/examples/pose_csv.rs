//! nik's side of the pose-IK peer benchmark (scripts/bench-pose-ik.sh):
//! the poses, warm and cold starts that scripts/peers/pose_ik_peers.py drew
//! for the peers, solved by nik, one JSON line per run:
//!
//!   cargo run --release -p nik-kinematics --example pose_csv -- ARM.urdf TIP POSES.csv [LABEL]
//!
//! The CSV's columns: `x,y,z,qx,qy,qz,qw`, then `warm_<joint>` and
//! `cold_<joint>` for every joint of the chain (the names must be the
//! chain's, in its order); other columns are ignored. Warm: [`PoseDls`]
//! from `warm_*` at 1e-9 m / 1e-9 rad. Cold: [`Global`] (defaults:
//! 1e-5 m / 1e-4 rad, seeded stratified restarts) from `cold_*`. Every
//! solve is timed alone; success is judged by nik's FK (position error and
//! rotation angle within the run's tolerances, joints inside the limits),
//! and the solver's `converged` flag is checked to agree with it.

use std::time::Instant;

use nik_kinematics::transform::angle_between;
use nik_kinematics::{
    Chain, Global, GlobalConfig, Kinematics, Pose, PoseDls, PoseDlsConfig, Solver, distance,
};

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
    if args.len() < 4 {
        panic!("usage: pose_csv ARM.urdf TIP POSES.csv [LABEL]");
    }
    let chain =
        Chain::from_urdf_file(std::path::Path::new(&args[1]), None, Some(&args[2])).unwrap();
    let label = args.get(4).cloned().unwrap_or_else(|| chain.name().into());
    let rows = read(&args[3], &chain);
    let n = chain.dof();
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
    let inside = |q: &[f64]| {
        (0..n).all(|i| {
            let (lo, hi) = chain.limits(i);
            q[i] >= lo - 1e-9 && q[i] <= hi + 1e-9
        })
    };
    let mut out = vec![0.0; n];
    for (mode, solver, tol, name) in [
        ("cold", &mut cold as &mut dyn Solver, cold_tol, "nik-global"),
        (
            "warm",
            &mut warm as &mut dyn Solver,
            warm_tol,
            "nik-pose-dls",
        ),
    ] {
        let mut times = Vec::with_capacity(rows.len());
        let (mut ok, mut iterations) = (0usize, 0usize);
        for r in &rows {
            let from = if mode == "warm" { &r.warm } else { &r.cold };
            let t0 = Instant::now();
            let info = solver.solve_pose_into(&r.target, from, &mut out).unwrap();
            times.push(t0.elapsed().as_secs_f64() * 1e6);
            let got = chain.fk_pose(&out).unwrap();
            let hit = distance(got.translation, r.target.translation) <= tol.0
                && angle_between(&got.rotation, &r.target.rotation) <= tol.1
                && inside(&out);
            assert_eq!(hit, info.converged, "{mode} from {from:?}: {info:?}");
            if !hit && std::env::var_os("NIK_SHOW_MISSES").is_some() {
                eprintln!("{label} {mode} miss from {from:?}: {info:?}");
            }
            ok += hit as usize;
            iterations += info.iterations;
        }
        times.sort_by(f64::total_cmp);
        let m = rows.len();
        println!(
            "{{\"arm\": \"{label}\", \"solver\": \"{name}\", \"mode\": \"{mode}\", \"n\": {m}, \
             \"tol_m\": {:e}, \"tol_rad\": {:e}, \"solved\": {ok}, \"success_rate\": {}, \
             \"median_us\": {:.3}, \"p99_us\": {:.3}, \"mean_iterations\": {:.2}}}",
            tol.0,
            tol.1,
            ok as f64 / m as f64,
            times[m / 2],
            times[m * 99 / 100],
            iterations as f64 / m as f64,
        );
    }
}
