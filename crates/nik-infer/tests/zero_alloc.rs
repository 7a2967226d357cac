//! Single queries allocate nothing: a counting global allocator around
//! 1000 network forwards and 1000 NetSolver solves (with and without
//! refinement), on every kernel this CPU has.

use nik_infer::{Activation, Kernel, NetSolver, Network, OutputMode, Scratch};
use nik_kinematics::testing::{CountingAlloc, allocations, assert_counting};
use nik_kinematics::{Solver, preset};

// The counting allocator is shared with the other crate's zero-allocation
// test through `nik_kinematics::testing` (one definition); each test binary
// installs it itself.
#[global_allocator]
static GLOBAL: CountingAlloc = CountingAlloc;

#[test]
fn the_counter_sees_allocations() {
    assert_counting();
}

#[test]
fn single_queries_and_solves_do_not_allocate() {
    let robot = preset("sim").unwrap();
    for act in Activation::ALL {
        let model =
            nik_infer::testing::random_model(&robot, &[128, 128, 64], act, OutputMode::Residual, 1);
        for kernel in Kernel::ALL.into_iter().filter(|k| k.is_available()) {
            let net = Network::with_kernel(&model, kernel).unwrap();
            let mut scratch = Scratch::new(&net);
            let mut y = [0.0f32; 3];
            let x = [0.05f32, 0.3, 0.1, 0.2, 1.4, 1.6];
            net.forward(&x, &mut y, &mut scratch); // warm up
            let before = allocations();
            for i in 0..1000 {
                let xi = [x[0] + i as f32 * 1e-4, x[1], x[2], x[3], x[4], x[5]];
                net.forward(&xi, &mut y, &mut scratch);
            }
            assert_eq!(allocations(), before, "{kernel} {act}: forward allocated");
            std::hint::black_box(y);

            for k in [0usize, 2] {
                let mut solver = NetSolver::from_network(net.clone(), &robot, k);
                let mut out = [0.0; 3];
                solver
                    .solve_into([0.05, 0.3, 0.1], &[0.2, 1.4, 1.6], &mut out)
                    .unwrap();
                let before = allocations();
                for i in 0..1000 {
                    let target = [0.05 + i as f64 * 1e-5, 0.3, 0.1];
                    solver
                        .solve_into(target, &[0.2, 1.4, 1.6], &mut out)
                        .unwrap();
                }
                assert_eq!(
                    allocations(),
                    before,
                    "{kernel} {act}: {} solve allocated",
                    solver.name()
                );
                std::hint::black_box(out);
            }
        }
    }
}

#[test]
fn pose_solves_and_cold_starts_do_not_allocate() {
    use nik_infer::{ColdStart, ColdTable, Target};
    use nik_kinematics::{GlobalConfig, Robot};
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../robots/six-axis.urdf");
    let robot = Robot::from_urdf_file(std::path::Path::new(path), None, None).unwrap();
    let model = nik_infer::testing::random_model_for(
        &robot,
        Target::Pose,
        &[64, 32],
        Activation::Swish,
        OutputMode::Residual,
        2,
    );
    let mut table = Vec::new();
    for k in 0..500 {
        table.extend((0..6).map(|i| -2.0 + ((k * 7 + i * 3) % 41) as f64 * 0.1));
    }
    let cold = ColdStart::new(
        &robot,
        ColdTable::new(&robot, &table).unwrap(),
        4,
        GlobalConfig::default(),
    )
    .unwrap();
    let mut solvers: Vec<Box<dyn Solver>> = vec![
        Box::new(NetSolver::for_robot(&model, &robot, 0).unwrap()),
        Box::new(NetSolver::for_robot(&model, &robot, 3).unwrap()),
        Box::new(cold.clone()),
        Box::new(cold.with_warm(NetSolver::for_robot(&model, &robot, 2).unwrap())),
    ];
    let current = [0.1, 0.2, 0.3, 0.1, 0.2, 0.1];
    for solver in &mut solvers {
        let mut out = [0.0; 6];
        let first = robot.fk_pose(&[0.3, 0.1, 0.2, 0.4, 0.5, 0.6]).unwrap();
        solver.solve_pose_into(&first, &current, &mut out).unwrap();
        let before = allocations();
        for i in 0..200 {
            let q = [0.3 + i as f64 * 1e-3, 0.1, 0.2, 0.4, 0.5, 0.6];
            let target = robot.fk_pose(&q).unwrap();
            solver.solve_pose_into(&target, &current, &mut out).unwrap();
        }
        assert_eq!(
            allocations(),
            before,
            "{}: pose solve allocated",
            solver.name()
        );
        std::hint::black_box(out);
    }
}
