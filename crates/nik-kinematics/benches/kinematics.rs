use criterion::{Criterion, criterion_group, criterion_main};
use nik_kinematics::{ClosedForm, Dls, DlsConfig, Solver, preset};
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

criterion_group!(kinematics, benches);
criterion_main!(kinematics);
