use criterion::{Criterion, criterion_group, criterion_main};
use nik_kinematics::{
    Chain, ClosedForm, Dls, DlsConfig, Global, GlobalConfig, Kinematics, PoseDls, PoseDlsConfig,
    Robot, Solver, preset,
};
use std::hint::black_box;

fn benches(c: &mut Criterion) {
    let robot = preset("sim").unwrap();
    let q = [0.3, 1.2, 1.7];
    c.bench_function("fk/sim", |b| b.iter(|| robot.fk(black_box(&q)).unwrap()));
    let mut jac = [0.0; 9];
    c.bench_function("fk_jacobian/sim", |b| {
        b.iter(|| robot.fk_jacobian(black_box(&q), &mut jac).unwrap())
    });
    let target = robot.fk(&q).unwrap();
    let start = [0.35, 1.15, 1.75];
    let mut out = [0.0; 3];
    let mut dls = Dls::new(&robot, DlsConfig::default());
    c.bench_function("dls/sim start 0.05 rad away", |b| {
        b.iter(|| dls.solve_into(black_box(target), &start, &mut out).unwrap())
    });
    let mut cf = ClosedForm::new(&robot).unwrap();
    c.bench_function("analytic/sim nearest branch", |b| {
        b.iter(|| cf.solve_into(black_box(target), &start, &mut out).unwrap())
    });
}

/// URDF arms: FK, the 6×n Jacobian, a warm pose solve (start 0.1 rad from
/// the answer, 1e-9 m / 1e-9 rad) and a cold global one (defaults).
fn urdf_benches(c: &mut Criterion) {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    for (name, chain) in [
        (
            "panda",
            Chain::from_urdf_file(
                &root.join("tests/fixtures/panda.urdf"),
                None,
                Some("panda_hand_tcp"),
            )
            .unwrap(),
        ),
        (
            "six-axis",
            Chain::from_urdf_file(&root.join("../../robots/six-axis.urdf"), None, None).unwrap(),
        ),
    ] {
        let n = chain.dof();
        let q: Vec<f64> = (0..n)
            .map(|i| {
                let (lo, hi) = chain.limits(i);
                lo + (0.3 + 0.05 * i as f64) * (hi - lo)
            })
            .collect();
        c.bench_function(&format!("fk_pose/{name}"), |b| {
            b.iter(|| chain.fk_pose(black_box(&q)).unwrap())
        });
        // The same chain behind `Robot` (what the commands and the
        // pipeline call): the dispatch on the robot's form.
        let robot = Robot::from_chain(chain.clone(), None).unwrap();
        c.bench_function(&format!("robot fk_pose/{name}"), |b| {
            b.iter(|| robot.fk_pose(black_box(&q)).unwrap())
        });
        // 1,024 configurations spread over the limits (the sine and cosine
        // see every quadrant): one at a time, then the batch FK.
        let rows: Vec<f64> = (0..1024 * n)
            .map(|k| {
                let (lo, hi) = chain.limits(k % n);
                lo + (k as f64 * 0.618_033_988_749_894_8) % 1.0 * (hi - lo)
            })
            .collect();
        c.bench_function(&format!("fk_pose x1024 random/{name}"), |b| {
            b.iter(|| {
                let mut acc = 0.0;
                for q in black_box(&rows).chunks_exact(n) {
                    acc += chain.fk_pose(q).unwrap().translation[0];
                }
                acc
            })
        });
        c.bench_function(&format!("fk_pose_rows x1024 random/{name}"), |b| {
            b.iter(|| {
                let mut acc = 0.0;
                chain
                    .fk_pose_rows(black_box(&rows), |_, p, _| acc += p.translation[0])
                    .unwrap();
                acc
            })
        });
        c.bench_function(
            &format!("fk_pose_rows+quaternion x1024 random/{name}"),
            |b| {
                b.iter(|| {
                    let mut acc = 0.0;
                    chain
                        .fk_pose_rows(black_box(&rows), |_, _, quaternion| acc += quaternion[0])
                        .unwrap();
                    acc
                })
            },
        );
        let mut jac = vec![0.0; 6 * n];
        c.bench_function(&format!("fk_pose_jacobian/{name}"), |b| {
            b.iter(|| chain.fk_pose_jacobian(black_box(&q), &mut jac).unwrap())
        });
        let target = chain.fk_pose(&q).unwrap();
        let start: Vec<f64> = q
            .iter()
            .enumerate()
            .map(|(i, v)| v + if i % 2 == 0 { 0.1 } else { -0.1 })
            .collect();
        let mut out = vec![0.0; n];
        let mut warm = PoseDls::new(
            chain.clone(),
            PoseDlsConfig {
                position_tolerance: 1e-9,
                orientation_tolerance: 1e-9,
                ..PoseDlsConfig::default()
            },
        );
        c.bench_function(&format!("pose-dls/{name} warm 0.1 rad"), |b| {
            b.iter(|| {
                warm.solve_pose_into(black_box(&target), &start, &mut out)
                    .unwrap()
            })
        });
        let mut global = Global::new(chain.clone(), GlobalConfig::default()).unwrap();
        let mid: Vec<f64> = (0..n)
            .map(|i| {
                let (lo, hi) = chain.limits(i);
                0.5 * (lo + hi)
            })
            .collect();
        c.bench_function(&format!("global/{name} cold from mid-limits"), |b| {
            b.iter(|| {
                global
                    .solve_pose_into(black_box(&target), &mid, &mut out)
                    .unwrap()
            })
        });
    }
}

/// Sine and cosine of 1,024 angles spread over ±2π (what FK of random
/// configurations asks): libm's against [`nik_kinematics::trig`]'s, one
/// angle at a time.
fn trig_benches(c: &mut Criterion) {
    let angles: Vec<f64> = (0..1024)
        .map(|k| ((k as f64 * 0.618_033_988_749_894_8) % 1.0 - 0.5) * 4.0 * std::f64::consts::PI)
        .collect();
    c.bench_function("sin_cos x1024/libm", |b| {
        b.iter(|| {
            let mut acc = 0.0;
            for &x in black_box(&angles) {
                let (s, c) = x.sin_cos();
                acc += s + c;
            }
            acc
        })
    });
    c.bench_function("sin_cos x1024/nik", |b| {
        b.iter(|| {
            let mut acc = 0.0;
            for &x in black_box(&angles) {
                let (s, c) = nik_kinematics::trig::sin_cos(x);
                acc += s + c;
            }
            acc
        })
    });
}

criterion_group!(kinematics, benches, urdf_benches, trig_benches);
criterion_main!(kinematics);
