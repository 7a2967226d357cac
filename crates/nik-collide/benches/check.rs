//! One full self-collision check of the Panda (example-robot-data's
//! collision meshes as hulls, its SRDF, the default margin) at seeded
//! random configurations within the limits: `check` (the whole verdict)
//! and `is_free` (the fast path). `cargo bench -p nik-collide`.

use std::hint::black_box;
use std::path::PathBuf;

use criterion::{Criterion, criterion_group, criterion_main};
use nik_collide::CollisionModel;
use nik_kinematics::Chain;
use nik_scene::PackagePaths;

fn panda() -> CollisionModel {
    let urdf = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/example-robot-data/robots/panda_description/urdf/panda.urdf");
    let chain = Chain::from_urdf_file(&urdf, None, Some("panda_hand_tcp")).unwrap();
    let mut m = CollisionModel::from_urdf(&chain, &urdf, &PackagePaths::default()).unwrap();
    m.disable_srdf(&urdf.parent().unwrap().join("../srdf/panda.srdf"))
        .unwrap();
    m
}

fn configurations(m: &CollisionModel, n: usize) -> Vec<Vec<f64>> {
    let mut rng = nik_rng::SplitMix64::new(1);
    (0..n)
        .map(|_| {
            m.chain()
                .joints()
                .iter()
                .map(|j| rng.uniform(j.min, j.max))
                .collect()
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let m = panda();
    let qs = configurations(&m, 1024);
    let free = qs.iter().filter(|q| m.is_free(q)).count();
    eprintln!(
        "panda: {} self pairs, {free}/{} random configurations free at margin {} m",
        m.self_link_pairs().len(),
        qs.len(),
        m.margin()
    );
    let mut k = 0;
    c.bench_function("panda check (full verdict)", |b| {
        b.iter(|| {
            k = (k + 1) % qs.len();
            black_box(m.check(black_box(&qs[k])).unwrap())
        })
    });
    c.bench_function("panda is_free", |b| {
        b.iter(|| {
            k = (k + 1) % qs.len();
            black_box(m.is_free(black_box(&qs[k])))
        })
    });
    // Only free configurations: the fast path's worst case (no early exit).
    let free_qs: Vec<&Vec<f64>> = qs.iter().filter(|q| m.is_free(q)).collect();
    c.bench_function("panda is_free (free configurations only)", |b| {
        b.iter(|| {
            k = (k + 1) % free_qs.len();
            black_box(m.is_free(black_box(free_qs[k])))
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
