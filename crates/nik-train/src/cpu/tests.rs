//! The engine against burn's autodiff (`part_gradients`), f64 finite
//! differences and the Keras optimizers of `crate::keras`.
//!
//! One file over 600 lines on purpose: every test shares the references
//! and fixtures at its top, and splitting would only scatter them.

use burn::tensor::{Device, Tensor, TensorData};
use nik_infer::{Activation, Dense};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::*;
use crate::config::OptimizerKind;
use crate::engine::{PartGrads, part_gradients, tensor2};
use crate::keras::{KerasConfig, KerasState};
use crate::net::{Init, Mlp, to_vec};

fn kernels() -> Vec<MatKernel> {
    [MatKernel::Avx512, MatKernel::Gemm]
        .into_iter()
        .filter(|k| k.is_available())
        .collect()
}

/// Seeded values uniform in `[-2, 2)`.
fn uniform(n: usize, seed: u64) -> Vec<f32> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n)
        .map(|_| ((rng.next_u64() >> 40) as f32 / (1u64 << 24) as f32) * 4.0 - 2.0)
        .collect()
}

/// Gradients of burn's `part_gradients` in the flat layout (weights
/// transposed from burn's `[in, out]`).
fn burn_gradients(
    mlp: &Mlp,
    act: Activation,
    loss: LossKind,
    x: &[f32],
    y: &[f32],
    rows: usize,
    elements: usize,
) -> (f64, Vec<f32>) {
    let dev = Device::flex().autodiff();
    let dense = mlp.export();
    let (inputs, outputs) = (dense[0].inputs, dense.last().unwrap().outputs);
    let PartGrads { loss_sum, grads } = part_gradients(
        &mlp.tensors(),
        act,
        true,
        loss,
        tensor2(x.to_vec(), rows, inputs, &dev),
        tensor2(y.to_vec(), rows, outputs, &dev),
        elements,
        None,
    );
    let mut flat = Vec::new();
    for ((gw, gb), l) in grads.into_iter().zip(&dense) {
        let w = to_vec(gw.into_data());
        for o in 0..l.outputs {
            for i in 0..l.inputs {
                flat.push(w[i * l.outputs + o]);
            }
        }
        flat.extend(to_vec(gb.into_data()));
    }
    (loss_sum, flat)
}

/// `|a - b| <= tol * (|b| + rms(b))` element-wise (the rms keeps
/// near-cancelled entries from demanding more than f32 can give).
fn assert_close(what: &str, got: &[f32], want: &[f32], tol: f64) {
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

#[test]
fn dense_round_trip_and_layout() {
    let dense = Mlp::init(&[6, 7, 5, 3], 2, Init::PyTorch, &Device::flex()).export();
    let mlp = CpuMlp::from_dense(&dense);
    assert_eq!(mlp.sizes(), &[6, 7, 5, 3]);
    assert_eq!(mlp.len(), 7 * 7 + 8 * 5 + 6 * 3);
    assert_eq!(mlp.to_dense(), dense);
    let (w, b) = mlp.layer_ranges(1);
    assert_eq!((w, b), (49..84, 84..89));
    assert_eq!(&mlp.params()[49..84], &dense[1].weight[..]);
}

#[test]
fn forward_matches_burn() {
    let dev = Device::flex();
    let burn_mlp = Mlp::init(&[6, 40, 33, 3], 9, Init::PyTorch, &dev);
    let mlp = CpuMlp::from_dense(&burn_mlp.export());
    let rows = 37;
    let x = uniform(rows * 6, 1);
    for act in Activation::ALL {
        let want = to_vec(
            burn_mlp
                .forward(act, true, tensor2(x.clone(), rows, 6, &dev))
                .into_data(),
        );
        for kernel in kernels() {
            let mut ws = Workspace::new(&mlp, 50, kernel);
            let got = mlp.forward(&mut ws, act, &x, rows);
            assert_close(&format!("{act} {kernel:?} outputs"), got, &want, 1e-5);
        }
    }
}

#[test]
fn gradients_match_burns_part_gradients_for_every_activation_and_loss() {
    let dev = Device::flex().autodiff();
    // Hidden widths with tails of every kind (not multiples of 16).
    let burn_mlp = Mlp::init(&[6, 37, 20, 3], 5, Init::PyTorch, &dev);
    let mlp = CpuMlp::from_dense(&burn_mlp.export());
    let rows = 29;
    let x = uniform(rows * 6, 2);
    // Targets spread so that Huber sees both sides of its delta of 1.
    let y: Vec<f32> = uniform(rows * 3, 3).iter().map(|v| 1.5 * v).collect();
    // As one part of a larger batch: the division is by the batch's count.
    let elements = 2 * rows * 3;
    for act in Activation::ALL {
        for loss in LossKind::ALL {
            let (want_loss, want) = burn_gradients(&burn_mlp, act, loss, &x, &y, rows, elements);
            for kernel in kernels() {
                let mut ws = Workspace::new(&mlp, rows, kernel);
                let mut got = vec![f32::NAN; mlp.len()];
                let l = mlp.gradients(&mut ws, act, loss, &x, &y, rows, elements, &mut got);
                let what = format!("{act}/{loss} {kernel:?}");
                assert!(
                    (l - want_loss).abs() <= 1e-5 * want_loss.abs(),
                    "{what}: loss sum {l} vs {want_loss}"
                );
                assert_close(&what, &got, &want, 1e-5);
            }
        }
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

#[test]
fn gradients_match_f64_finite_differences() {
    let dense = Mlp::init(&[6, 9, 17, 3], 11, Init::PyTorch, &Device::flex()).export();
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
        for kernel in kernels() {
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
}

#[test]
fn parts_sum_to_the_whole_batch_and_are_reproducible() {
    let dense = Mlp::init(&[6, 48, 33, 3], 3, Init::PyTorch, &Device::flex()).export();
    let mlp = CpuMlp::from_dense(&dense);
    let rows = 45;
    let x = uniform(rows * 6, 6);
    let y = uniform(rows * 3, 7);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    for kernel in kernels() {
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
                "split as the burn path"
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
    let dense = Mlp::init(&[6, 20, 3], 8, Init::PyTorch, &Device::flex()).export();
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

#[test]
fn optimizers_give_the_bits_of_the_burn_implementation() {
    use burn::optim::Optimizer;
    let dev = Device::flex();
    let n = 1000;
    let t1 = |v: &[f32]| Tensor::<1>::from_data(TensorData::new(v.to_vec(), [n]), &dev);
    for kind in OptimizerKind::ALL {
        let cfg = KerasConfig::new(kind);
        let burn_opt = cfg.build();
        let mut opt = CpuOptimizer::new(cfg, n);
        let mut p = uniform(n, 20);
        let mut bp = t1(&p);
        let mut state: Option<KerasState<1>> = None;
        for step in 0..6 {
            // Gradients over many magnitudes (epsilon's placement matters).
            let g: Vec<f32> = uniform(n, 30 + step)
                .iter()
                .enumerate()
                .map(|(i, v)| v * 10f32.powi(-((i % 8) as i32)))
                .collect();
            let lr = 0.001 * (1.0 + step as f64);
            opt.step(lr, &mut p, &g);
            let (np, ns) = burn_opt.step(lr, bp, t1(&g), state);
            bp = np;
            state = ns;
            assert_eq!(
                p,
                to_vec(bp.clone().into_data()),
                "{kind} step {}",
                step + 1
            );
        }
        let s = state.unwrap_or(KerasState {
            time: 6,
            u_product: 1.0,
            momentum: None,
            velocity: None,
        });
        if kind != OptimizerKind::Sgd {
            assert_eq!(opt.time(), s.time);
        }
        assert_eq!(opt.u_product(), s.u_product, "{kind}");
    }
}

#[test]
fn epochs_track_the_burn_path() {
    // The same seed, batches and optimizer through both paths: the epoch
    // losses agree closely (f32 rounding differs, so not to the bit).
    use super::bench::{BurnEpoch, CpuEpoch, EpochData, Setup};
    let data = EpochData::synthetic(1200, 6, 3, 5);
    for (optimizer, act, loss) in [
        (OptimizerKind::Adam, Activation::Swish, LossKind::Mse),
        (OptimizerKind::Nadam, Activation::Tanh, LossKind::LogCosh),
        (OptimizerKind::Rmsprop, Activation::Relu, LossKind::Huber),
        (OptimizerKind::Sgd, Activation::Sigmoid, LossKind::Mae),
    ] {
        let setup = Setup {
            hidden: vec![24, 16],
            act,
            loss,
            optimizer,
            lr: optimizer.default_lr(),
            batch: 100,
            threads: 2,
            seed: 4,
        };
        let mut burn = BurnEpoch::new(setup.clone(), &data);
        let mut cpu = CpuEpoch::new(setup, &data);
        let mut losses = Vec::new();
        for epoch in 1..=3 {
            let (lb, lc) = (burn.run(&data), cpu.run(&data));
            assert!(
                (lb - lc).abs() <= 1e-4 * lb,
                "{optimizer}/{act}/{loss} epoch {epoch}: burn {lb} vs cpu {lc}"
            );
            losses.push(lc);
        }
        assert!(
            losses[2] < losses[0],
            "{optimizer}/{act}/{loss} trains: {losses:?}"
        );
    }
}
