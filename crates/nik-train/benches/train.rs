//! Seconds per training epoch on the default SPEC 2 sim dataset (135,000
//! rows, 121,500 trained, batch 450): one `train` call of one epoch, i.e.
//! 270 optimizer steps plus the validation pass and the (small) setup.
//!
//! `cargo bench -p nik-train --bench train`

use criterion::{Criterion, criterion_group, criterion_main};
use nik_data::{DatasetConfig, generate};
use nik_train::{TrainConfig, train};
use std::hint::black_box;

fn benches(c: &mut Criterion) {
    let robot = nik_kinematics::preset("sim").unwrap();
    let data = generate(&robot, &DatasetConfig::default()).unwrap();
    let mut group = c.benchmark_group("train");
    group.sample_size(10);
    for threads in [1, 2] {
        let cfg = TrainConfig {
            epochs: 1,
            threads,
            ..TrainConfig::default()
        };
        group.bench_function(
            format!("one epoch, sim 135k, adam/swish/mse, {threads} thread(s)"),
            |b| b.iter(|| train(&robot, black_box(&data), &cfg, &mut |_| {}).unwrap()),
        );
    }
    group.finish();
}

criterion_group!(train_benches, benches);
criterion_main!(train_benches);
