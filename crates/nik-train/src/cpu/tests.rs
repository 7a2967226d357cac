//! The engine against f64 references, finite differences and the Keras
//! optimizers' hand-evaluated steps (against burn's autodiff: `crate::gpu`'s
//! tests, with the `gpu` feature). The checks that take a kernel, and the
//! references and fixtures they share with these tests, are in `checks.rs`
//! (public for tests/cpu_kernels.rs).

use nik_infer::{Activation, Kernel};

use super::checks::{self, assert_close, uniform};
use super::*;
use crate::config::OptimizerKind;
use crate::init::{Init, initial_layers};
use crate::keras::KerasConfig;

// The checks that take a kernel run here on the portable ones; their
// AVX-512 runs are in tests/cpu_kernels.rs (ignored, with the reason, on a
// CPU without AVX-512).

#[test]
fn gradients_match_f64_finite_differences() {
    checks::gradients_match_finite_differences(MatKernel::Gemm);
}

#[test]
fn portable_matmul_matches_f64() {
    checks::matmul_matches_f64(MatKernel::Gemm);
}

/// The portable activations (the same bits on AVX2 and the baseline).
#[test]
fn portable_activations_match_f64() {
    checks::activations_match_f64(Kernel::Scalar);
    if Kernel::Avx2.is_available() {
        checks::activations_match_f64(Kernel::Avx2);
    }
}

#[test]
fn portable_transposes_are_transposes() {
    checks::transposes_are_transposes(Kernel::Scalar);
}

#[test]
fn dense_round_trip_and_layout() {
    let dense = initial_layers(&[6, 7, 5, 3], 2, Init::PyTorch);
    let mlp = CpuMlp::from_dense(&dense);
    assert_eq!(mlp.sizes(), &[6, 7, 5, 3]);
    assert_eq!(mlp.len(), 7 * 7 + 8 * 5 + 6 * 3);
    assert_eq!(mlp.to_dense(), dense);
    let (w, b) = mlp.layer_ranges(1);
    assert_eq!((w, b), (49..84, 84..89));
    assert_eq!(&mlp.params()[49..84], &dense[1].weight[..]);
}

#[test]
fn parts_sum_to_the_whole_batch_and_are_reproducible() {
    checks::parts_sum_to_the_whole_batch(MatKernel::Gemm);
    let checks::SplitBatch {
        mlp,
        rows,
        x,
        y,
        pool,
    } = checks::SplitBatch::new();
    // Gathered by index straight from the tables: the same bits as the
    // gathered batch.
    let index: Vec<usize> = (0..rows).map(|r| (r * 7 + 3) % rows).collect();
    let gx: Vec<f32> = index
        .iter()
        .flat_map(|&i| x[i * 6..i * 6 + 6].to_vec())
        .collect();
    let gy: Vec<f32> = index
        .iter()
        .flat_map(|&i| y[i * 3..i * 3 + 3].to_vec())
        .collect();
    let mut dp = DataParallel::new(&mlp, 2, rows);
    let (mut a, mut b) = (vec![0.0; mlp.len()], vec![0.0; mlp.len()]);
    let la = dp.gradients(
        &pool,
        &mlp,
        Activation::Swish,
        LossKind::Huber,
        &gx,
        &gy,
        rows,
        &mut a,
    );
    let lb = dp.gradients_indexed(
        &pool,
        &mlp,
        Activation::Swish,
        LossKind::Huber,
        &x,
        &y,
        &index,
        &mut b,
    );
    assert_eq!((a.clone(), la), (b, lb), "indexed = gathered");
    let mut c = vec![0.0; mlp.len()];
    let lc = dp.gradients_indexed_with(
        &pool,
        &mlp,
        Activation::Swish,
        &x,
        &index,
        &mut c,
        |r, p, d| {
            let t: Vec<f32> = index[r]
                .iter()
                .flat_map(|&i| y[i * 3..i * 3 + 3].to_vec())
                .collect();
            super::kernels::loss_gradient(LossKind::Huber, p, &t, 1.0 / (rows * 3) as f32, d)
        },
    );
    assert_eq!((a, la), (c, lc), "indexed closure = gathered");
    // Fewer rows than parts: one row each; a short last part.
    let mut dp = DataParallel::new(&mlp, 4, rows);
    assert_eq!(dp.split(3).collect::<Vec<_>>(), vec![0..1, 1..2, 2..3]);
    assert_eq!(
        dp.split(10).collect::<Vec<_>>(),
        vec![0..3, 3..6, 6..9, 9..10]
    );
    let mut g = vec![0.0; mlp.len()];
    let l = dp.gradients(
        &pool,
        &mlp,
        Activation::Tanh,
        LossKind::Mse,
        &x[..18],
        &y[..9],
        3,
        &mut g,
    );
    let mut ws = mlp.workspace(3);
    let mut g1 = vec![0.0; mlp.len()];
    let l1 = mlp.gradients(
        &mut ws,
        Activation::Tanh,
        LossKind::Mse,
        &x[..18],
        &y[..9],
        3,
        9,
        &mut g1,
    );
    assert!((l - l1).abs() <= 1e-9 * l1.abs());
    assert_close("3 rows in 3 parts", &g, &g1, 1e-5);
}

#[test]
fn caller_supplied_output_gradient_matches_the_built_in_loss() {
    let dense = initial_layers(&[6, 20, 3], 8, Init::PyTorch);
    let mlp = CpuMlp::from_dense(&dense);
    let rows = 12;
    let x = uniform(rows * 6, 9);
    let y = uniform(rows * 3, 10);
    let mut ws = mlp.workspace(rows);
    let mut want = vec![0.0; mlp.len()];
    let lw = mlp.gradients(
        &mut ws,
        Activation::Swish,
        LossKind::Mse,
        &x,
        &y,
        rows,
        36,
        &mut want,
    );
    // forward, then dLoss/dOutput by hand, then backward.
    let out = mlp.forward(&mut ws, Activation::Swish, &x, rows).to_vec();
    let d: Vec<f32> = out
        .iter()
        .zip(&y)
        .map(|(p, t)| 2.0 * (p - t) * (1.0 / 36.0))
        .collect();
    let mut got = vec![0.0; mlp.len()];
    mlp.backward(&mut ws, &d, &mut got);
    assert_eq!(got, want);
    // The closure forms, single and parallel.
    let mut got2 = vec![0.0; mlp.len()];
    let l2 = mlp.gradients_with(&mut ws, Activation::Swish, &x, rows, &mut got2, |p, d| {
        let mut s = 0.0;
        for ((d, p), t) in d.iter_mut().zip(p).zip(&y) {
            let e = p - t;
            s += (e * e) as f64;
            *d = 2.0 * e * (1.0 / 36.0);
        }
        s
    });
    assert_eq!(got2, want);
    assert!((l2 - lw).abs() < 1e-12);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    let mut dp = DataParallel::new(&mlp, 2, rows);
    let mut got3 = vec![0.0; mlp.len()];
    let l3 = dp.gradients_with(
        &pool,
        &mlp,
        Activation::Swish,
        &x,
        rows,
        &mut got3,
        |r, p, d| {
            let y = &y[r.start * 3..r.end * 3];
            let mut s = 0.0;
            for ((d, p), t) in d.iter_mut().zip(p).zip(y) {
                let e = p - t;
                s += (e * e) as f64;
                *d = 2.0 * e * (1.0 / 36.0);
            }
            s
        },
    );
    assert!((l3 - lw).abs() < 1e-9);
    assert_close("closure, 2 parts", &got3, &want, 1e-5);
}

// ------------------------------------------------------------ optimizers

/// keras.rs's test gradients; p0 = 0.
const G: [[f64; 3]; 2] = [[0.5, 1e-4, -2e-6], [-0.25, 3e-4, 1e-6]];

fn two_steps(kind: OptimizerKind, lr: f64) -> [[f64; 3]; 2] {
    let mut opt = CpuOptimizer::new(KerasConfig::new(kind), 3);
    let mut p = [0.0f32; 3];
    let mut out = [[0.0; 3]; 2];
    for (s, g) in G.iter().enumerate() {
        let g: Vec<f32> = g.iter().map(|&v| v as f32).collect();
        opt.step(lr, &mut p, &g);
        for i in 0..3 {
            out[s][i] = p[i] as f64;
        }
    }
    assert_eq!(opt.time(), 2);
    out
}

fn check(name: &str, got: [[f64; 3]; 2], want: [[f64; 3]; 2]) {
    for s in 0..2 {
        for i in 0..3 {
            let (a, b) = (got[s][i], want[s][i]);
            assert!(
                (a - b).abs() <= 2e-6 * b.abs() + 1e-12,
                "{name} step {} [{i}]: got {a:e}, Keras gives {b:e}",
                s + 1
            );
        }
    }
}

#[test]
fn optimizers_take_keras_two_steps() {
    // The hand-evaluated Keras values of keras.rs's `*_two_keras_steps` tests.
    check(
        "sgd",
        two_steps(OptimizerKind::Sgd, 0.01),
        [[-0.005, -1e-6, 2e-8], [-0.0025, -4e-6, 1e-8]],
    );
    check(
        "rmsprop",
        two_steps(OptimizerKind::Rmsprop, 0.001),
        [
            [-3.162_271_336e-3, -3.146_583_878e-4, 6.324_542_671e-6],
            [-1.687_854_338e-3, -1.219_603_854e-3, 3.162_272_284e-6],
        ],
    );
    check(
        "adam",
        two_steps(OptimizerKind::Adam, 0.001),
        [
            [-9.999_936_755e-4, -9.693_465_700e-4, 3.874_258_867e-4],
            [-1.266_329_208e-3, -1.878_040_297e-3, 4.977_204_416e-4],
        ],
    );
    check(
        "nadam",
        two_steps(OptimizerKind::Nadam, 0.001),
        [
            [-1.062_787_591e-3, -1.061_726_077e-3, 1.012_178_860e-3],
            [-6.701_924_298e-4, -2.053_368_232e-3, 6.429_398_321e-4],
        ],
    );
}
