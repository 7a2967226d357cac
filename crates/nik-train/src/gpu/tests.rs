//! The engines against burn's autodiff on its flex CPU backend, the
//! oracle: gradients, optimizer bits, whole epochs and the validation
//! forward pass of the CPU engine, and the burn engine's own gradients
//! against finite differences.

use burn::optim::Optimizer;
use burn::tensor::{Device, Tensor, TensorData};
use nik_infer::{Activation, OutputMode};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::engine::{BurnEngine, PartGrads, part_gradients, tensor2};
use super::keras::KerasState;
use super::net::{Mlp, to_vec};
use crate::config::{LossKind, OptimizerKind, Schedule, TrainConfig, TrainRows};
use crate::cpu::checks::{loss_f64, uniform};
use crate::cpu::{CpuMlp, CpuOptimizer, MatKernel, Workspace, burn_checks};
use crate::engine::Engine;
use crate::init::Init;
use crate::keras::KerasConfig;
use crate::rows::{STREAM_INIT, derive_seed, prepare};
use crate::train::tests::{validation_cases, validation_config};
use crate::train::{Run, training_pool};
use crate::validation::evaluate;

// The checks that take a kernel run here on the portable ones; their
// AVX-512 runs are in tests/cpu_kernels.rs.

#[test]
fn cpu_forward_matches_burn() {
    burn_checks::forward_matches_burn(MatKernel::Gemm);
}

#[test]
fn cpu_gradients_match_burns_part_gradients_for_every_activation_and_loss() {
    burn_checks::gradients_match_burn(MatKernel::Gemm);
}

#[test]
fn cpu_optimizers_give_the_bits_of_the_burn_implementation() {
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
fn cpu_epochs_track_the_burn_engine() {
    // The same seed, rows, batches and optimizer through both engines in
    // `train`'s own epoch loop: the epoch losses agree closely (f32
    // rounding differs, so not to the bit). The last case is nik's recipe
    // as `nik train` runs it: fresh rows, the position loss, one-cycle.
    let robot = nik_kinematics::preset("sim").unwrap();
    let data = nik_data::generate(
        &robot,
        &nik_data::DatasetConfig {
            sampling: nik_data::Sampling::Grid {
                points_per_joint: 8,
                samples: 2,
            },
            eps: 0.2,
            seed: 1,
        },
    )
    .unwrap();
    let small = |optimizer: OptimizerKind, activation, loss| TrainConfig {
        optimizer,
        activation,
        loss,
        hidden: vec![24, 16],
        batch: 100,
        epochs: 3,
        threads: 2,
        schedule: Schedule::Constant,
        rows: TrainRows::Dataset,
        position_loss: 0.0,
        seed: 4,
        ..TrainConfig::nik()
    };
    let cases = [
        small(OptimizerKind::Adam, Activation::Swish, LossKind::Mse),
        small(OptimizerKind::Nadam, Activation::Tanh, LossKind::LogCosh),
        small(OptimizerKind::Rmsprop, Activation::Relu, LossKind::Huber),
        small(OptimizerKind::Sgd, Activation::Sigmoid, LossKind::Mae),
        TrainConfig {
            hidden: vec![24, 16],
            batch: 100,
            epochs: 3,
            threads: 2,
            seed: 4,
            ..TrainConfig::nik()
        },
    ];
    let pool = training_pool(2).unwrap();
    for cfg in cases {
        let what = format!("{}/{}/{}", cfg.optimizer, cfg.activation, cfg.loss);
        let mut cpu = Run::new(&robot, &data, &cfg, 2, &pool).unwrap();
        let mut burn = Run::new(&robot, &data, &cfg, 2, &pool).unwrap();
        assert!(matches!(cpu.engine, Engine::Cpu(_)));
        let seed = derive_seed(cfg.seed, STREAM_INIT);
        let engine = BurnEngine::new(&cfg, 2, &burn.sizes, seed, Init::PyTorch).unwrap();
        burn.engine = Engine::Burn(Box::new(engine));
        assert_eq!(cpu.engine.current(), burn.engine.current(), "{what}: start");
        let mut losses = Vec::new();
        for epoch in 1..=cfg.epochs {
            let (lc, rc) = pool.install(|| cpu.epoch(&pool, epoch)).unwrap();
            let (lb, rb) = pool.install(|| burn.epoch(&pool, epoch)).unwrap();
            assert_eq!(rc, rb);
            assert!(
                (lb - lc).abs() <= 1e-4 * lb,
                "{what} epoch {epoch}: burn {lb} vs cpu {lc}"
            );
            cpu.end_epoch(0);
            burn.end_epoch(0);
            losses.push(lc);
        }
        assert!(losses[2] < losses[0], "{what} trains: {losses:?}");
    }
}

#[test]
fn cpu_validation_matches_burns_forward() {
    // The validation pass's de-normalised joints against burn's forward of
    // the same weights, de-normalised by hand, in every output mode.
    for (robot, data, runs) in validation_cases() {
        let dof = robot.dof();
        for (mode, act) in runs {
            let (cfg, sizes) = validation_config(&data, dof, mode, act);
            let prep = prepare(&robot, &data, &cfg).unwrap();
            let mlp = Mlp::init(&sizes, 5, Init::PyTorch, &Device::flex());
            let cpu = CpuMlp::from_dense(&mlp.export());
            let mut ws = Workspace::new(&cpu, 16, MatKernel::detect());
            let joints = evaluate(&cpu, &mut ws, &prep, &data, &cfg, true)
                .joints
                .unwrap();
            let n_val = prep.val_rows.len();
            let x = Tensor::<2>::from_data(
                TensorData::new(prep.val_x.clone(), [n_val, sizes[0]]),
                &Device::flex(),
            );
            let y = to_vec(mlp.forward(act, false, x).into_data());
            let mut worst = 0.0f64;
            let inputs = sizes[0];
            for (k, &row) in prep.val_rows.iter().enumerate() {
                let size =
                    prep.raw_input(&prep.val_x[k * inputs..(k + 1) * inputs], inputs - dof - 1);
                for j in 0..dof {
                    let step = y[k * dof + j] as f64 * prep.norm.output_std[j] as f64
                        + prep.norm.output_mean[j] as f64;
                    let q = match mode {
                        OutputMode::Absolute => step,
                        OutputMode::Residual => data.inputs(row)[j] + step,
                        OutputMode::Scaled => data.inputs(row)[j] + size * step,
                    };
                    worst = worst.max((q - joints[k * dof + j]).abs());
                }
            }
            assert!(
                worst <= 1e-5,
                "{} {mode}: burn and nik-train's CPU engine differ by {worst}",
                prep.target
            );
        }
    }
}

#[test]
fn network_gradients_match_finite_differences_and_split_exactly() {
    let dev = Device::flex().autodiff();
    let sizes = [6, 8, 5, 3];
    let mlp = Mlp::init(&sizes, 11, Init::PyTorch, &dev);
    let dense = mlp.export();
    let rows = 10;
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    let mut u = || ((rng.next_u64() >> 40) as f32 / (1u64 << 24) as f32) * 4.0 - 2.0;
    let x: Vec<f32> = (0..rows * 6).map(|_| u()).collect();
    let y: Vec<f32> = (0..rows * 3).map(|_| u()).collect();
    for (act, loss) in [
        (Activation::Swish, LossKind::Mse),
        (Activation::Tanh, LossKind::LogCosh),
    ] {
        let whole = part_gradients(
            &mlp.tensors(),
            act,
            true,
            loss,
            tensor2(x.clone(), rows, 6, &dev),
            tensor2(y.clone(), rows, 3, &dev),
            rows * 3,
            None,
        );
        let halves: Vec<PartGrads> = [(0, 4), (4, 10)]
            .iter()
            .map(|&(a, b)| {
                part_gradients(
                    &mlp.tensors(),
                    act,
                    true,
                    loss,
                    tensor2(x[a * 6..b * 6].to_vec(), b - a, 6, &dev),
                    tensor2(y[a * 3..b * 3].to_vec(), b - a, 3, &dev),
                    rows * 3,
                    None,
                )
            })
            .collect();
        let l0 = loss_f64(&dense, act, loss, &x, &y);
        assert!((whole.loss_sum / 30.0 - l0).abs() < 1e-5 * (1.0 + l0));
        assert!((halves[0].loss_sum + halves[1].loss_sum - whole.loss_sum).abs() < 1e-4);
        for (k, layer) in dense.iter().enumerate() {
            let gw = to_vec(whole.grads[k].0.clone().into_data());
            let gb = to_vec(whole.grads[k].1.clone().into_data());
            let hw: Vec<f32> = to_vec(halves[0].grads[k].0.clone().into_data())
                .iter()
                .zip(to_vec(halves[1].grads[k].0.clone().into_data()))
                .map(|(a, b)| a + b)
                .collect();
            for (a, b) in gw.iter().zip(&hw) {
                assert!(
                    (a - b).abs() <= 1e-6 * (1.0 + a.abs()),
                    "split gradient {a} vs {b}"
                );
            }
            // Central differences in f64 on a few weights and every bias.
            let h = 1e-3;
            let fd = |weight: Option<usize>, bias: Option<usize>| {
                let mut plus = dense.clone();
                let mut minus = dense.clone();
                if let Some(i) = weight {
                    plus[k].weight[i] += h as f32;
                    minus[k].weight[i] -= h as f32;
                }
                if let Some(o) = bias {
                    plus[k].bias[o] += h as f32;
                    minus[k].bias[o] -= h as f32;
                }
                (loss_f64(&plus, act, loss, &x, &y) - loss_f64(&minus, act, loss, &x, &y))
                    / (2.0 * h)
            };
            for idx in [0, layer.inputs + 1, layer.weight.len() - 1] {
                let (o, i) = (idx / layer.inputs, idx % layer.inputs);
                let got = gw[i * layer.outputs + o] as f64; // burn stores [in, out]
                let want = fd(Some(idx), None);
                assert!(
                    (got - want).abs() < 2e-4 * (1.0 + want.abs()),
                    "layer {k} w[{o}][{i}]: {got} vs {want}"
                );
            }
            for (o, &g) in gb.iter().enumerate() {
                let (got, want) = (g as f64, fd(None, Some(o)));
                assert!(
                    (got - want).abs() < 2e-4 * (1.0 + want.abs()),
                    "layer {k} b[{o}]: {got} vs {want}"
                );
            }
        }
    }
}
