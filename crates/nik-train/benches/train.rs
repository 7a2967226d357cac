//! Seconds per training epoch.
//!
//! * `train/...`: one `train` call of one epoch on the default SPEC 2 sim
//!   dataset (135,000 rows, 121,500 trained, batch 450), i.e. 270
//!   optimizer steps plus the validation pass and the (small) setup.
//! * `epoch/...`: the batch loop alone on 135,000 synthetic rows (300
//!   batches of 450, 6-128-128-64-3, swish, mse, adam), through the burn
//!   path (`train`'s loop: autodiff parts on a pool, Keras step) and
//!   through the burn-free CPU engine (`nik_train::cpu`), 1 and 2 threads.
//!
//! `cargo bench -p nik-train --bench train` (`-- epoch` for the second group only)

use criterion::{Criterion, criterion_group, criterion_main};
use nik_data::{DatasetConfig, generate};
use nik_infer::Activation;
use nik_train::cpu::bench::{BurnEpoch, CpuEpoch, EpochData, Setup};
use nik_train::{LossKind, OptimizerKind, TrainConfig, train};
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
    let data = EpochData::synthetic(135_000, 6, 3, 1);
    let mut group = c.benchmark_group("epoch");
    group.sample_size(10);
    for threads in [1, 2] {
        let setup = Setup {
            hidden: vec![128, 128, 64],
            act: Activation::Swish,
            loss: LossKind::Mse,
            optimizer: OptimizerKind::Adam,
            lr: 1e-3,
            batch: 450,
            threads,
            seed: 0,
        };
        let mut burn = BurnEpoch::new(setup.clone(), &data);
        let mut cpu = CpuEpoch::new(setup, &data);
        // The same batches and steps: the two agree on the first epoch's loss.
        let (lb, lc) = (burn.run(&data), cpu.run(&data));
        eprintln!("{threads} thread(s): first-epoch mean loss burn {lb:.6}, cpu {lc:.6}");
        group.bench_function(format!("burn, 300 x 450, {threads} thread(s)"), |b| {
            b.iter(|| black_box(burn.run(&data)))
        });
        group.bench_function(format!("cpu engine, 300 x 450, {threads} thread(s)"), |b| {
            b.iter(|| black_box(cpu.run(&data)))
        });
    }
    group.finish();
}

criterion_group!(benches, train_benches, epoch_benches);
criterion_main!(benches);
