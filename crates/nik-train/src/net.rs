//! The MLP as a burn module, its seeded initialisation and its export to
//! nik-infer's [`Dense`] layout.

use burn::module::{Module, Param};
use burn::nn::Linear;
use burn::tensor::{Device, Tensor, TensorData};
use nik_infer::{Activation, Dense};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::loss::activate;

/// How the initial weights are drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Init {
    /// PyTorch's `nn.Linear` default: weights and biases uniform in
    /// `±1/sqrt(fan_in)`.
    PyTorch,
    /// Keras's `Dense` default: Glorot-uniform weights in
    /// `±sqrt(6 / (fan_in + fan_out))`, zero biases.
    Glorot,
}

/// `[inputs] -> hidden... -> outputs`, the last layer linear. burn's
/// `Linear` stores its weight as `[inputs, outputs]` (`y = x W + b`).
#[derive(Module, Debug)]
pub struct Mlp {
    pub layers: Vec<Linear>,
}

/// One layer's tensors, for the functional forward pass.
pub(crate) type LayerTensors = (Tensor<2>, Tensor<1>);

/// The forward pass over explicit layer tensors: hidden layers activated,
/// the last linear. `fused` selects [`crate::fused`]'s activations (flex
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
    /// Seeded initial weights, drawn from a ChaCha8 stream of `seed` layer
    /// by layer (weight row-major `[inputs][outputs]`, then bias), so the
    /// result depends on the seed only.
    pub fn init(sizes: &[usize], seed: u64, init: Init, device: &Device) -> Mlp {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut uniform = |bound: f64| {
            let u = (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64);
            ((2.0 * u - 1.0) * bound) as f32
        };
        let layers = sizes
            .windows(2)
            .map(|w| {
                let (i, o) = (w[0], w[1]);
                let (weight_bound, bias_bound) = match init {
                    Init::PyTorch => {
                        let b = 1.0 / (i as f64).sqrt();
                        (b, Some(b))
                    }
                    Init::Glorot => (nik_infer::glorot_limit(i, o), None),
                };
                let weight: Vec<f32> = (0..i * o).map(|_| uniform(weight_bound)).collect();
                let bias: Vec<f32> = match bias_bound {
                    Some(b) => (0..o).map(|_| uniform(b)).collect(),
                    None => vec![0.0; o],
                };
                Linear {
                    weight: Param::from_tensor(Tensor::from_data(
                        TensorData::new(weight, [i, o]),
                        device,
                    )),
                    bias: Some(Param::from_tensor(Tensor::from_data(
                        TensorData::new(bias, [o]),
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
    fn init_is_seeded_bounded_and_export_transposes() {
        let dev = Device::flex();
        let a = Mlp::init(&[6, 5, 3], 7, Init::PyTorch, &dev).export();
        let b = Mlp::init(&[6, 5, 3], 7, Init::PyTorch, &dev).export();
        let c = Mlp::init(&[6, 5, 3], 8, Init::PyTorch, &dev).export();
        assert_eq!(a, b);
        assert_ne!(a, c);
        assert_eq!(
            (a[0].inputs, a[0].outputs, a[1].inputs, a[1].outputs),
            (6, 5, 5, 3)
        );
        for (layer, bound) in a.iter().zip([1.0 / 6f32.sqrt(), 1.0 / 5f32.sqrt()]) {
            assert!(
                layer
                    .weight
                    .iter()
                    .chain(&layer.bias)
                    .all(|v| v.abs() <= bound)
            );
        }
        // Export is the transpose of burn's [in, out] storage: check with a
        // hand forward of one input against burn's.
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

    #[test]
    fn glorot_init_has_keras_statistics() {
        // Keras's GlorotUniform: U(-l, l) with l = sqrt(6 / (fan_in + fan_out)),
        // so mean 0 and variance l² / 3 = 2 / (fan_in + fan_out); zero biases.
        let dev = Device::flex();
        let layers = Mlp::init(&[6, 128, 128, 64, 3], 3, Init::Glorot, &dev).export();
        for l in &layers {
            let limit = (6.0 / (l.inputs + l.outputs) as f64).sqrt();
            let n = l.weight.len() as f64;
            let mean = l.weight.iter().map(|&w| w as f64).sum::<f64>() / n;
            let var = l
                .weight
                .iter()
                .map(|&w| (w as f64 - mean).powi(2))
                .sum::<f64>()
                / n;
            let max = l.weight.iter().fold(0f64, |m, &w| m.max((w as f64).abs()));
            let want_var = 2.0 / (l.inputs + l.outputs) as f64;
            // Standard error of the mean: sqrt(var / n); of the variance: ~var * sqrt(0.8 / n).
            assert!(
                mean.abs() < 4.0 * (want_var / n).sqrt(),
                "{}x{}: mean {mean}",
                l.inputs,
                l.outputs
            );
            assert!(
                (var - want_var).abs() < 4.0 * want_var * (0.8 / n).sqrt(),
                "{}x{}: variance {var} vs {want_var}",
                l.inputs,
                l.outputs
            );
            assert!(
                max <= limit && max > 0.9 * limit,
                "{}x{}: max {max} vs limit {limit}",
                l.inputs,
                l.outputs
            );
            assert!(l.bias.iter().all(|&b| b == 0.0));
        }
        // The 6x128 layer's limit is sqrt(6 / 134) = 0.2116, not PyTorch's 1/sqrt(6) = 0.408.
        let pytorch = Mlp::init(&[6, 128, 128, 64, 3], 3, Init::PyTorch, &dev).export();
        assert!(pytorch[0].weight.iter().any(|w| w.abs() > 0.3));
        assert!(pytorch[0].bias.iter().any(|&b| b != 0.0));
    }
}
