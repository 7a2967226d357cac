//! The general joint model against independent oracles: the DH fast path
//! (to 1e-12, and bit for bit where the numbers are shared), central
//! finite differences of the full pose, a drawing of the six-axis arm,
//! and the quaternion checks. (Pinocchio: tests/pinocchio.rs.)

use nik_kinematics::transform::{orientation_error, quat_to_mat};
use nik_kinematics::{Chain, IkError, Kinematics, Pose, distance, preset};
use proptest::prelude::*;

mod common;
use common::{Rng, dh_robots, panda, six_axis, skew};

fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

fn pose_diff(a: &Pose, b: &Pose) -> (f64, f64) {
    (
        distance(a.translation, b.translation),
        max_abs_diff(a.rotation.as_flattened(), b.rotation.as_flattened()),
    )
}

#[test]
fn dh_fast_path_and_general_chain_agree_to_1e_12() {
    let mut rng = Rng(1);
    for robot in dh_robots() {
        let chain = robot.to_chain();
        assert_eq!(chain.dof(), robot.dof());
        let n = robot.dof();
        let (mut jd, mut jc, mut j3) = (vec![0.0; 6 * n], vec![0.0; 6 * n], vec![0.0; 3 * n]);
        let mut worst = (0.0f64, 0.0f64, 0.0f64);
        for _ in 0..2000 {
            let q = rng.within(&robot);
            let pd = robot.fk_pose(&q).unwrap();
            let pc = chain.fk_pose(&q).unwrap();
            let (dp, dr) = pose_diff(&pd, &pc);
            robot.fk_pose_jacobian(&q, &mut jd).unwrap();
            chain.fk_pose_jacobian(&q, &mut jc).unwrap();
            let dj = max_abs_diff(&jd, &jc);
            worst = (worst.0.max(dp), worst.1.max(dr), worst.2.max(dj));
            // The pose's position and the 6×n Jacobian's position rows are
            // the DH numbers bit for bit.
            let p = robot.fk(&q).unwrap();
            assert_eq!(pd.translation.map(f64::to_bits), p.map(f64::to_bits));
            let p3 = robot.fk_jacobian(&q, &mut j3).unwrap();
            assert_eq!(p3, p);
            assert!(
                jd[..3 * n]
                    .iter()
                    .zip(&j3)
                    .all(|(a, b)| a.to_bits() == b.to_bits()),
                "{}: position rows differ",
                robot.name()
            );
        }
        println!(
            "{}: max |dp| {:e}, |dR| {:e}, |dJ| {:e}",
            robot.name(),
            worst.0,
            worst.1,
            worst.2
        );
        assert!(
            worst.0 <= 1e-12 && worst.1 <= 1e-12 && worst.2 <= 1e-12,
            "{}: {worst:?}",
            robot.name()
        );
    }
}

/// Central differences of the full pose: position by `(p+ - p-) / 2h`,
/// orientation by `log(R+ R-^T) / 2h` (the angular velocity).
fn check_jacobian_fd<K: Kinematics>(k: &K, q: &[f64]) -> Result<(), String> {
    let n = k.dof();
    let mut jac = vec![0.0; 6 * n];
    let pose = k.fk_pose_jacobian(q, &mut jac).unwrap();
    let plain = k.fk_pose(q).unwrap();
    if pose != plain {
        return Err(format!(
            "fk_pose_jacobian's pose {pose:?} != fk_pose {plain:?}"
        ));
    }
    let h = 1e-6;
    for i in 0..n {
        let (mut qp, mut qm) = (q.to_vec(), q.to_vec());
        qp[i] += h;
        qm[i] -= h;
        let (a, b) = (k.fk_pose(&qp).unwrap(), k.fk_pose(&qm).unwrap());
        let w = orientation_error(&a.rotation, &b.rotation);
        for r in 0..3 {
            let dp = (a.translation[r] - b.translation[r]) / (2.0 * h);
            let dw = w[r] / (2.0 * h);
            let (jp, jw) = (jac[r * n + i], jac[(3 + r) * n + i]);
            if (dp - jp).abs() > 1e-7 * (1.0 + jp.abs()) || (dw - jw).abs() > 1e-7 {
                return Err(format!(
                    "joint {i} row {r}: J = ({jp}, {jw}), central differences ({dp}, {dw})"
                ));
            }
        }
    }
    Ok(())
}

#[test]
fn dh_jacobian_matches_central_differences() {
    let mut rng = Rng(2);
    for robot in dh_robots() {
        for _ in 0..200 {
            let q = rng.within(&robot);
            check_jacobian_fd(&robot, &q).unwrap();
        }
    }
}

/// A random chain: each joint a random kind with a random unit axis (half
/// of them ±x, ±y or ±z, FK's fast path) behind a random fixed transform
/// (an identity rotation now and then, the other fast path).
fn random_chain() -> impl Strategy<Value = Chain> {
    let joint = (
        0u8..3,
        prop_oneof![
            prop::array::uniform3(-1.0f64..1.0),
            (0usize..3, prop::bool::ANY).prop_map(|(k, neg)| {
                let mut a = [0.0; 3];
                a[k] = if neg { -1.0 } else { 1.0 };
                a
            }),
        ],
        prop::array::uniform3(-0.5f64..0.5),
        prop_oneof![prop::array::uniform3(-3.2f64..3.2), Just([0.0; 3]),],
    );
    (
        prop::collection::vec(joint, 1..9),
        prop::array::uniform3(-0.3f64..0.3),
    )
        .prop_filter_map("degenerate axis", |(joints, tip)| {
            let mut out = Vec::new();
            for (i, (kind, axis, xyz, rpy)) in joints.into_iter().enumerate() {
                let len = (axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]).sqrt();
                if len < 0.1 {
                    return None;
                }
                let kind = [
                    nik_kinematics::JointKind::Revolute,
                    nik_kinematics::JointKind::Continuous,
                    nik_kinematics::JointKind::Prismatic,
                ][kind as usize];
                let (min, max) = if kind.is_rotation() {
                    (-3.0, 3.0)
                } else {
                    (-0.4, 0.4)
                };
                out.push(nik_kinematics::ChainJoint {
                    name: format!("j{i}"),
                    kind,
                    origin: Pose::new(nik_kinematics::transform::rpy(rpy[0], rpy[1], rpy[2]), xyz),
                    axis: axis.map(|c| c / len),
                    min,
                    max,
                });
            }
            Chain::new(
                "random",
                out,
                Pose::new(nik_kinematics::transform::IDENTITY, tip),
                "a",
                "b",
            )
            .ok()
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    #[test]
    fn chain_jacobian_matches_central_differences(chain in random_chain(), u in prop::collection::vec(0.0f64..1.0, 8)) {
        let q: Vec<f64> = (0..chain.dof()).map(|i| {
            let (lo, hi) = chain.limits(i);
            lo + u[i] * (hi - lo)
        }).collect();
        prop_assert!(check_jacobian_fd(&chain, &q).is_ok(), "{:?}", check_jacobian_fd(&chain, &q));
        // FK is a rigid motion: an orthonormal rotation.
        let p = chain.fk_pose(&q).unwrap();
        let r = p.rotation;
        for i in 0..3 {
            for k in 0..3 {
                let dot: f64 = (0..3).map(|c| r[i][c] * r[k][c]).sum();
                let want = if i == k { 1.0 } else { 0.0 };
                prop_assert!((dot - want).abs() < 1e-12, "R R^T [{}][{}] = {}", i, k, dot);
            }
        }
    }

    #[test]
    fn urdf_jacobians_match_central_differences(u in prop::collection::vec(0.0f64..1.0, 8)) {
        for chain in [six_axis(), panda("panda_hand_tcp"), panda("panda_leftfinger"), skew()] {
            let q: Vec<f64> = (0..chain.dof()).map(|i| {
                let (lo, hi) = chain.limits(i);
                lo + u[i] * (hi - lo)
            }).collect();
            prop_assert!(check_jacobian_fd(&chain, &q).is_ok(), "{}: {:?}", chain.tip_link(), check_jacobian_fd(&chain, &q));
        }
    }
}

#[test]
fn six_axis_fk_at_zero_is_the_drawing() {
    // At q = 0 the arm is the drawing in robots/six-axis.urdf: the flange
    // 0.025 + 0.420 + 0.080 m out along the mount's x axis (turned 0.5 rad),
    // 0.400 + 0.455 + 0.035 m up, z along that x axis.
    let chain = six_axis();
    assert_eq!(chain.dof(), 6);
    assert_eq!((chain.base_link(), chain.tip_link()), ("world", "tool0"));
    let p = chain.fk_pose(&[0.0; 6]).unwrap();
    let (s, c) = 0.5f64.sin_cos();
    let reach = 0.025 + 0.420 + 0.080;
    let want = [0.1 + reach * c, reach * s, 0.400 + 0.455 + 0.035];
    assert!(distance(p.translation, want) < 1e-15, "{:?}", p.translation);
    let z = [p.rotation[0][2], p.rotation[1][2], p.rotation[2][2]];
    assert!(distance(z, [c, s, 0.0]) < 1e-15, "{z:?}");
    // Joint 1 turns the whole arm about the world z axis.
    let p1 = chain.fk_pose(&[0.3, 0.0, 0.0, 0.0, 0.0, 0.0]).unwrap();
    let (s, c) = 0.8f64.sin_cos();
    let r = [(p1.translation[0] - 0.1), p1.translation[1]];
    assert!((r[0] - reach * c).abs() < 1e-15 && (r[1] - reach * s).abs() < 1e-15);
}

#[test]
fn quaternions_are_normalised_and_checked() {
    let p = [0.1, 0.2, 0.3];
    for bad in [
        [0.0, 0.0, 0.0, 0.0],
        [f64::NAN, 0.0, 0.0, 1.0],
        [0.0, 0.0, f64::INFINITY, 1.0],
        [0.0, 0.0, 0.0, 1e-12],
    ] {
        let err = Pose::from_quaternion(p, bad).unwrap_err();
        assert!(
            matches!(err, IkError::BadQuaternion { .. }),
            "{bad:?}: {err}"
        );
        assert!(err.to_string().contains("quaternion"), "{err}");
    }
    assert!(matches!(
        Pose::from_quaternion([f64::NAN, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0]),
        Err(IkError::NonFiniteTarget { .. })
    ));
    // A scaled quaternion is the same rotation; so is its negative.
    let q = [0.1, -0.5, 0.3, 0.8];
    let n = (q.iter().map(|v| v * v).sum::<f64>()).sqrt();
    let unit = q.map(|v| v / n);
    let a = Pose::from_quaternion(p, q.map(|v| 7.0 * v)).unwrap();
    let b = Pose::from_quaternion(p, q.map(|v| -v)).unwrap();
    let want = quat_to_mat(unit);
    assert!(max_abs_diff(a.rotation.as_flattened(), want.as_flattened()) < 1e-15);
    assert!(max_abs_diff(b.rotation.as_flattened(), want.as_flattened()) < 1e-15);
    let back = a.quaternion();
    assert!(max_abs_diff(&back, &unit) < 1e-15, "{back:?} vs {unit:?}");
}

#[test]
fn fk_pose_apis_check_lengths() {
    let chain = six_axis();
    assert!(matches!(
        chain.fk_pose(&[0.0; 5]),
        Err(IkError::WrongJointCount { .. })
    ));
    let mut jac = [0.0; 35];
    assert!(matches!(
        chain.fk_pose_jacobian(&[0.0; 6], &mut jac),
        Err(IkError::WrongJointCount { .. })
    ));
    let robot = preset("sim").unwrap();
    let mut jac = [0.0; 9];
    assert!(matches!(
        robot.fk_pose_jacobian(&[0.0; 3], &mut jac),
        Err(IkError::WrongJointCount { .. })
    ));
}

/// The batch FK (four rows per vector) gives every row exactly the bits of
/// the one-row FK and its quaternion, for any row count (full quads and a remainder) and any
/// chain: random ones (axis-aligned and skew axes, prismatic joints) and
/// the fixtures, at joints far outside the limits too (the sine and cosine
/// reduce any angle).
fn rows_match_one_by_one(chain: &Chain, qs: &[f64]) -> Result<(), String> {
    let n = chain.dof();
    let mut seen = 0;
    let mut bad = None;
    chain
        .fk_pose_rows(qs, |row, pose, quaternion| {
            let one = chain.fk_pose(&qs[row * n..(row + 1) * n]).unwrap();
            if quaternion.map(f64::to_bits) != one.quaternion().map(f64::to_bits) {
                bad.get_or_insert(format!(
                    "row {row}: quaternion {quaternion:?} vs {:?}",
                    one.quaternion()
                ));
            }
            let bits = |p: &Pose| {
                let mut v: Vec<u64> = p.translation.map(f64::to_bits).to_vec();
                v.extend(p.rotation.as_flattened().iter().map(|x| x.to_bits()));
                v
            };
            if row != seen || bits(pose) != bits(&one) {
                bad.get_or_insert(format!("row {row} (expected {seen}): {pose:?} vs {one:?}"));
            }
            seen += 1;
        })
        .unwrap();
    if seen != qs.len() / n {
        return Err(format!("{seen} rows emitted of {}", qs.len() / n));
    }
    // The build a CPU without AVX2 runs: the same bits.
    let mut portable = 0;
    chain.fk_pose_rows_portable(qs, |row, pose, quaternion| {
        let one = chain.fk_pose(&qs[row * n..(row + 1) * n]).unwrap();
        if *pose != one || quaternion != one.quaternion() || row != portable {
            bad.get_or_insert(format!("portable row {row}: {pose:?} vs {one:?}"));
        }
        portable += 1;
    });
    bad.map_or(Ok(()), Err)
}

#[test]
fn batch_fk_rows_equal_one_row_fk_bit_for_bit_on_the_fixtures() {
    let mut rng = Rng(7);
    for chain in [six_axis(), skew(), panda("panda_hand_tcp")] {
        let n = chain.dof();
        for rows in [0, 1, 3, 4, 5, 8, 11, 64] {
            let qs: Vec<f64> = (0..rows * n).map(|_| (rng.unit() - 0.5) * 40.0).collect();
            rows_match_one_by_one(&chain, &qs).unwrap_or_else(|e| panic!("{}: {e}", chain.name()));
        }
        // Not whole rows: refused, nothing emitted.
        let r = chain.fk_pose_rows(&vec![0.0; 2 * n + 1], |_, _, _| panic!("emitted"));
        assert!(matches!(r, Err(IkError::WrongJointCount { .. })), "{r:?}");
    }
    // The same through `Robot`, and a DH robot (one row at a time).
    for robot in dh_robots() {
        let n = robot.dof();
        let qs: Vec<f64> = (0..9 * n).map(|_| (rng.unit() - 0.5) * 8.0).collect();
        let mut rows = 0;
        robot
            .fk_pose_rows(&qs, |row, p, quaternion| {
                let one = robot.fk_pose(&qs[row * n..(row + 1) * n]).unwrap();
                assert_eq!((*p, quaternion), (one, one.quaternion()));
                rows += 1;
            })
            .unwrap();
        assert_eq!(rows, 9);
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn batch_fk_rows_equal_one_row_fk_bit_for_bit(
        chain in random_chain(),
        u in prop::collection::vec(-1.0f64..1.0, 8 * 9),
    ) {
        let n = chain.dof();
        let rows = u.len() / 8;
        let qs: Vec<f64> = (0..rows * n).map(|k| u[k / n * 8 + k % n] * 10.0).collect();
        prop_assert!(rows_match_one_by_one(&chain, &qs).is_ok(), "{:?}", rows_match_one_by_one(&chain, &qs));
    }
}
