//! Dataset generation against SPEC 2 and independent oracles.

use nik_data::{DataError, Dataset, DatasetConfig, Sampling, column_names, generate};
use nik_kinematics::{Robot, preset};
use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const PLANAR2: &str = r#"
name = "planar2"
home = [0.0, 0.0]

[[joint]]
a = 0.3
alpha = 0.0
d = 0.0
offset = 0.0
min = -3.0
max = 3.0

[[joint]]
a = 0.2
alpha = 0.0
d = 0.0
offset = 0.0
min = -2.5
max = 2.5
"#;

// Joint 3 is fixed (min == max) and joint 4 reversed.
const ARM4: &str = r#"
name = "arm4"
home = [0.0, 0.0, 0.3, 0.0]

[[joint]]
a = 0.0
alpha = 1.5707963267948966
d = 0.1
offset = 0.0
min = -1.0
max = 1.0

[[joint]]
a = 0.2
alpha = 0.0
d = 0.0
offset = 0.0
min = -0.5
max = 1.5

[[joint]]
a = 0.15
alpha = 0.0
d = 0.0
offset = 0.0
min = 0.3
max = 0.3

[[joint]]
a = 0.1
alpha = 0.0
d = 0.0
offset = 0.0
sign = -1
min = -2.0
max = 2.0
"#;

fn planar2() -> Robot {
    Robot::from_toml_str(PLANAR2, "planar2.toml").unwrap()
}

fn arm4() -> Robot {
    Robot::from_toml_str(ARM4, "arm4.toml").unwrap()
}

fn sim() -> Robot {
    preset("sim").unwrap()
}

fn grid(points_per_joint: usize, samples: usize, eps: f64, seed: u64) -> DatasetConfig {
    DatasetConfig {
        sampling: Sampling::Grid {
            points_per_joint,
            samples,
        },
        eps,
        seed,
    }
}

/// SPEC 1.1 closed form of the sim arm.
fn sim_closed_form(q: &[f64]) -> [f64; 3] {
    let (l1, l2) = (0.25, 0.20);
    let a = q[1];
    let b = q[1] + std::f64::consts::PI - q[2];
    let x = l1 * a.cos() + l2 * b.cos();
    let r = l1 * a.sin() + l2 * b.sin();
    [x, r * q[0].cos(), r * q[0].sin()]
}

/// Checks the invariants every grid dataset has, against a naive nested-loop
/// enumeration of the grid.
fn check_grid_dataset(robot: &Robot, ds: &Dataset, m: usize, samples: usize, eps: f64) {
    let n = robot.dof();
    assert_eq!(ds.dof(), n);
    assert_eq!(ds.width(), 3 + 2 * n);
    assert_eq!(ds.rows(), m.pow(n as u32) * samples);
    assert_eq!(ds.column_names(), column_names(n));
    let joints: Vec<(f64, f64)> = robot.limits().collect();
    for r in 0..ds.rows() {
        let row = ds.row(r);
        let (p, q_in, q) = (&row[..3], &row[3..3 + n], &row[3 + n..]);
        // Naive oracle for the "ij" order: decode the grid index digit by
        // digit, joint 1 most significant.
        let mut g = r / samples;
        let mut idx = vec![0; n];
        for i in (0..n).rev() {
            idx[i] = g % m;
            g /= m;
        }
        for i in 0..n {
            let (min, max) = joints[i];
            let want = min + (max - min) * idx[i] as f64 / (m - 1) as f64;
            assert!(
                (q[i] - want).abs() <= 1e-12,
                "row {r} joint {i}: {} vs {want}",
                q[i]
            );
            if idx[i] == 0 {
                assert_eq!(q[i], min, "row {r}: grid must start at the limit");
            }
            if idx[i] == m - 1 {
                assert_eq!(q[i], max, "row {r}: grid must end at the limit");
            }
            assert!(
                (q_in[i] - q[i]).abs() <= eps / 2.0,
                "row {r}: {q_in:?} vs {q:?}"
            );
        }
        assert_eq!(p, robot.fk(q).unwrap(), "row {r}");
    }
}

#[test]
fn sim_default_dataset_matches_spec_2() {
    let robot = sim();
    let cfg = DatasetConfig::default();
    assert_eq!(cfg, grid(30, 5, 0.2, 0));
    let ds = generate(&robot, &cfg).unwrap();
    assert_eq!(ds.rows(), 135_000);
    assert_eq!(
        ds.column_names(),
        ["x", "y", "z", "q1_in", "q2_in", "q3_in", "q1", "q2", "q3"]
    );
    check_grid_dataset(&robot, &ds, 30, 5, 0.2);
    // Positions against the SPEC closed form, not just the DH chain.
    for r in (0..ds.rows()).step_by(7) {
        let want = sim_closed_form(ds.targets(r));
        for (a, b) in ds.row(r)[..3].iter().zip(want) {
            assert!((a - b).abs() < 1e-12, "row {r}");
        }
    }
    // The perturbations fill [-0.1, 0.1) evenly: not narrower, not biased.
    for j in 0..3 {
        let deltas: Vec<f64> = (0..ds.rows())
            .map(|r| ds.inputs(r)[j] - ds.targets(r)[j])
            .collect();
        let lo = deltas.iter().cloned().fold(f64::INFINITY, f64::min);
        let hi = deltas.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        let mean = deltas.iter().sum::<f64>() / deltas.len() as f64;
        assert!(lo < -0.0999 && hi > 0.0999, "joint {j}: [{lo}, {hi}]");
        // Standard error of the mean is 0.058 / sqrt(135000) = 1.6e-4.
        assert!(mean.abs() < 1e-3, "joint {j}: mean {mean}");
    }
    // Five samples of one grid point share p and the target but not q_in.
    assert_eq!(ds.row(0)[..3], ds.row(4)[..3]);
    assert_eq!(ds.targets(0), ds.targets(4));
    assert_ne!(ds.inputs(0), ds.inputs(1));
    assert_ne!(ds.targets(4), ds.targets(5));
    // positions() is the first three columns.
    let pos: Vec<[f64; 3]> = ds.positions().collect();
    assert_eq!(pos.len(), ds.rows());
    assert_eq!(
        pos[1234],
        [ds.row(1234)[0], ds.row(1234)[1], ds.row(1234)[2]]
    );
}

#[test]
fn grid_for_two_and_four_joint_robot_files() {
    let r2 = planar2();
    let ds = generate(&r2, &grid(7, 3, 0.5, 9)).unwrap();
    assert_eq!(ds.rows(), 7 * 7 * 3);
    assert_eq!(
        ds.column_names(),
        ["x", "y", "z", "q1_in", "q2_in", "q1", "q2"]
    );
    check_grid_dataset(&r2, &ds, 7, 3, 0.5);
    // Planar two-link closed form.
    for row in ds.iter_rows() {
        let (q1, q2) = (row[5], row[6]);
        let want = [
            0.3 * q1.cos() + 0.2 * (q1 + q2).cos(),
            0.3 * q1.sin() + 0.2 * (q1 + q2).sin(),
            0.0,
        ];
        for (a, b) in row[..3].iter().zip(want) {
            assert!((a - b).abs() < 1e-12);
        }
    }

    let r4 = arm4();
    let ds = generate(&r4, &grid(5, 2, 0.2, 1)).unwrap();
    assert_eq!(ds.rows(), 5usize.pow(4) * 2);
    assert_eq!(
        ds.column_names(),
        [
            "x", "y", "z", "q1_in", "q2_in", "q3_in", "q4_in", "q1", "q2", "q3", "q4"
        ]
    );
    check_grid_dataset(&r4, &ds, 5, 2, 0.2);
    // The fixed joint keeps its single value; its input is still perturbed.
    assert!(ds.iter_rows().all(|r| r[9] == 0.3));
    assert!(ds.iter_rows().any(|r| r[5] != 0.3));
}

#[test]
fn documented_random_stream_reproduces_rows() {
    // The doc comment of `generate` promises stream k of
    // ChaCha8Rng::seed_from_u64(seed), one 53-bit draw per joint per sample.
    let robot = sim();
    let (seed, eps) = (1234, 0.3);
    let ds = generate(&robot, &grid(4, 2, eps, seed)).unwrap();
    let k = 37;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(k);
    for s in 0..2 {
        let r = k as usize * 2 + s;
        for j in 0..3 {
            let u = (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
            assert_eq!(ds.inputs(r)[j], ds.targets(r)[j] + eps * (u - 0.5));
        }
    }
}

#[test]
fn same_seed_is_bit_identical_across_thread_counts() {
    let robot = sim();
    let cfg = DatasetConfig {
        seed: 42,
        ..DatasetConfig::default()
    };
    let dir = tempfile::tempdir().unwrap();
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let ds = generate(&robot, &cfg).unwrap();
            let path = dir.path().join(format!("t{threads}.parquet"));
            nik_data::write(&ds, &path).unwrap();
            let csv = dir.path().join(format!("t{threads}.csv"));
            nik_data::write(&ds, &csv).unwrap();
            (
                ds,
                std::fs::read(path).unwrap(),
                std::fs::read(csv).unwrap(),
            )
        })
    };
    let (a, pa, ca) = run(1);
    let (b, pb, cb) = run(2);
    let bits = |d: &Dataset| d.values().iter().map(|v| v.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&a), bits(&b));
    assert!(pa == pb, "Parquet bytes differ between 1 and 2 threads");
    assert!(ca == cb, "CSV bytes differ between 1 and 2 threads");

    // Another seed: same targets and positions, different inputs.
    let c = generate(&robot, &DatasetConfig { seed: 43, ..cfg }).unwrap();
    assert_eq!(c.rows(), a.rows());
    let differing = (0..a.rows())
        .filter(|&r| a.inputs(r) != c.inputs(r))
        .count();
    assert_eq!(differing, a.rows());
    assert!((0..a.rows()).all(|r| a.targets(r) == c.targets(r)));
}

#[test]
fn random_sampling_respects_limits_and_row_count() {
    let robot = arm4();
    let cfg = DatasetConfig {
        sampling: Sampling::Random {
            targets: 1000,
            samples: 3,
        },
        eps: 0.4,
        seed: 5,
    };
    let ds = generate(&robot, &cfg).unwrap();
    assert_eq!(ds.rows(), 3000);
    let joints: Vec<(f64, f64)> = robot.limits().collect();
    let mut distinct = std::collections::HashSet::new();
    for t in 0..1000 {
        let q = ds.targets(3 * t);
        assert!(robot.within_limits(q, 0.0), "target {t}: {q:?}");
        distinct.insert(q.iter().map(|v| v.to_bits()).collect::<Vec<_>>());
        for s in 0..3 {
            let r = 3 * t + s;
            assert_eq!(ds.targets(r), q);
            assert_eq!(ds.row(r)[..3], robot.fk(q).unwrap());
            for (a, b) in ds.inputs(r).iter().zip(q) {
                assert!((a - b).abs() <= 0.2);
            }
        }
    }
    assert_eq!(distinct.len(), 1000);
    // Uniform over the limits: 1000 draws reach the outer 5% at both ends
    // (missing one has probability 0.95^1000).
    for (i, &(min, max)) in joints.iter().enumerate().filter(|(_, j)| j.1 > j.0) {
        let vals: Vec<f64> = (0..1000).map(|t| ds.targets(3 * t)[i]).collect();
        let span = max - min;
        assert!(vals.iter().any(|&v| v < min + 0.05 * span), "joint {i}");
        assert!(vals.iter().any(|&v| v > max - 0.05 * span), "joint {i}");
    }
    // Deterministic, and a different seed moves the targets.
    assert_eq!(generate(&robot, &cfg).unwrap(), ds);
    let other = generate(&robot, &DatasetConfig { seed: 6, ..cfg }).unwrap();
    assert_ne!(other.targets(0), ds.targets(0));
}

#[test]
fn bad_configs_are_rejected_with_the_field() {
    let robot = sim();
    for eps in [f64::NAN, -0.1, f64::INFINITY] {
        let err = generate(&robot, &grid(3, 1, eps, 0)).unwrap_err();
        assert!(
            matches!(err, DataError::Config { field: "eps", .. }),
            "{err}"
        );
    }
    let err = generate(&robot, &grid(1, 1, 0.2, 0)).unwrap_err();
    assert!(err.to_string().contains("points_per_joint"), "{err}");
    let err = generate(&robot, &grid(3, 0, 0.2, 0)).unwrap_err();
    assert!(err.to_string().contains("samples"), "{err}");
    let random = |targets, samples| DatasetConfig {
        sampling: Sampling::Random { targets, samples },
        ..DatasetConfig::default()
    };
    assert!(generate(&robot, &random(0, 1)).is_err());
    assert!(generate(&robot, &random(1, 0)).is_err());
    // eps = 0 is allowed: inputs equal targets.
    let ds = generate(&robot, &grid(3, 2, 0.0, 0)).unwrap();
    assert!((0..ds.rows()).all(|r| ds.inputs(r) == ds.targets(r)));
}

fn chain_toml(n: usize) -> String {
    let mut s = format!("name = \"long\"\nhome = {:?}\n", vec![0.0; n]);
    for _ in 0..n {
        s.push_str(
            "[[joint]]\na = 0.1\nalpha = 0.0\nd = 0.0\noffset = 0.0\nmin = -1.0\nmax = 1.0\n",
        );
    }
    s
}

#[test]
fn absurd_grids_suggest_random_sampling() {
    // 30^7 * 5 = 1.1e11 rows.
    let robot = Robot::from_toml_str(&chain_toml(7), "long.toml").unwrap();
    let err = generate(&robot, &DatasetConfig::default()).unwrap_err();
    assert!(matches!(err, DataError::TooLarge { .. }), "{err}");
    assert!(err.to_string().contains("Random"), "{err}");
    // 16 joints of 10^6 points overflow even 128 bits.
    let robot = Robot::from_toml_str(&chain_toml(16), "long.toml").unwrap();
    let err = generate(&robot, &grid(1_000_000, 5, 0.2, 0)).unwrap_err();
    assert!(matches!(err, DataError::TooLarge { .. }), "{err}");
    // The same chain is fine with random targets.
    let cfg = DatasetConfig {
        sampling: Sampling::Random {
            targets: 100,
            samples: 2,
        },
        ..DatasetConfig::default()
    };
    assert_eq!(generate(&robot, &cfg).unwrap().rows(), 200);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]
    #[test]
    fn perturbation_stays_within_half_eps(
        eps in prop_oneof![0.0..3.0f64, 1e-18..1e-12f64, Just(0.0)],
        seed in any::<u64>(),
        m in 2usize..5,
        samples in 1usize..4,
    ) {
        let robot = planar2();
        let ds = generate(&robot, &grid(m, samples, eps, seed)).unwrap();
        prop_assert_eq!(ds.rows(), m * m * samples);
        for r in 0..ds.rows() {
            for (a, b) in ds.inputs(r).iter().zip(ds.targets(r)) {
                // eps * (u - 0.5) is within eps/2 exactly; adding it to the
                // target rounds by at most half an ulp of the sum.
                let slack = f64::EPSILON * (b.abs() + eps);
                prop_assert!((a - b).abs() <= eps / 2.0 + slack, "{} vs {} eps {}", a, b, eps);
            }
        }
    }
}
