//! The engine's checks against burn's autodiff (`part_gradients` on the
//! flex CPU backend) that take a kernel: the unit tests (`crate::gpu`'s)
//! run them on the portable paths, `tests/cpu_kernels.rs` on AVX-512.
//! Hidden: not part of nik-train's API.

use burn::tensor::Device;
use nik_infer::Activation;

use super::checks::{assert_close, uniform};
use super::{CpuMlp, MatKernel, Workspace};
use crate::config::LossKind;
use crate::gpu::net::{Mlp, forward_layers, to_vec};
use crate::gpu::{PartGrads, part_gradients, tensor2};
use crate::init::Init;

/// Gradients of burn's `part_gradients` in the flat layout (weights
/// transposed from burn's `[in, out]`).
pub(crate) fn burn_gradients(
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

/// The forward pass on `kernel`'s products against burn's, every activation.
pub fn forward_matches_burn(kernel: MatKernel) {
    let dev = Device::flex();
    let burn_mlp = Mlp::init(&[6, 40, 33, 3], 9, Init::PyTorch, &dev);
    let mlp = CpuMlp::from_dense(&burn_mlp.export());
    let rows = 37;
    let x = uniform(rows * 6, 1);
    for act in Activation::ALL {
        let want = to_vec(
            forward_layers(
                &burn_mlp.tensors(),
                act,
                true,
                tensor2(x.clone(), rows, 6, &dev),
            )
            .into_data(),
        );
        let mut ws = Workspace::new(&mlp, 50, kernel);
        let got = mlp.forward(&mut ws, act, &x, rows);
        assert_close(&format!("{act} {kernel:?} outputs"), got, &want, 1e-5);
    }
}

/// Loss and gradients on `kernel`'s products against burn's
/// `part_gradients`, every activation and loss.
pub fn gradients_match_burn(kernel: MatKernel) {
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
