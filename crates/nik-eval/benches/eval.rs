use criterion::{Criterion, criterion_group, criterion_main};
use nik_eval::{Shape, metrics, spec_path, track};
use nik_kinematics::{ClosedForm, Dls, DlsConfig, preset};
use std::hint::black_box;

fn benches(c: &mut Criterion) {
    let robot = preset("sim").unwrap();
    let path = spec_path("sim", Shape::Star).unwrap();
    let mut cf = ClosedForm::new(&robot).unwrap();
    c.bench_function("track/sim star analytic (400 points)", |b| {
        b.iter(|| track(&robot, &mut cf, black_box(&path)).unwrap())
    });
    let mut dls = Dls::new(&robot, DlsConfig::default());
    c.bench_function("track/sim star dls (400 points)", |b| {
        b.iter(|| track(&robot, &mut dls, black_box(&path)).unwrap())
    });
    let t = track(&robot, &mut cf, &path).unwrap();
    c.bench_function("metrics/400 points", |b| {
        b.iter(|| metrics("sim", "star", "analytic", black_box(&t)))
    });
}

criterion_group!(eval, benches);
criterion_main!(eval);
