//! The engine against the naive f64 reference, on every kernel this CPU
//! has, every activation, both output modes and odd widths.

mod common;

use common::{random_input, robots, to_f32};
use nik_infer::{Activation, Kernel, Network, OutputMode, Scratch, SplitMix64, Target};

const TOL: f64 = 1e-5;

/// Hidden widths: the SPEC shape, odd widths that leave partial panels
/// for every lane count, a single hidden layer, and no hidden layer (the
/// input and output normalisation then fold into the same layer).
const SHAPES: &[&[usize]] = &[&[128, 128, 64], &[5, 37], &[37, 5, 17], &[33], &[]];

fn kernels() -> Vec<Kernel> {
    let ks: Vec<Kernel> = Kernel::ALL
        .into_iter()
        .filter(|k| k.is_available())
        .collect();
    for k in Kernel::ALL {
        if !k.is_available() {
            eprintln!("note: kernel {k} is not available on this CPU, not tested");
        }
    }
    ks
}

fn max_diff(a: &[f32], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(&x, &y)| (x as f64 - y).abs())
        .fold(0.0, f64::max)
}

#[test]
fn detect_picks_an_available_kernel_and_scalar_always_exists() {
    assert!(Kernel::detect().is_available());
    assert!(Kernel::Scalar.is_available());
    let robot = nik_kinematics::preset("sim").unwrap();
    let model =
        nik_infer::testing::random_model(&robot, &[8], Activation::Relu, OutputMode::Absolute, 1);
    for k in Kernel::ALL {
        assert_eq!(Network::with_kernel(&model, k).is_some(), k.is_available());
    }
    assert_eq!(Network::new(&model).kernel(), Kernel::detect());
}

#[test]
fn every_kernel_matches_the_reference() {
    let mut seed = 0;
    for robot in robots() {
        for &hidden in SHAPES {
            for act in Activation::ALL {
                for mode in Target::Position.output_modes().iter().copied() {
                    seed += 1;
                    let model = nik_infer::testing::random_model(&robot, hidden, act, mode, seed);
                    let mut rng = SplitMix64::new(1000 + seed);
                    // Mostly in-range queries, some far out so the
                    // activations saturate.
                    let queries: Vec<Vec<f32>> = (0..40)
                        .map(|i| {
                            let spread = if i % 5 == 4 { 6.0 } else { 1.0 };
                            to_f32(&random_input(&robot, &mut rng, spread))
                        })
                        .collect();
                    for kernel in kernels() {
                        let net = Network::with_kernel(&model, kernel).unwrap();
                        assert_eq!(net.inputs(), 3 + robot.dof());
                        assert_eq!(net.outputs(), robot.dof());
                        let mut scratch = Scratch::new(&net);
                        let mut out = vec![0.0f32; net.outputs()];
                        for q in &queries {
                            let q64: Vec<f64> = q.iter().map(|&v| v as f64).collect();
                            let want = model.forward_reference(&q64);
                            net.forward(q, &mut out, &mut scratch);
                            let d = max_diff(&out, &want);
                            assert!(
                                d <= TOL,
                                "{kernel} {act} {mode} robot {} hidden {hidden:?}: |diff| {d:e}\n\
                                 got  {out:?}\nwant {want:?}",
                                robot.name()
                            );
                        }
                    }
                }
            }
        }
    }
}

#[test]
fn batch_equals_single_bit_for_bit() {
    let robot = common::five_joint();
    for (i, &hidden) in [&[128usize, 128, 64][..], &[37, 5]].iter().enumerate() {
        for (act, mode) in [
            (Activation::Swish, OutputMode::Residual),
            (Activation::Tanh, OutputMode::Absolute),
        ] {
            let model = nik_infer::testing::random_model(&robot, hidden, act, mode, 77 + i as u64);
            for kernel in kernels() {
                let net = Network::with_kernel(&model, kernel).unwrap();
                let mut scratch = Scratch::new(&net);
                let mut rng = SplitMix64::new(5);
                for rows in [1usize, 7, 10001] {
                    let inputs: Vec<f32> = (0..rows)
                        .flat_map(|_| to_f32(&random_input(&robot, &mut rng, 1.0)))
                        .collect();
                    let mut single = vec![0.0f32; rows * net.outputs()];
                    for (x, y) in inputs
                        .chunks_exact(net.inputs())
                        .zip(single.chunks_exact_mut(net.outputs()))
                    {
                        net.forward(x, y, &mut scratch);
                    }
                    let mut batch = vec![f32::NAN; rows * net.outputs()];
                    net.forward_batch(&inputs, &mut batch);
                    let mut batch1 = vec![f32::NAN; rows * net.outputs()];
                    net.forward_batch_single_thread(&inputs, &mut batch1);
                    for (name, got) in [("forward_batch", &batch), ("single_thread", &batch1)] {
                        for (k, (a, b)) in got.iter().zip(&single).enumerate() {
                            assert_eq!(
                                a.to_bits(),
                                b.to_bits(),
                                "{kernel} {name} rows {rows}: value {k} {a} vs single {b}"
                            );
                        }
                    }
                }
                // Spot-check the batch against the oracle too.
                let x = to_f32(&random_input(&robot, &mut rng, 1.0));
                let mut y = vec![0.0f32; net.outputs()];
                net.forward_batch(&x, &mut y);
                let x64: Vec<f64> = x.iter().map(|&v| v as f64).collect();
                assert!(max_diff(&y, &model.forward_reference(&x64)) <= TOL);
            }
        }
    }
}

#[test]
fn empty_batch_is_fine() {
    let robot = nik_kinematics::preset("sim").unwrap();
    let model =
        nik_infer::testing::random_model(&robot, &[16], Activation::Swish, OutputMode::Absolute, 3);
    let net = Network::new(&model);
    let mut out: Vec<f32> = vec![];
    net.forward_batch(&[], &mut out);
    net.forward_batch_single_thread(&[], &mut out);
    assert!(out.is_empty(), "an empty batch produced {out:?}");
    // An empty batch is a row count of zero, not a length mismatch: one
    // whole row with no room for its output is still refused.
    let row = to_f32(&random_input(&robot, &mut SplitMix64::new(4), 1.0));
    let refused = std::panic::catch_unwind(|| {
        let mut none: Vec<f32> = vec![];
        net.forward_batch(&row, &mut none);
    });
    assert!(
        refused.is_err(),
        "a row without room for its output was accepted"
    );
    // And the engine is unaffected: the next batch matches the oracle.
    let mut y = vec![0.0f32; net.outputs()];
    net.forward_batch(&row, &mut y);
    let x64: Vec<f64> = row.iter().map(|&v| v as f64).collect();
    assert!(max_diff(&y, &model.forward_reference(&x64)) <= TOL, "{y:?}");
}

#[test]
#[should_panic(expected = "input length")]
fn wrong_input_length_panics_with_a_message() {
    let robot = nik_kinematics::preset("sim").unwrap();
    let model =
        nik_infer::testing::random_model(&robot, &[16], Activation::Relu, OutputMode::Absolute, 3);
    let net = Network::new(&model);
    let mut scratch = Scratch::new(&net);
    let mut out = [0.0f32; 3];
    net.forward(&[0.0; 5], &mut out, &mut scratch);
}

#[test]
#[should_panic(expected = "whole number")]
fn ragged_batch_panics_with_a_message() {
    let robot = nik_kinematics::preset("sim").unwrap();
    let model =
        nik_infer::testing::random_model(&robot, &[16], Activation::Relu, OutputMode::Absolute, 3);
    let net = Network::new(&model);
    let mut out = [0.0f32; 6];
    net.forward_batch(&[0.0; 13], &mut out);
}

#[test]
fn residual_mode_adds_the_input_joints() {
    // Same weights, two modes: the difference is exactly q_in (to f32
    // rounding of the folded bias).
    let robot = nik_kinematics::preset("real").unwrap();
    let abs =
        nik_infer::testing::random_model(&robot, &[20], Activation::Tanh, OutputMode::Absolute, 9);
    let mut res = abs.clone();
    res.meta.output_mode = OutputMode::Residual;
    let (na, nr) = (Network::new(&abs), Network::new(&res));
    let (mut sa, mut sr) = (Scratch::new(&na), Scratch::new(&nr));
    let x = [0.1f32, -0.05, 0.2, 0.3, -0.7, 1.1];
    let (mut ya, mut yr) = ([0.0f32; 3], [0.0f32; 3]);
    na.forward(&x, &mut ya, &mut sa);
    nr.forward(&x, &mut yr, &mut sr);
    for j in 0..3 {
        assert!((yr[j] - ya[j] - x[3 + j]).abs() < 1e-6, "{ya:?} {yr:?}");
    }
}

#[test]
#[should_panic(expected = "input_std[1]")]
fn an_invalid_model_is_refused_with_its_error() {
    let robot = nik_kinematics::preset("sim").unwrap();
    let mut model =
        nik_infer::testing::random_model(&robot, &[16], Activation::Relu, OutputMode::Absolute, 3);
    model.meta.normalisation.input_std[1] = -1.0;
    Network::new(&model);
}
