//! Hidden activations and training losses as burn tensor functions
//! (differentiable through burn's autodiff); their f64 references are
//! [`crate::loss`]'s.

use std::f64::consts::LN_2;

use burn::tensor::{Tensor, activation};
use nik_infer::Activation;

use super::fused::Fused;
use crate::config::LossKind;

/// Applies a hidden-layer activation element-wise: with `fused` (tensors
/// on the flex CPU device) through [`super::fused`], else burn's own.
pub(crate) fn activate<const D: usize>(act: Activation, x: Tensor<D>, fused: bool) -> Tensor<D> {
    match (act, fused) {
        (Activation::Relu, _) => activation::relu(x),
        (Activation::Tanh, true) => super::fused::fused(Fused::Tanh, x),
        (Activation::Swish, true) => super::fused::fused(Fused::Swish, x),
        (Activation::Sigmoid, true) => super::fused::fused(Fused::Sigmoid, x),
        (Activation::Tanh, false) => activation::tanh(x),
        (Activation::Swish, false) => activation::silu(x),
        (Activation::Sigmoid, false) => activation::sigmoid(x),
    }
}

/// Sum of the element-wise loss of `pred - target`. The training loss is
/// this divided by the batch's element count, i.e. the mean over all
/// elements (Keras: mean over outputs, then over the batch; equal for full
/// rows); a batch split over threads divides each part's sum by the whole
/// batch's count so that the part gradients add up.
pub(crate) fn loss_sum<const D: usize>(
    kind: LossKind,
    pred: Tensor<D>,
    target: Tensor<D>,
) -> Tensor<1> {
    elementwise(kind, pred - target).sum()
}

/// The per-element loss of an error `e = pred - target`.
pub(crate) fn elementwise<const D: usize>(kind: LossKind, e: Tensor<D>) -> Tensor<D> {
    match kind {
        LossKind::Mse => e.square(),
        LossKind::Mae => e.abs(),
        LossKind::Huber => {
            // q = min(|e|, 1): q²/2 + (|e| - q) is e²/2 inside, |e| - 1/2 outside,
            // with the right gradient on both sides.
            let a = e.abs();
            let q = a.clone().clamp_max(1.0);
            q.clone().square().mul_scalar(0.5) + (a - q)
        }
        LossKind::LogCosh => {
            // log cosh e = |e| + log(1 + exp(-2|e|)) - ln 2: the exponent is <= 0,
            // so nothing overflows however large the error.
            let a = e.abs();
            a.clone() + a.mul_scalar(-2.0).exp().log1p() - LN_2
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::loss::loss_reference;
    use burn::tensor::{Device, TensorData};

    fn dev() -> Device {
        Device::flex().autodiff()
    }

    fn values(t: Tensor<1>) -> Vec<f64> {
        t.into_data()
            .convert::<f32>()
            .try_into_vec::<f32>()
            .unwrap()
            .into_iter()
            .map(f64::from)
            .collect()
    }

    /// Value and autodiff gradient of `f` summed over `xs` (so the gradient
    /// of element `i` is `f'(x_i)`).
    fn value_and_grad(xs: &[f64], f: impl Fn(Tensor<1>) -> Tensor<1>) -> (Vec<f64>, Vec<f64>) {
        let d = dev();
        let data: Vec<f32> = xs.iter().map(|&v| v as f32).collect();
        let x = Tensor::<1>::from_data(TensorData::new(data, [xs.len()]), &d).require_grad();
        let y = f(x.clone());
        let grads = y.clone().sum().backward();
        let g = x.grad(&grads).expect("gradient of the input");
        (values(y), values(g))
    }

    /// Central finite differences of the burn forward (f32), step `h`.
    fn central_fd(xs: &[f64], h: f64, f: impl Fn(Tensor<1>) -> Tensor<1>) -> Vec<f64> {
        let d = Device::flex();
        let eval = |shift: f64| {
            let data: Vec<f32> = xs.iter().map(|&v| (v + shift) as f32).collect();
            values(f(Tensor::<1>::from_data(
                TensorData::new(data, [xs.len()]),
                &d,
            )))
        };
        let (p, m) = (eval(h), eval(-h));
        p.iter().zip(&m).map(|(a, b)| (a - b) / (2.0 * h)).collect()
    }

    fn close(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() <= tol * (1.0 + b.abs())
    }

    // Points away from the kinks (0 for relu/mae, ±1 for huber) so that the
    // finite differences are meaningful.
    const XS: [f64; 8] = [-3.7, -1.6, -0.8, -0.3, 0.2, 0.7, 1.3, 4.1];

    fn sigmoid(x: f64) -> f64 {
        1.0 / (1.0 + (-x).exp())
    }

    fn activation_derivative(act: Activation, x: f64) -> f64 {
        match act {
            Activation::Relu => {
                if x > 0.0 {
                    1.0
                } else {
                    0.0
                }
            }
            Activation::Tanh => 1.0 - x.tanh().powi(2),
            Activation::Swish => sigmoid(x) * (1.0 + x * (1.0 - sigmoid(x))),
            Activation::Sigmoid => sigmoid(x) * (1.0 - sigmoid(x)),
        }
    }

    #[test]
    fn activations_match_hand_values_derivatives_and_finite_differences() {
        // Spot values by hand: swish(1) = 1/(1+e^-1), sigmoid(0.2), tanh(0.7).
        assert!((Activation::Swish.apply(1.0) - 0.731_058_578_630_004_9).abs() < 1e-12);
        for (act, fused) in Activation::ALL
            .into_iter()
            .flat_map(|a| [(a, false), (a, true)])
        {
            let (v, g) = value_and_grad(&XS, |x| activate(act, x, fused));
            let fd = central_fd(&XS, 1e-2, |x| activate(act, x, fused));
            for (i, &x) in XS.iter().enumerate() {
                assert!(
                    close(v[i], act.apply(x), 1e-6),
                    "{act} value at {x}: {}",
                    v[i]
                );
                let exact = activation_derivative(act, x);
                assert!(
                    close(g[i], exact, 1e-5),
                    "{act}' at {x}: {} vs {exact}",
                    g[i]
                );
                assert!(
                    close(g[i], fd[i], 2e-3),
                    "{act}' at {x}: {} vs fd {}",
                    g[i],
                    fd[i]
                );
            }
        }
    }

    fn loss_derivative(kind: LossKind, e: f64) -> f64 {
        match kind {
            LossKind::Mse => 2.0 * e,
            LossKind::Mae => e.signum(),
            LossKind::Huber => e.clamp(-1.0, 1.0),
            LossKind::LogCosh => e.tanh(),
        }
    }

    #[test]
    fn losses_match_hand_values_derivatives_and_finite_differences() {
        for kind in LossKind::ALL {
            let (v, g) = value_and_grad(&XS, |e| elementwise(kind, e));
            let fd = central_fd(&XS, 1e-2, |e| elementwise(kind, e));
            for (i, &e) in XS.iter().enumerate() {
                let direct = match kind {
                    LossKind::LogCosh => e.cosh().ln(),
                    _ => loss_reference(kind, e),
                };
                assert!(
                    close(v[i], direct, 1e-6),
                    "{kind} value at {e}: {} vs {direct}",
                    v[i]
                );
                let exact = loss_derivative(kind, e);
                assert!(
                    close(g[i], exact, 1e-5),
                    "{kind}' at {e}: {} vs {exact}",
                    g[i]
                );
                assert!(
                    close(g[i], fd[i], 2e-3),
                    "{kind}' at {e}: {} vs fd {}",
                    g[i],
                    fd[i]
                );
            }
        }
    }

    #[test]
    fn log_cosh_is_finite_and_linear_for_huge_errors() {
        // cosh(200) overflows f32 (and cosh(800) f64); the stable form gives |e| - ln 2.
        let xs = [-800.0, -200.0, 200.0, 800.0];
        let (v, g) = value_and_grad(&xs, |e| elementwise(LossKind::LogCosh, e));
        for (i, &e) in xs.iter().enumerate() {
            assert!(
                close(v[i], e.abs() - LN_2, 1e-6),
                "log_cosh({e}) = {}",
                v[i]
            );
            assert_eq!(g[i], e.signum(), "log_cosh'({e})");
        }
    }

    #[test]
    fn batch_loss_is_the_mean_and_its_gradient_is_scaled() {
        // mse of errors [1, -2, 3, 0.5] = (1 + 4 + 9 + 0.25) / 4; d/dpred = 2 e / 4.
        let d = dev();
        let pred =
            Tensor::<2>::from_data(TensorData::new(vec![1.0f32, -1.0, 3.5, 2.0], [2, 2]), &d)
                .require_grad();
        let target =
            Tensor::<2>::from_data(TensorData::new(vec![0.0f32, 1.0, 0.5, 1.5], [2, 2]), &d);
        let l = loss_sum(LossKind::Mse, pred.clone(), target.clone()).div_scalar(4.0);
        let grads = l.clone().backward();
        assert!(close(values(l)[0], 14.25 / 4.0, 1e-7));
        let g: Vec<f32> = pred
            .grad(&grads)
            .unwrap()
            .into_data()
            .try_into_vec()
            .unwrap();
        assert_eq!(g, vec![0.5, -1.0, 1.5, 0.25]);
        let s = loss_sum(LossKind::Mae, pred, target);
        assert!(close(values(s)[0], 6.5, 1e-7));
    }
}
