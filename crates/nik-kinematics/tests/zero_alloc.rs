//! The per-query paths allocate nothing: a counting global allocator
//! around FK, the 6×n Jacobian and the position and pose solvers, on a DH
//! robot and on URDF chains.

use std::path::PathBuf;

use nik_kinematics::testing::{CountingAlloc, allocations, assert_counting};
use nik_kinematics::{
    Chain, Dls, DlsConfig, Global, GlobalConfig, Kinematics, Pose, PoseDls, PoseDlsConfig, Solver,
    preset,
};

// The counting allocator is shared with the other crate's zero-allocation
// test through `nik_kinematics::testing` (one definition); each test binary
// installs it itself.
#[global_allocator]
static GLOBAL: CountingAlloc = CountingAlloc;

#[test]
fn the_counter_sees_allocations() {
    assert_counting();
}

fn check<K: Kinematics + Clone>(k: &K, what: &str) {
    let n = k.dof();
    let q: Vec<f64> = (0..n)
        .map(|i| {
            let (lo, hi) = k.limits(i);
            lo + 0.37 * (hi - lo)
        })
        .collect();
    let start: Vec<f64> = (0..n)
        .map(|i| {
            let (lo, hi) = k.limits(i);
            lo + 0.4 * (hi - lo)
        })
        .collect();
    let target = k.fk_pose(&q).unwrap();
    let mut jac = vec![0.0; 6 * n];
    let mut out = vec![0.0; n];
    let mut dls = PoseDls::new(k.clone(), PoseDlsConfig::default());
    let mut global = Global::new(k.clone(), GlobalConfig::default()).unwrap();
    // An unreachable pose makes the global solver try every start.
    let far = Pose::new(target.rotation, [9.0, 9.0, 9.0]);
    let before = allocations();
    for _ in 0..100 {
        std::hint::black_box(k.fk_pose(&q).unwrap());
        std::hint::black_box(k.fk_pose_jacobian(&q, &mut jac).unwrap());
        std::hint::black_box(dls.solve_pose_into(&target, &start, &mut out).unwrap());
        std::hint::black_box(
            dls.solve_into(target.translation, &start, &mut out)
                .unwrap(),
        );
        std::hint::black_box(global.solve_pose_into(&target, &start, &mut out).unwrap());
        std::hint::black_box(
            Pose::from_quaternion(target.translation, [0.1, 0.2, 0.3, 0.9]).unwrap(),
        );
    }
    std::hint::black_box(global.solve_pose_into(&far, &start, &mut out).unwrap());
    assert_eq!(allocations(), before, "{what}: a query allocated");
}

#[test]
fn fk_jacobian_and_solves_do_not_allocate() {
    let robot = preset("sim").unwrap();
    check(&robot, "sim (DH)");
    check(&robot.to_chain(), "sim (chain)");
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let six = Chain::from_urdf_file(&root.join("../../robots/six-axis.urdf"), None, None).unwrap();
    check(&six, "six-axis");
    let panda = Chain::from_urdf_file(
        &root.join("tests/fixtures/panda.urdf"),
        None,
        Some("panda_hand_tcp"),
    )
    .unwrap();
    check(&panda, "panda");
    let mut dls = Dls::new(&robot, DlsConfig::default());
    let mut out = [0.0; 3];
    let before = allocations();
    for i in 0..100 {
        let t = [0.1 + i as f64 * 1e-4, 0.2, 0.05];
        std::hint::black_box(dls.solve_into(t, &[0.2, 1.4, 1.6], &mut out).unwrap());
    }
    assert_eq!(allocations(), before, "dls allocated");
}
