//! The MLP as a burn module: loaded from nik-infer's [`Dense`] layout (the
//! seeded initial weights of [`crate::init`]) and exported back to it.

use burn::module::{Module, Param};
use burn::nn::Linear;
use burn::tensor::{Device, Tensor, TensorData};
use nik_infer::{Activation, Dense};

use super::loss::activate;
use crate::init::{Init, initial_layers};

/// `[inputs] -> hidden... -> outputs`, the last layer linear. burn's
/// `Linear` stores its weight as `[inputs, outputs]` (`y = x W + b`).
#[derive(Module, Debug)]
pub struct Mlp {
    pub layers: Vec<Linear>,
}

/// One layer's tensors, for the functional forward pass.
pub(crate) type LayerTensors = (Tensor<2>, Tensor<1>);

/// The forward pass over explicit layer tensors: hidden layers activated,
/// the last linear. `fused` selects [`super::fused`]'s activations (flex
/// tensors only) over burn's composite ones.
pub(crate) fn forward_layers(
    layers: &[LayerTensors],
    act: Activation,
    fused: bool,
    mut x: Tensor<2>,
) -> Tensor<2> {
    let last = layers.len() - 1;
    for (k, (w, b)) in layers.iter().enumerate() {
        x = burn::tensor::module::linear(x, w.clone(), Some(b.clone()));
        if k < last {
            x = activate(act, x, fused);
        }
    }
    x
}

impl Mlp {
    /// The seeded initial weights of [`initial_layers`] on `device`.
    pub fn init(sizes: &[usize], seed: u64, init: Init, device: &Device) -> Mlp {
        Mlp::from_dense(&initial_layers(sizes, seed, init), device)
    }

    /// Layers in nik-infer's layout on `device`: [`Mlp::export`]'s inverse.
    pub fn from_dense(layers: &[Dense], device: &Device) -> Mlp {
        let layers = layers
            .iter()
            .map(|l| {
                let (inputs, outputs) = (l.inputs, l.outputs);
                let mut weight = vec![0.0f32; inputs * outputs];
                for i in 0..inputs {
                    for o in 0..outputs {
                        weight[i * outputs + o] = l.weight[o * inputs + i];
                    }
                }
                Linear {
                    weight: Param::from_tensor(Tensor::from_data(
                        TensorData::new(weight, [inputs, outputs]),
                        device,
                    )),
                    bias: Some(Param::from_tensor(Tensor::from_data(
                        TensorData::new(l.bias.clone(), [outputs]),
                        device,
                    ))),
                }
            })
            .collect();
        Mlp { layers }
    }

    /// `decay * self + (1 - decay) * other`, detached: one step of an
    /// exponential moving average of `other`'s weights.
    pub(crate) fn blend(&self, other: &Mlp, decay: f64) -> Mlp {
        let mix = |a: Tensor<2>, b: Tensor<2>| {
            (a.mul_scalar(decay) + b.detach().mul_scalar(1.0 - decay)).detach()
        };
        let layers = self
            .tensors()
            .into_iter()
            .zip(other.tensors())
            .map(|((aw, ab), (bw, bb))| {
                let bias = (ab.mul_scalar(decay) + bb.detach().mul_scalar(1.0 - decay)).detach();
                Linear {
                    weight: Param::from_tensor(mix(aw, bw)),
                    bias: Some(Param::from_tensor(bias)),
                }
            })
            .collect();
        Mlp { layers }
    }

    /// The current layer tensors (shared with the parameters, not copied).
    pub(crate) fn tensors(&self) -> Vec<LayerTensors> {
        self.layers
            .iter()
            .map(|l| {
                let b = l.bias.as_ref().expect("nik layers have a bias");
                (l.weight.val(), b.val())
            })
            .collect()
    }

    /// The network output for normalised inputs `x` (`fused`: see [`forward_layers`]).
    #[cfg(test)]
    pub fn forward(&self, act: Activation, fused: bool, x: Tensor<2>) -> Tensor<2> {
        forward_layers(&self.tensors(), act, fused, x)
    }

    /// The weights in nik-infer's layout: `weight[o * inputs + i]`, i.e.
    /// burn's `[inputs, outputs]` transposed.
    pub fn export(&self) -> Vec<Dense> {
        self.tensors()
            .into_iter()
            .map(|(w, b)| {
                let [inputs, outputs] = w.dims();
                let w: Vec<f32> = to_vec(w.into_data());
                let mut weight = vec![0.0f32; inputs * outputs];
                for i in 0..inputs {
                    for o in 0..outputs {
                        weight[o * inputs + i] = w[i * outputs + o];
                    }
                }
                Dense {
                    inputs,
                    outputs,
                    weight,
                    bias: to_vec(b.into_data()),
                }
            })
            .collect()
    }
}

/// The f32 values of tensor data (nik trains in f32 throughout).
pub(crate) fn to_vec(data: TensorData) -> Vec<f32> {
    data.convert::<f32>()
        .try_into_vec::<f32>()
        .expect("f32 tensor data converts to Vec<f32>")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn init_has_the_bits_of_the_burn_free_draws_and_export_transposes() {
        let dev = Device::flex();
        for init in [Init::PyTorch, Init::Glorot] {
            for (sizes, seed) in [(vec![6, 5, 3], 7), (vec![15, 128, 128, 64, 6], 3)] {
                let want = initial_layers(&sizes, seed, init);
                let got = Mlp::init(&sizes, seed, init, &dev).export();
                assert_eq!(got, want, "{sizes:?} seed {seed} {init:?}");
            }
        }
        // Export is the transpose of burn's [in, out] storage: check with a
        // hand forward of one input against burn's.
        let a = initial_layers(&[6, 5, 3], 7, Init::PyTorch);
        let mlp = Mlp::init(&[6, 5, 3], 7, Init::PyTorch, &dev);
        let x = [0.3f32, -0.2, 0.9, 0.1, -0.7, 0.5];
        let t = Tensor::<2>::from_data(TensorData::new(x.to_vec(), [1, 6]), &dev);
        let burn_out = to_vec(mlp.forward(Activation::Tanh, true, t).into_data());
        let mut h: Vec<f64> = x.iter().map(|&v| v as f64).collect();
        for (k, l) in a.iter().enumerate() {
            h = (0..l.outputs)
                .map(|o| {
                    let s: f64 = (0..l.inputs)
                        .map(|i| l.weight[o * l.inputs + i] as f64 * h[i])
                        .sum::<f64>()
                        + l.bias[o] as f64;
                    if k == 0 { s.tanh() } else { s }
                })
                .collect();
        }
        for (b, r) in burn_out.iter().zip(&h) {
            assert!((*b as f64 - r).abs() < 1e-5, "{b} vs {r}");
        }
    }
}
