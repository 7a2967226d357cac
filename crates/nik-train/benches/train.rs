//! Seconds per training epoch, on the engine `nik train` runs (the CPU
//! engine, `nik_train::cpu`).
//!
//! * `train/...`: one `train` call of one epoch on the default SPEC 2 sim
//!   dataset (135,000 rows, 121,500 trained, batch 450), i.e. 270
//!   optimizer steps plus the validation pass and the (small) setup.
//! * `epoch/...`: `train`'s epoch loop alone on the same dataset and
//!   config (nik's recipe: fresh rows every epoch, the position loss,
//!   one-cycle; 6-128-128-64-3, adam, swish, mse), 1 and 2 threads: the
//!   rows drawn, the shuffle and the 270 batch steps, without validation.
//!
//! `cargo bench -p nik-train --bench train` (`-- epoch` for the second group only)

use criterion::{Criterion, criterion_group, criterion_main};
use nik_data::{DatasetConfig, generate};
use nik_train::bench::Epochs;
use nik_train::{TrainConfig, train};
use std::hint::black_box;

fn train_benches(c: &mut Criterion) {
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

fn epoch_benches(c: &mut Criterion) {
    let robot = nik_kinematics::preset("sim").unwrap();
    let data = generate(&robot, &DatasetConfig::default()).unwrap();
    let mut group = c.benchmark_group("epoch");
    group.sample_size(10);
    for threads in [1, 2] {
        // The recipe's 170 epochs: more than the benchmark times, so the
        // one-cycle rate stays within its schedule.
        let cfg = TrainConfig {
            threads,
            ..TrainConfig::default()
        };
        let mut epochs = Epochs::new(&robot, &data, &cfg).unwrap();
        group.bench_function(
            format!("nik train's epoch loop, sim 135k, adam/swish/mse, {threads} thread(s)"),
            |b| b.iter(|| black_box(epochs.run().unwrap())),
        );
    }
    group.finish();
}

criterion_group!(benches, train_benches, epoch_benches);
criterion_main!(benches);
