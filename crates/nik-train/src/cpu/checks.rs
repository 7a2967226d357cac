//! The engine's checks that take a kernel: against f64 references and
//! finite differences (against burn's autodiff: `burn_checks.rs`, with the
//! `gpu` feature). The unit tests (`tests.rs`, `kernels.rs`) run them on
//! the portable paths; the
//! AVX-512 runs live in `tests/cpu_kernels.rs`, a harness that reports them
//! ignored, with the reason, on a CPU without AVX-512 (a unit test cannot
//! decide at run time to be ignored, and one that returned early would
//! read as passed). Hidden: not part of nik-train's API.

use nik_infer::{Activation, Dense, Kernel};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::kernels::{Mat, activate_on, matmul, transpose_on};
use super::*;
use crate::init::{Init, initial_layers};

/// Seeded values uniform in `[-2, 2)`.
pub(crate) fn uniform(n: usize, seed: u64) -> Vec<f32> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n)
        .map(|_| ((rng.next_u64() >> 40) as f32 / (1u64 << 24) as f32) * 4.0 - 2.0)
        .collect()
}

/// Seeded values in `[-1, 1)` (xorshift).
fn random(n: usize, seed: u64) -> Vec<f32> {
    let mut s = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
    (0..n)
        .map(|_| {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            ((s >> 40) as f32 / (1u64 << 24) as f32) * 2.0 - 1.0
        })
        .collect()
}

/// `|a - b| <= tol * (|b| + rms(b))` element-wise (the rms keeps
/// near-cancelled entries from demanding more than f32 can give).
pub(crate) fn assert_close(what: &str, got: &[f32], want: &[f32], tol: f64) {
    assert_eq!(got.len(), want.len(), "{what}: lengths");
    let rms = (want.iter().map(|&v| (v as f64).powi(2)).sum::<f64>() / want.len() as f64).sqrt();
    for (i, (&a, &b)) in got.iter().zip(want).enumerate() {
        let (a, b) = (a as f64, b as f64);
        assert!(
            (a - b).abs() <= tol * (b.abs() + rms),
            "{what}[{i}]: {a:e} vs {b:e} (rms {rms:e})"
        );
    }
}

/// f64 loss of a batch through `layers` (nik-infer layout), for finite
/// differences (here and in `train.rs`'s tests).
pub(crate) fn loss_f64(
    layers: &[Dense],
    act: Activation,
    loss: LossKind,
    x: &[f32],
    y: &[f32],
) -> f64 {
    let (inputs, outputs) = (layers[0].inputs, layers.last().unwrap().outputs);
    let rows = x.len() / inputs;
    let mut total = 0.0;
    for r in 0..rows {
        let mut h: Vec<f64> = x[r * inputs..(r + 1) * inputs]
            .iter()
            .map(|&v| v as f64)
            .collect();
        for (k, l) in layers.iter().enumerate() {
            h = (0..l.outputs)
                .map(|o| {
                    let s = (0..l.inputs)
                        .map(|i| l.weight[o * l.inputs + i] as f64 * h[i])
                        .sum::<f64>()
                        + l.bias[o] as f64;
                    if k + 1 < layers.len() {
                        act.apply(s)
                    } else {
                        s
                    }
                })
                .collect();
        }
        for j in 0..outputs {
            total += crate::loss::loss_reference(loss, h[j] - y[r * outputs + j] as f64);
        }
    }
    total / (rows * outputs) as f64
}

/// The products of `kernel` against f64, for every tile height and masked
/// width, with a transposed lhs (the weight-gradient product) and a
/// padded dst that must stay untouched outside its columns.
pub fn matmul_matches_f64(kernel: MatKernel) {
    for &(m, n, k) in &[
        (1, 1, 1),
        (13, 3, 7),
        (25, 6, 225),
        (9, 17, 5),
        (30, 64, 128),
        (17, 128, 6),
        (225, 128, 128),
        (5, 80, 3),
        (64, 49, 33),
    ] {
        for transposed in [false, true] {
            let a = random(m * k, 1 + m as u64);
            let b = random(k * n, 2 + n as u64);
            let (a_rs, a_cs) = if transposed { (1, m) } else { (k, 1) };
            let dst_rs = n + 3;
            let mut want = vec![0.0f64; m * n];
            for r in 0..m {
                for c in 0..n {
                    want[r * n + c] = (0..k)
                        .map(|i| a[r * a_rs + i * a_cs] as f64 * b[i * n + c] as f64)
                        .sum();
                }
            }
            let mut dst = vec![f32::NAN; m * dst_rs];
            matmul(
                kernel,
                m,
                n,
                k,
                &mut dst,
                dst_rs,
                Mat {
                    data: &a,
                    rs: a_rs,
                    cs: a_cs,
                },
                Mat {
                    data: &b,
                    rs: n,
                    cs: 1,
                },
                None,
            );
            for r in 0..m {
                for c in 0..dst_rs {
                    let got = dst[r * dst_rs + c];
                    if c < n {
                        let w = want[r * n + c];
                        assert!(
                            (got as f64 - w).abs() <= 1e-5 * (1.0 + w.abs()) * (k as f64).sqrt(),
                            "{kernel:?} {m}x{n}x{k} t={transposed} ({r},{c}): {got} vs {w}"
                        );
                    } else {
                        assert!(got.is_nan(), "{kernel:?} wrote outside dst's columns");
                    }
                }
            }
        }
    }
}

/// `kernel`'s hidden activations (bias included) against the f64
/// formulas and the portable code: bit-equal to it on the portable paths,
/// within a few ulp with AVX-512 (whose `exp` fuses its multiply-adds).
pub fn activations_match_f64(kernel: Kernel) {
    let w = 37;
    let z0: Vec<f32> = random(w * 9, 3).iter().map(|v| 12.0 * v).collect();
    let bias = random(w, 4);
    for act in Activation::ALL {
        let (mut z, mut d) = (z0.clone(), vec![0.0; z0.len()]);
        activate_on(kernel, act, &mut z, &bias, &mut d);
        let (mut zp, mut dp) = (z0.clone(), vec![0.0; z0.len()]);
        activate_on(Kernel::Scalar, act, &mut zp, &bias, &mut dp);
        if kernel != Kernel::Avx512 {
            assert_eq!((&z, &d), (&zp, &dp), "{act} {kernel}: the portable bits");
        }
        for i in 0..z0.len() {
            let x = z0[i] as f64 + bias[i % w] as f64;
            let s = 1.0 / (1.0 + (-x).exp());
            let (fy, fd) = match act {
                Activation::Relu => (x.max(0.0), if x > 0.0 { 1.0 } else { 0.0 }),
                Activation::Swish => (x * s, s * (1.0 + x * (1.0 - s))),
                Activation::Sigmoid => (s, s * (1.0 - s)),
                Activation::Tanh => (x.tanh(), 1.0 - x.tanh().powi(2)),
            };
            for (got, want, what) in [
                (z[i], fy, "value"),
                (d[i], fd, "derivative"),
                (zp[i], fy, "portable value"),
                (dp[i], fd, "portable derivative"),
            ] {
                assert!(
                    (got as f64 - want).abs() <= 2e-6 * (1.0 + want.abs()),
                    "{act} {kernel} {what} at {x}: {got} vs {want}"
                );
            }
            assert!(
                (z[i] - zp[i]).abs() <= 4.0 * f32::EPSILON * (1.0 + zp[i].abs()),
                "{act} {kernel} at {x}"
            );
        }
    }
}

/// `kernel`'s transposes, on shapes with and without whole 16 × 16 blocks.
pub fn transposes_are_transposes(kernel: Kernel) {
    for (rows, cols) in [
        (6, 13),
        (128, 6),
        (128, 128),
        (64, 128),
        (3, 64),
        (37, 50),
        (16, 16),
    ] {
        let src: Vec<f32> = (0..rows * cols).map(|v| v as f32).collect();
        let mut dst = vec![f32::NAN; rows * cols];
        transpose_on(kernel, &src, rows, cols, &mut dst);
        for r in 0..rows {
            for c in 0..cols {
                assert_eq!(
                    dst[c * rows + r],
                    src[r * cols + c],
                    "{kernel} {rows}x{cols} ({r}, {c})"
                );
            }
        }
    }
}

/// Gradients on `kernel`'s products against f64 central differences of
/// the f64 loss.
pub fn gradients_match_finite_differences(kernel: MatKernel) {
    let dense = initial_layers(&[6, 9, 17, 3], 11, Init::PyTorch);
    let mlp = CpuMlp::from_dense(&dense);
    let rows = 10;
    let x = uniform(rows * 6, 4);
    let y = uniform(rows * 3, 5);
    // Relu and mae have kinks; these smooth pairs exercise every layer.
    for (act, loss) in [
        (Activation::Swish, LossKind::Mse),
        (Activation::Tanh, LossKind::LogCosh),
        (Activation::Sigmoid, LossKind::Huber),
    ] {
        let mut ws = Workspace::new(&mlp, rows, kernel);
        let mut g = vec![0.0; mlp.len()];
        let l = mlp.gradients(&mut ws, act, loss, &x, &y, rows, rows * 3, &mut g);
        let l0 = loss_f64(&dense, act, loss, &x, &y);
        assert!(
            (l / 30.0 - l0).abs() < 1e-5 * (1.0 + l0),
            "{act}/{loss}: loss"
        );
        let h = 1e-3;
        for (k, layer) in dense.iter().enumerate() {
            let (wr, br) = mlp.layer_ranges(k);
            let fd = |bias: bool, idx: usize| {
                let (mut plus, mut minus) = (dense.clone(), dense.clone());
                let (p, m) = if bias {
                    (&mut plus[k].bias[idx], &mut minus[k].bias[idx])
                } else {
                    (&mut plus[k].weight[idx], &mut minus[k].weight[idx])
                };
                *p += h as f32;
                *m -= h as f32;
                (loss_f64(&plus, act, loss, &x, &y) - loss_f64(&minus, act, loss, &x, &y))
                    / (2.0 * h)
            };
            for idx in [
                0,
                layer.inputs + 1,
                layer.weight.len() / 2,
                layer.weight.len() - 1,
            ] {
                let (got, want) = (g[wr.start + idx] as f64, fd(false, idx));
                assert!(
                    (got - want).abs() < 2e-4 * (1.0 + want.abs()),
                    "{act}/{loss} {kernel:?} layer {k} w[{idx}]: {got} vs {want}"
                );
            }
            for o in 0..layer.outputs {
                let (got, want) = (g[br.start + o] as f64, fd(true, o));
                assert!(
                    (got - want).abs() < 2e-4 * (1.0 + want.abs()),
                    "{act}/{loss} {kernel:?} layer {k} b[{o}]: {got} vs {want}"
                );
            }
        }
    }
}

/// A batch split in two parts over two threads on `kernel`'s products:
/// close to the whole batch, bit-equal to the parts computed by hand and
/// summed in order, and to itself when run again.
/// The batch the data-parallel checks split: a 6-48-33-3 network, `rows`
/// rows of inputs and targets, and a pool of two threads.
pub(crate) struct SplitBatch {
    pub mlp: CpuMlp,
    pub rows: usize,
    pub x: Vec<f32>,
    pub y: Vec<f32>,
    pub pool: rayon::ThreadPool,
}

impl SplitBatch {
    pub(crate) fn new() -> SplitBatch {
        let dense = initial_layers(&[6, 48, 33, 3], 3, Init::PyTorch);
        let rows = 45;
        SplitBatch {
            mlp: CpuMlp::from_dense(&dense),
            rows,
            x: uniform(rows * 6, 6),
            y: uniform(rows * 3, 7),
            pool: rayon::ThreadPoolBuilder::new()
                .num_threads(2)
                .build()
                .unwrap(),
        }
    }
}

pub fn parts_sum_to_the_whole_batch(kernel: MatKernel) {
    let SplitBatch {
        mlp,
        rows,
        x,
        y,
        pool,
    } = SplitBatch::new();
    for (act, loss) in [
        (Activation::Swish, LossKind::Mse),
        (Activation::Relu, LossKind::Mae),
    ] {
        let mut ws = Workspace::new(&mlp, rows, kernel);
        let mut whole = vec![0.0; mlp.len()];
        let lw = mlp.gradients(&mut ws, act, loss, &x, &y, rows, rows * 3, &mut whole);
        let mut dp = DataParallel::with_kernel(&mlp, 2, rows, kernel);
        assert_eq!(
            dp.split(rows).collect::<Vec<_>>(),
            vec![0..23, 23..45],
            "contiguous parts of ceil(rows / parts) rows"
        );
        let mut split = vec![f32::NAN; mlp.len()];
        let ls = dp.gradients(&pool, &mlp, act, loss, &x, &y, rows, &mut split);
        assert!(
            (ls - lw).abs() <= 1e-9 * lw.abs(),
            "{act}/{loss}: loss {ls} vs {lw}"
        );
        assert_close(
            &format!("{act}/{loss} {kernel:?} split"),
            &split,
            &whole,
            1e-5,
        );
        // The parts by hand, summed in order: the same bits.
        let mut by_hand = vec![0.0f32; mlp.len()];
        for r in dp.split(rows) {
            let mut g = vec![0.0; mlp.len()];
            let mut ws = Workspace::new(&mlp, r.len(), kernel);
            mlp.gradients(
                &mut ws,
                act,
                loss,
                &x[r.start * 6..r.end * 6],
                &y[r.start * 3..r.end * 3],
                r.len(),
                rows * 3,
                &mut g,
            );
            if r.start == 0 {
                by_hand = g;
            } else {
                by_hand.iter_mut().zip(&g).for_each(|(a, b)| *a += b);
            }
        }
        assert_eq!(split, by_hand, "{act}/{loss}: parallel = sequential parts");
        // Again (buffers reused): the same bits.
        let mut again = vec![0.0; mlp.len()];
        dp.gradients(&pool, &mlp, act, loss, &x, &y, rows, &mut again);
        assert_eq!(split, again);
    }
}
