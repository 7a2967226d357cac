//! The pose solvers against independent oracles: FK→IK round trips of
//! full poses on URDF chains and a DH robot, every answer checked by FK
//! (not by the solver's report); the position DLS as the pose solver with
//! orientation weight 0, bit for bit; unreachable poses as failures; the
//! seeded stratified starts; the checks of targets and settings.

use nik_kinematics::transform::angle_between;
use nik_kinematics::{
    Chain, Dls, DlsConfig, Global, GlobalConfig, IkError, Kinematics, Pose, PoseDls, PoseDlsConfig,
    Solver, distance, preset,
};

mod common;
use common::{Rng, dh_robots, fixture, panda, six_axis};

/// Round trips: a random pose FK reached, solved from a start near the
/// answer (warm) or by the global solver (cold); every answer is checked
/// by FK, not by the solver's report.
fn round_trips<K: Kinematics + Clone>(k: &K, seed: u64, n_poses: usize) -> (usize, usize) {
    let mut rng = Rng(seed);
    let cfg = PoseDlsConfig {
        position_tolerance: 1e-9,
        orientation_tolerance: 1e-9,
        ..PoseDlsConfig::default()
    };
    let mut warm = PoseDls::new(k.clone(), cfg);
    let mut cold = Global::new(
        k.clone(),
        GlobalConfig {
            seed,
            ..GlobalConfig::default()
        },
    )
    .unwrap();
    let (mut warm_ok, mut cold_ok) = (0, 0);
    let n = k.dof();
    let home: Vec<f64> = (0..n)
        .map(|i| {
            let (lo, hi) = k.limits(i);
            0.5 * (lo + hi)
        })
        .collect();
    for _ in 0..n_poses {
        let q = rng.within(k);
        let target = k.fk_pose(&q).unwrap();
        let start: Vec<f64> = q
            .iter()
            .enumerate()
            .map(|(i, v)| {
                let (lo, hi) = k.limits(i);
                (v + 0.2 * (rng.unit() - 0.5)).clamp(lo, hi)
            })
            .collect();
        for (solver, tol, ok, from) in [
            (
                &mut warm as &mut dyn Solver,
                (1e-9, 1e-9),
                &mut warm_ok,
                &start,
            ),
            (
                &mut cold as &mut dyn Solver,
                (1e-5, 1e-4),
                &mut cold_ok,
                &home,
            ),
        ] {
            let (joints, info) = solver.solve_pose(&target, from).unwrap();
            let got = k.fk_pose(&joints).unwrap();
            let dp = distance(got.translation, target.translation);
            let da = angle_between(&got.rotation, &target.rotation);
            // The report is FK's truth, and the answer is inside the limits.
            assert!((dp - info.residual_m).abs() <= 1e-12, "{dp} vs {info:?}");
            assert!((da - info.residual_rad).abs() <= 1e-9, "{da} vs {info:?}");
            assert!(
                (0..n).all(|i| {
                    let (lo, hi) = k.limits(i);
                    joints[i] >= lo && joints[i] <= hi
                }),
                "{joints:?} outside the limits"
            );
            if info.converged {
                assert!(dp <= tol.0 && da <= tol.1, "converged but {dp} m, {da} rad");
                *ok += 1;
            } else {
                assert!(
                    dp > tol.0 || da > tol.1,
                    "not converged but within tolerance"
                );
            }
        }
    }
    (warm_ok, cold_ok)
}

#[test]
fn six_axis_round_trips_warm_and_cold() {
    let (warm, cold) = round_trips(&six_axis(), 11, 200);
    println!("six-axis: warm {warm}/200, cold {cold}/200");
    assert!(warm >= 198, "warm {warm}/200");
    assert!(cold >= 196, "cold {cold}/200");
}

#[test]
fn panda_round_trips_warm_and_cold() {
    let (warm, cold) = round_trips(&panda("panda_hand_tcp"), 12, 200);
    println!("panda: warm {warm}/200, cold {cold}/200");
    assert!(warm >= 198, "warm {warm}/200");
    assert!(cold >= 196, "cold {cold}/200");
}

#[test]
fn dh_robot_pose_round_trip_through_the_kinematics_trait() {
    // A 3-joint DH arm reaches only some orientations: take them from FK.
    let robot = preset("real").unwrap();
    let (warm, cold) = round_trips(&robot, 13, 100);
    assert!(warm >= 99 && cold >= 97, "warm {warm}, cold {cold}");
}

#[test]
fn the_position_dls_is_the_pose_solver_with_orientation_weight_0() {
    let mut rng = Rng(5);
    for robot in dh_robots() {
        let d = DlsConfig::default();
        let mut dls = Dls::new(&robot, d);
        let mut pose = PoseDls::new(
            robot.clone(),
            PoseDlsConfig {
                position_tolerance: d.tolerance,
                orientation_weight: 0.0,
                max_iterations: d.max_iterations,
                damping: d.damping,
                max_step: d.max_step,
                // Dls never steps off a limit it stalled on.
                limit_kicks: 0,
                ..PoseDlsConfig::default()
            },
        );
        for _ in 0..300 {
            let q = rng.within(&robot);
            let target = robot.fk(&q).unwrap();
            let start = rng.within(&robot);
            let a = dls.solve(target, &start).unwrap();
            let b = pose.solve(target, &start).unwrap();
            assert_eq!(a, b);
            // Weight 0 with a target orientation: the same joints, and the
            // orientation error is reported, not chased.
            let t = Pose::new(robot.fk_pose(&start).unwrap().rotation, target);
            let (joints, info) = pose.solve_pose(&t, &start).unwrap();
            assert_eq!(joints, a.joints);
            assert_eq!(info.converged, a.info.converged);
        }
    }
}

#[test]
fn unreachable_poses_are_failures_with_their_residuals() {
    let chain = six_axis();
    let mut global = Global::new(
        chain.clone(),
        GlobalConfig {
            restarts: 16,
            ..GlobalConfig::default()
        },
    )
    .unwrap();
    // 3 m up: beyond the arm's reach (about 1.4 m).
    let target = Pose::from_quaternion([0.0, 0.0, 3.0], [0.0, 0.0, 0.0, 1.0]).unwrap();
    let (joints, info) = global.solve_pose(&target, &[0.0; 6]).unwrap();
    assert!(!info.converged);
    let got = chain.fk_pose(&joints).unwrap();
    assert!((distance(got.translation, target.translation) - info.residual_m).abs() < 1e-12);
    assert!(info.residual_m > 1.0, "{info:?}");
    // Reachable position, orientation the wrist cannot give together
    // with the joint limits is still a failure, never a wrong "converged".
    let mut dls = PoseDls::new(chain.clone(), PoseDlsConfig::default());
    let q = [0.2, 0.3, -0.4, 0.5, 0.6, 0.7];
    let t = chain.fk_pose(&q).unwrap();
    let flipped = Pose::new(
        nik_kinematics::transform::rpy(std::f64::consts::PI, 0.0, 0.0),
        t.translation,
    );
    let (joints, info) = dls.solve_pose(&flipped, &[0.0; 6]).unwrap();
    let got = chain.fk_pose(&joints).unwrap();
    let ok = distance(got.translation, flipped.translation) <= 1e-5
        && angle_between(&got.rotation, &flipped.rotation) <= 1e-4;
    assert_eq!(info.converged, ok, "{info:?}");
}

#[test]
fn global_is_deterministic_for_a_seed_and_stratified() {
    let chain = panda("panda_hand_tcp");
    let cfg = GlobalConfig {
        restarts: 32,
        seed: 9,
        ..GlobalConfig::default()
    };
    let a = Global::new(chain.clone(), cfg).unwrap();
    let b = Global::new(chain.clone(), cfg).unwrap();
    let sa: Vec<Vec<f64>> = a.starts().map(|s| s.to_vec()).collect();
    let sb: Vec<Vec<f64>> = b.starts().map(|s| s.to_vec()).collect();
    assert_eq!(sa, sb);
    assert_eq!(sa.len(), 32);
    let other: Vec<Vec<f64>> = Global::new(chain.clone(), GlobalConfig { seed: 10, ..cfg })
        .unwrap()
        .starts()
        .map(|s| s.to_vec())
        .collect();
    assert_ne!(sa, other);
    // Latin hypercube: each joint has exactly one start in each of the 32 strata.
    for i in 0..chain.dof() {
        let (lo, hi) = chain.limits(i);
        let mut strata: Vec<usize> = sa
            .iter()
            .map(|s| (((s[i] - lo) / (hi - lo)) * 32.0).floor() as usize)
            .collect();
        strata.sort();
        assert_eq!(strata, (0..32).collect::<Vec<_>>(), "joint {i}");
    }
}

#[test]
fn pose_solvers_refuse_non_rotations() {
    let p = [0.1, 0.2, 0.3];
    // A target rotation that is no rotation is refused by every pose solver.
    let chain = six_axis();
    let skew = Pose::new([[1.0, 0.0, 0.0], [0.0, 2.0, 0.0], [0.0, 0.0, 1.0]], p);
    let mut dls = PoseDls::new(chain.clone(), PoseDlsConfig::default());
    assert!(matches!(
        dls.solve_pose(&skew, &[0.0; 6]),
        Err(IkError::BadRotation { .. })
    ));
    let mirror = Pose::new([[-1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]], p);
    let mut global = Global::new(chain, GlobalConfig::default()).unwrap();
    assert!(matches!(
        global.solve_pose(&mirror, &[0.0; 6]),
        Err(IkError::BadRotation { .. })
    ));
}

#[test]
fn position_only_solvers_refuse_pose_targets() {
    let robot = preset("sim").unwrap();
    let mut dls = Dls::new(&robot, DlsConfig::default());
    let t = Pose::from_quaternion([0.1, 0.2, 0.05], [0.0, 0.0, 0.0, 1.0]).unwrap();
    let err = dls.solve_pose(&t, robot.home()).unwrap_err();
    assert!(matches!(err, IkError::NotApplicable { .. }), "{err}");
}

#[test]
fn pose_config_is_validated() {
    let chain = six_axis();
    let t = chain.fk_pose(&[0.1; 6]).unwrap();
    for (field, cfg) in [
        (
            "position_tolerance",
            PoseDlsConfig {
                position_tolerance: 0.0,
                ..Default::default()
            },
        ),
        (
            "position_tolerance",
            PoseDlsConfig {
                position_tolerance: f64::INFINITY,
                ..Default::default()
            },
        ),
        (
            "orientation_tolerance",
            PoseDlsConfig {
                orientation_tolerance: f64::NAN,
                ..Default::default()
            },
        ),
        (
            "orientation_tolerance",
            PoseDlsConfig {
                orientation_tolerance: 4.0,
                ..Default::default()
            },
        ),
        (
            "position_weight",
            PoseDlsConfig {
                position_weight: 0.0,
                ..Default::default()
            },
        ),
        (
            "orientation_weight",
            PoseDlsConfig {
                orientation_weight: -1.0,
                ..Default::default()
            },
        ),
        (
            "max_iterations",
            PoseDlsConfig {
                max_iterations: 0,
                ..Default::default()
            },
        ),
        (
            "damping",
            PoseDlsConfig {
                damping: f64::NAN,
                ..Default::default()
            },
        ),
        (
            "max_step",
            PoseDlsConfig {
                max_step: 0.0,
                ..Default::default()
            },
        ),
    ] {
        let mut s = PoseDls::new(chain.clone(), cfg);
        match s.solve_pose(&t, &[0.0; 6]) {
            Err(IkError::Config { field: f, .. }) => assert_eq!(f, field),
            other => panic!("{field}: {other:?}"),
        }
        assert!(
            Global::new(
                chain.clone(),
                GlobalConfig {
                    local: cfg,
                    ..Default::default()
                }
            )
            .is_err()
        );
    }
}

/// UR5 (example-robot-data's kinematics) with the elbow folded against its
/// ±pi limit: the two warm starts (0.1 rad from the answer, clipped) that
/// the pose-IK benchmark (scripts/bench-pose-ik.sh, seed 1) missed before
/// the pose solver learnt to step a stalled joint off its limit. Without
/// the kicks the runs stall short of 1e-9; with them they converge, and
/// FK agrees.
#[test]
#[allow(clippy::approx_constant)] // 3.14159265359 is the URDF's elbow limit, not pi
fn a_warm_run_stalled_on_a_folded_elbow_limit_steps_off_it() {
    let path = fixture("ur5.urdf");
    let chain = Chain::from_urdf_file(&path, None, Some("tool0")).unwrap();
    // (target x, y, z, qx, qy, qz, qw; warm start)
    let cases: [([f64; 7], [f64; 6]); 2] = [
        (
            [
                0.023922183435020006,
                -0.0920255144702204,
                0.13324600593960756,
                0.7529307417230257,
                -0.17345480058506108,
                -0.4833480546103819,
                0.41156213191542584,
            ],
            [
                4.336873811740775,
                1.9169995806753404,
                3.14159265359,
                4.631966166494636,
                4.094423433113141,
                2.6469928978971167,
            ],
        ),
        (
            [
                0.12316694485603823,
                -0.01891537723013758,
                0.2021003459477267,
                -0.23453116559535875,
                0.09708690722556111,
                0.9073542926574979,
                0.3350782780274922,
            ],
            [
                -2.5936310780111222,
                3.910514602093575,
                -3.123203302605222,
                1.067571731713004,
                -2.102524877285891,
                -5.774851482329496,
            ],
        ),
    ];
    let cfg = PoseDlsConfig {
        position_tolerance: 1e-9,
        orientation_tolerance: 1e-9,
        ..PoseDlsConfig::default()
    };
    for (t, start) in cases {
        let target = Pose::from_quaternion([t[0], t[1], t[2]], [t[3], t[4], t[5], t[6]]).unwrap();
        let mut without = PoseDls::new(
            chain.clone(),
            PoseDlsConfig {
                limit_kicks: 0,
                ..cfg
            },
        );
        let (_, info) = without.solve_pose(&target, &start).unwrap();
        assert!(!info.converged, "{info:?}");
        let mut with = PoseDls::new(chain.clone(), cfg);
        let (q, info) = with.solve_pose(&target, &start).unwrap();
        assert!(info.converged, "{info:?}");
        let got = chain.fk_pose(&q).unwrap();
        assert!(distance(got.translation, target.translation) <= 1e-9);
        assert!(angle_between(&got.rotation, &target.rotation) <= 1e-9);
        for (i, v) in q.iter().enumerate() {
            let (lo, hi) = chain.limits(i);
            assert!((lo..=hi).contains(v));
        }
    }
}

/// The 6 rows of the pose Jacobian at `q` by forward differences of FK
/// (position, then the world rotation vector), an oracle independent of
/// the chain's analytic Jacobian.
fn jacobian_rows(chain: &Chain, q: &[f64]) -> Vec<Vec<f64>> {
    let h = 1e-6;
    let p0 = chain.fk_pose(q).unwrap();
    let mut rows = vec![vec![0.0; q.len()]; 6];
    for i in 0..q.len() {
        let mut qp = q.to_vec();
        qp[i] += h;
        let p = chain.fk_pose(&qp).unwrap();
        let w = nik_kinematics::transform::orientation_error(&p.rotation, &p0.rotation);
        for (r, row) in rows.iter_mut().enumerate() {
            row[i] = if r < 3 {
                (p.translation[r] - p0.translation[r]) / h
            } else {
                w[r - 3] / h
            };
        }
    }
    rows
}

/// `v` with the span of `rows` projected out (Gram–Schmidt).
fn without_rows(v: &[f64], rows: &[Vec<f64>]) -> Vec<f64> {
    let dot = |a: &[f64], b: &[f64]| -> f64 { a.iter().zip(b).map(|(x, y)| x * y).sum() };
    let mut basis: Vec<Vec<f64>> = Vec::new();
    for row in rows {
        let mut u = row.clone();
        for b in &basis {
            let d = dot(&u, b);
            u.iter_mut().zip(b).for_each(|(x, y)| *x -= d * y);
        }
        let len = dot(&u, &u).sqrt();
        u.iter_mut().for_each(|x| *x /= len);
        basis.push(u);
    }
    let mut out = v.to_vec();
    for b in &basis {
        let d = dot(&out, b);
        out.iter_mut().zip(b).for_each(|(x, y)| *x -= d * y);
    }
    out
}

/// `PoseDls::nearer` on Panda (7 joints): from a solution far from a
/// preferred posture, the moves keep the pose (checked by FK), never end
/// farther, and end where the self-motion cannot bring the joints nearer:
/// the part of `preferred - q` the pose does not see, computed here from
/// a finite-difference Jacobian and an SVD-free projection of our own, is
/// small unless a limit stops it.
#[test]
fn nearer_slides_a_redundant_solution_along_its_self_motion_to_the_preferred_posture() {
    let chain = panda("panda_hand_tcp");
    let n = chain.dof();
    let cfg = PoseDlsConfig {
        position_tolerance: 1e-9,
        orientation_tolerance: 1e-9,
        ..PoseDlsConfig::default()
    };
    let solver = PoseDls::new(chain.clone(), cfg);
    let mut rng = Rng(31);
    let (mut before, mut after, mut at_optimum, mut cases) = (0.0, 0.0, 0, 0);
    for _ in 0..40 {
        let q0 = rng.within(&chain);
        let target = chain.fk_pose(&q0).unwrap();
        // A preferred posture 0.4 rad from the solution, joint by joint
        // (inside the limits).
        let preferred: Vec<f64> = q0
            .iter()
            .enumerate()
            .map(|(i, v)| {
                let (lo, hi) = chain.limits(i);
                (v + 0.8 * (rng.unit() - 0.5)).clamp(lo, hi)
            })
            .collect();
        let far = |q: &[f64]| -> f64 {
            q.iter()
                .zip(&preferred)
                .map(|(a, b)| (a - b).powi(2))
                .sum::<f64>()
                .sqrt()
        };
        let mut q = q0.clone();
        let (kept, _) = solver.nearer(&target, &preferred, &mut q, 50);
        let reached = chain.fk_pose(&q).unwrap();
        assert!(
            distance(reached.translation, target.translation) <= 1e-9,
            "{q:?}"
        );
        assert!(
            angle_between(&reached.rotation, &target.rotation) <= 1e-9,
            "{q:?}"
        );
        assert!(chain.limit_violation(&q, 0.0).is_none());
        assert!(far(&q) <= far(&q0) + 1e-12);
        if kept.is_some() {
            assert!(far(&q) < far(&q0));
        }
        cases += 1;
        before += far(&q0);
        after += far(&q);
        // First-order optimality: preferred - q has no part along the
        // self-motion (the null space of the 6x7 Jacobian).
        let d: Vec<f64> = preferred.iter().zip(&q).map(|(a, b)| a - b).collect();
        let null = without_rows(&d, &jacobian_rows(&chain, &q));
        let on_limit = (0..n).any(|i| {
            let (lo, hi) = chain.limits(i);
            q[i] - lo < 1e-6 || hi - q[i] < 1e-6
        });
        let residual = null.iter().map(|x| x * x).sum::<f64>().sqrt();
        if !on_limit && residual <= 0.02 * far(&q).max(1e-3) {
            at_optimum += 1;
        }
    }
    // Only the self-motion part of `preferred - q` can go (one direction
    // of seven: about a seventh of the squared distance), and the moves
    // mostly end at a local optimum of the distance along it.
    assert!(after < 0.97 * before, "mean distance {before} -> {after}");
    assert!(
        at_optimum * 10 >= cases * 7,
        "{at_optimum} of {cases} at a local optimum"
    );
}

#[test]
fn nearer_leaves_an_arm_without_self_motion_alone() {
    let chain = six_axis();
    let solver = PoseDls::new(chain.clone(), PoseDlsConfig::default());
    let q0 = vec![0.3, -0.2, 0.5, 0.1, 0.4, -0.3];
    let target = chain.fk_pose(&q0).unwrap();
    let mut q = q0.clone();
    let (kept, iterations) = solver.nearer(&target, &[0.0; 6], &mut q, 10);
    assert!(kept.is_none());
    assert_eq!((q, iterations), (q0, 0));
}

/// A preferred posture that is itself a solution on the same self-motion
/// (another solution of the pose, found by the solver from a start 0.3 rad
/// along the null direction): `nearer` slides all the way to it.
#[test]
fn nearer_reaches_a_preferred_posture_on_the_same_self_motion() {
    let chain = panda("panda_hand_tcp");
    let n = chain.dof();
    let cfg = PoseDlsConfig {
        position_tolerance: 1e-10,
        orientation_tolerance: 1e-10,
        ..PoseDlsConfig::default()
    };
    let mut solver = PoseDls::new(chain.clone(), cfg);
    let mut rng = Rng(32);
    let (mut reached, mut cases) = (0, 0);
    for _ in 0..30 {
        let q0 = rng.within(&chain);
        let target = chain.fk_pose(&q0).unwrap();
        // The self-motion direction at q0: a random vector with the rows of
        // the Jacobian projected out.
        let random: Vec<f64> = (0..n).map(|_| rng.unit() - 0.5).collect();
        let null = without_rows(&random, &jacobian_rows(&chain, &q0));
        let len = null.iter().map(|x| x * x).sum::<f64>().sqrt();
        let start: Vec<f64> = q0
            .iter()
            .zip(&null)
            .map(|(a, b)| a + 0.3 * b / len)
            .collect();
        if chain.limit_violation(&start, 0.0).is_some() {
            continue;
        }
        let (preferred, info) = solver.solve_pose(&target, &start).unwrap();
        let gap = |q: &[f64]| -> f64 {
            q.iter()
                .zip(&preferred)
                .map(|(a, b)| (a - b).powi(2))
                .sum::<f64>()
                .sqrt()
        };
        if !info.converged || gap(&q0) < 0.1 {
            continue;
        }
        cases += 1;
        let mut q = q0.clone();
        solver.nearer(&target, &preferred, &mut q, 50);
        let p = chain.fk_pose(&q).unwrap();
        assert!(distance(p.translation, target.translation) <= 1e-10);
        if gap(&q) < 0.02 * gap(&q0) {
            reached += 1;
        }
    }
    assert!(cases >= 15, "{cases} cases");
    assert!(
        reached * 10 >= cases * 8,
        "{reached} of {cases} reached the preferred posture"
    );
}
