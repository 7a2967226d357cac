//! The network's seeded initial weights, in nik-infer's [`Dense`] layout:
//! what every engine starts from (the GPU one loads them into burn).

use nik_infer::Dense;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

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

/// Seeded initial weights for layer widths `sizes`, drawn from a ChaCha8
/// stream of `seed` layer by layer: the weight row-major
/// `[inputs][outputs]` (the order burn's `Linear` stores it in, which the
/// draws kept when burn was the only engine), then the bias. The result
/// depends on the seed only, and is returned transposed to [`Dense`]'s
/// `weight[o * inputs + i]`.
pub(crate) fn initial_layers(sizes: &[usize], seed: u64, init: Init) -> Vec<Dense> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut uniform = |bound: f64| {
        let u = (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64);
        ((2.0 * u - 1.0) * bound) as f32
    };
    sizes
        .windows(2)
        .map(|w| {
            let (inputs, outputs) = (w[0], w[1]);
            let (weight_bound, bias_bound) = match init {
                Init::PyTorch => {
                    let b = 1.0 / (inputs as f64).sqrt();
                    (b, Some(b))
                }
                Init::Glorot => (nik_infer::glorot_limit(inputs, outputs), None),
            };
            let drawn: Vec<f32> = (0..inputs * outputs)
                .map(|_| uniform(weight_bound))
                .collect();
            let mut weight = vec![0.0f32; inputs * outputs];
            for i in 0..inputs {
                for o in 0..outputs {
                    weight[o * inputs + i] = drawn[i * outputs + o];
                }
            }
            let bias = match bias_bound {
                Some(b) => (0..outputs).map(|_| uniform(b)).collect(),
                None => vec![0.0; outputs],
            };
            Dense {
                inputs,
                outputs,
                weight,
                bias,
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// FNV-1a over the layers' f32 bits, weights then bias, layer by layer.
    fn fingerprint(layers: &[Dense]) -> u64 {
        let mut h: u64 = 0xcbf2_9ce4_8422_2325;
        for v in layers.iter().flat_map(|l| l.weight.iter().chain(&l.bias)) {
            for byte in u64::from(v.to_bits()).to_le_bytes() {
                h ^= u64::from(byte);
                h = h.wrapping_mul(0x0000_0100_0000_01b3);
            }
        }
        h
    }

    #[test]
    fn initial_weights_keep_their_bits() {
        // The fingerprints of the weights burn's `Mlp::init(..).export()`
        // gave before the draws moved here (nik-train at 6badd69): every
        // model trained since starts from these bits.
        let cases = [
            (
                vec![6, 128, 128, 64, 3],
                0,
                Init::PyTorch,
                0xfae8_6637_8914_2de1u64,
            ),
            (vec![15, 37, 20, 6], 5, Init::PyTorch, 0x5e63_99b6_3e7d_8559),
        ];
        for (sizes, seed, init, want) in cases {
            let got = fingerprint(&initial_layers(&sizes, seed, init));
            assert_eq!(got, want, "{sizes:?} seed {seed} {init:?}: {got:#018x}");
        }
    }

    #[test]
    fn init_is_seeded_bounded_and_in_dense_layout() {
        let a = initial_layers(&[6, 5, 3], 7, Init::PyTorch);
        assert_eq!(a, initial_layers(&[6, 5, 3], 7, Init::PyTorch));
        assert_ne!(a, initial_layers(&[6, 5, 3], 8, Init::PyTorch));
        assert_eq!(
            (a[0].inputs, a[0].outputs, a[1].inputs, a[1].outputs),
            (6, 5, 5, 3)
        );
        for (layer, bound) in a.iter().zip([1.0 / 6f32.sqrt(), 1.0 / 5f32.sqrt()]) {
            assert_eq!(
                (layer.weight.len(), layer.bias.len()),
                (layer.inputs * layer.outputs, layer.outputs)
            );
            assert!(
                layer
                    .weight
                    .iter()
                    .chain(&layer.bias)
                    .all(|v| v.abs() <= bound)
            );
        }
        // The stream is drawn [inputs][outputs]: the second draw is the
        // weight from input 0 to output 1, i.e. Dense's weight[1 * inputs + 0].
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let draws: Vec<f32> = (0..2)
            .map(|_| {
                let u = (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64);
                ((2.0 * u - 1.0) / 6f64.sqrt()) as f32
            })
            .collect();
        assert_eq!((a[0].weight[0], a[0].weight[6]), (draws[0], draws[1]));
    }

    #[test]
    fn glorot_init_has_keras_statistics() {
        // Keras's GlorotUniform: U(-l, l) with l = sqrt(6 / (fan_in + fan_out)),
        // so mean 0 and variance l² / 3 = 2 / (fan_in + fan_out); zero biases.
        let layers = initial_layers(&[6, 128, 128, 64, 3], 3, Init::Glorot);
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
        let pytorch = initial_layers(&[6, 128, 128, 64, 3], 3, Init::PyTorch);
        assert!(pytorch[0].weight.iter().any(|w| w.abs() > 0.3));
        assert!(pytorch[0].bias.iter().any(|&b| b != 0.0));
    }
}
