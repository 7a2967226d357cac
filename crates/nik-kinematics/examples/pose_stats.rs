//! Success rate and time of the pose solvers on random reachable poses of
//! a URDF chain (what issue 13's targets measure):
//!
//!   cargo run --release -p nik-kinematics --example pose_stats -- ARM.urdf [TIP] [N] [SEED]
//!
//! Warm: PoseDls from a start within 0.1 rad (per joint, uniform) of the
//! joints that made the pose, tolerances 1e-9 m / 1e-9 rad. Cold: Global
//! (64 seeded stratified restarts) from the middle of the limits,
//! 1e-5 m / 1e-4 rad. Success is judged by FK, not by the solver's flag
//! (and the two are checked to agree). `NIK_SHOW_MISSES=1` prints each
//! miss with its start.

use std::time::Instant;

use nik_kinematics::transform::angle_between;
use nik_kinematics::{
    Chain, Global, GlobalConfig, Kinematics, PoseDls, PoseDlsConfig, Solver, distance,
};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let path = args
        .get(1)
        .expect("usage: pose_stats ARM.urdf [TIP] [N] [SEED]");
    let tip = args.get(2).filter(|t| *t != "-").map(String::as_str);
    let n_poses: usize = args.get(3).map_or(1000, |v| v.parse().unwrap());
    let seed: u64 = args.get(4).map_or(0, |v| v.parse().unwrap());
    let chain = Chain::from_urdf_file(std::path::Path::new(path), None, tip).unwrap();
    let n = chain.dof();
    let mut rng = nik_rng::SplitMix64::new(seed);
    let mut warm = PoseDls::new(
        chain.clone(),
        PoseDlsConfig {
            position_tolerance: 1e-9,
            orientation_tolerance: 1e-9,
            ..PoseDlsConfig::default()
        },
    );
    let mut cold = Global::new(chain.clone(), GlobalConfig::default()).unwrap();
    let mid: Vec<f64> = (0..n)
        .map(|i| {
            let (lo, hi) = chain.limits(i);
            0.5 * (lo + hi)
        })
        .collect();
    let mut out = vec![0.0; n];
    let (mut tw, mut tc) = (Vec::new(), Vec::new());
    let (mut okw, mut okc) = (0, 0);
    for _ in 0..n_poses {
        let q: Vec<f64> = (0..n)
            .map(|i| {
                let (lo, hi) = chain.limits(i);
                rng.uniform(lo, hi)
            })
            .collect();
        let target = chain.fk_pose(&q).unwrap();
        let start: Vec<f64> = (0..n)
            .map(|i| {
                let (lo, hi) = chain.limits(i);
                (q[i] + rng.uniform(-0.1, 0.1)).clamp(lo, hi)
            })
            .collect();
        for (solver, from, tol, times, ok) in [
            (
                &mut warm as &mut dyn Solver,
                &start,
                (1e-9, 1e-9),
                &mut tw,
                &mut okw,
            ),
            (
                &mut cold as &mut dyn Solver,
                &mid,
                (1e-5, 1e-4),
                &mut tc,
                &mut okc,
            ),
        ] {
            let t0 = Instant::now();
            let info = solver.solve_pose_into(&target, from, &mut out).unwrap();
            times.push(t0.elapsed().as_secs_f64() * 1e6);
            let got = chain.fk_pose(&out).unwrap();
            let hit = distance(got.translation, target.translation) <= tol.0
                && angle_between(&got.rotation, &target.rotation) <= tol.1;
            assert_eq!(hit, info.converged, "{info:?}");
            if !hit && std::env::var_os("NIK_SHOW_MISSES").is_some() {
                eprintln!("miss from {from:?}: {info:?}");
            }
            *ok += hit as usize;
        }
    }
    for (name, times, ok) in [("warm", &mut tw, okw), ("cold", &mut tc, okc)] {
        times.sort_by(f64::total_cmp);
        println!(
            "{} {name}: {ok}/{n_poses} ({:.2} %), median {:.1} us, p99 {:.1} us",
            chain.tip_link(),
            100.0 * ok as f64 / n_poses as f64,
            times[times.len() / 2],
            times[times.len() * 99 / 100]
        );
    }
}
