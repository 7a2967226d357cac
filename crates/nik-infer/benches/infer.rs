//! Inference speed: the SPEC network (6 -> 128 -> 128 -> 64 -> 3, swish)
//! with random weights.
//!
//! `cargo bench -p nik-infer --bench infer -- --warm-up-time 1 --measurement-time 5`

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use nik_infer::{Activation, Kernel, Model, NetSolver, Network, OutputMode, Scratch, SplitMix64};
use nik_kinematics::{Solver, preset};

const BATCH: usize = 10_000;

fn model() -> Model {
    let robot = preset("sim").unwrap();
    nik_infer::testing::random_model(
        &robot,
        &[128, 128, 64],
        Activation::Swish,
        OutputMode::Residual,
        42,
    )
}

fn inputs(rows: usize) -> Vec<f32> {
    let mut rng = SplitMix64::new(7);
    (0..rows)
        .flat_map(|_| {
            [
                rng.uniform(-0.3, 0.3) as f32,
                rng.uniform(0.1, 0.4) as f32,
                rng.uniform(-0.3, 0.3) as f32,
                rng.uniform(-1.5, 1.5) as f32,
                rng.uniform(0.0, 3.1) as f32,
                rng.uniform(0.4, 2.9) as f32,
            ]
        })
        .collect()
}

fn single_query(c: &mut Criterion) {
    let model = model();
    let x = inputs(1);
    let mut g = c.benchmark_group("single_query");
    for kernel in Kernel::ALL {
        let Some(net) = Network::with_kernel(&model, kernel) else {
            continue;
        };
        let mut scratch = Scratch::new(&net);
        let mut y = [0.0f32; 3];
        g.bench_function(kernel.name(), |b| {
            b.iter(|| {
                net.forward(black_box(&x), &mut y, &mut scratch);
                black_box(y)
            })
        });
    }
    g.finish();
}

fn solve(c: &mut Criterion) {
    let model = model();
    let mut g = c.benchmark_group("solve");
    let target = [0.05, 0.3, 0.1];
    let current = [0.2, 1.4, 1.6];
    let mut out = [0.0; 3];
    for k in [0usize, 2] {
        let mut solver = NetSolver::new(&model, k);
        let name = format!("{}({k})", solver.name());
        g.bench_function(name, |b| {
            b.iter(|| {
                let info = solver
                    .solve_into(black_box(target), black_box(&current), &mut out)
                    .unwrap();
                black_box((info, out))
            })
        });
    }
    g.finish();
}

fn batch(c: &mut Criterion) {
    let model = model();
    let x = inputs(BATCH);
    let mut y = vec![0.0f32; BATCH * 3];
    let mut g = c.benchmark_group("batch_10k");
    g.throughput(Throughput::Elements(BATCH as u64));
    for kernel in Kernel::ALL {
        let Some(net) = Network::with_kernel(&model, kernel) else {
            continue;
        };
        g.bench_function(format!("{}/threads", kernel.name()), |b| {
            b.iter(|| net.forward_batch(black_box(&x), &mut y))
        });
        g.bench_function(format!("{}/single_thread", kernel.name()), |b| {
            b.iter(|| net.forward_batch_single_thread(black_box(&x), &mut y))
        });
    }
    g.finish();
}

criterion_group!(benches, single_query, solve, batch);
criterion_main!(benches);
