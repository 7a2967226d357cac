//! The default sim dataset (SPEC 2, 135,000 rows): generate, write Parquet,
//! write CSV, read Parquet, read CSV. Throughput is in rows.

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use nik_data::{DatasetConfig, generate, read, write};
use nik_kinematics::preset;

fn dataset(c: &mut Criterion) {
    let robot = preset("sim").unwrap();
    let cfg = DatasetConfig::default();
    let ds = generate(&robot, &cfg).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let parquet = dir.path().join("sim.parquet");
    let csv = dir.path().join("sim.csv");
    write(&ds, &parquet).unwrap();
    write(&ds, &csv).unwrap();

    let mut g = c.benchmark_group("sim_default_135k");
    g.throughput(Throughput::Elements(ds.rows() as u64));
    g.sample_size(20);
    g.bench_function("generate", |b| {
        b.iter(|| generate(black_box(&robot), black_box(&cfg)).unwrap())
    });
    g.bench_function("write_parquet", |b| {
        b.iter(|| write(black_box(&ds), &parquet).unwrap())
    });
    g.bench_function("write_csv", |b| {
        b.iter(|| write(black_box(&ds), &csv).unwrap())
    });
    g.bench_function("read_parquet", |b| {
        b.iter(|| read(black_box(&parquet)).unwrap())
    });
    g.bench_function("read_csv", |b| b.iter(|| read(black_box(&csv)).unwrap()));
    g.bench_function("generate_and_write_parquet", |b| {
        b.iter(|| write(&generate(&robot, &cfg).unwrap(), &parquet).unwrap())
    });
    g.finish();
}

criterion_group!(benches, dataset);
criterion_main!(benches);
