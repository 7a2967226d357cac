//! [`crate::keras`]'s optimizers as one burn [`Optimizer`] (burn lacks
//! Nadam, and its Adam and RMSprop place epsilon differently from Keras),
//! for the burn engine.

use burn::optim::{ModuleOptimizer, Optimizer, RecordState, StateSink, StateSource};
use burn::tensor::{Device, Tensor};
use burn_pack::Scalar;

use crate::config::OptimizerKind;
use crate::keras::KerasConfig;

impl KerasConfig {
    /// The burn optimizer of these hyper-parameters.
    pub fn build(&self) -> KerasOptimizer {
        KerasOptimizer { cfg: *self }
    }

    /// The optimizer for a whole module.
    pub fn module_optimizer(&self) -> ModuleOptimizer {
        ModuleOptimizer::from(self.build())
    }
}

/// The optimizer ([`crate::keras`] has its formulas).
#[derive(Debug, Clone)]
pub struct KerasOptimizer {
    cfg: KerasConfig,
}

/// Per-parameter state. SGD keeps none; RMSprop only `velocity`.
#[derive(Clone)]
pub struct KerasState<const D: usize> {
    /// Steps taken.
    pub time: usize,
    /// Nadam's `prod_t` (kept in f64: a product of thousands of factors).
    pub u_product: f64,
    pub momentum: Option<Tensor<D>>,
    pub velocity: Option<Tensor<D>>,
}

impl Optimizer for KerasOptimizer {
    type State<const D: usize> = KerasState<D>;

    fn step<const D: usize>(
        &self,
        lr: f64,
        p: Tensor<D>,
        g: Tensor<D>,
        state: Option<Self::State<D>>,
    ) -> (Tensor<D>, Option<Self::State<D>>) {
        let KerasConfig {
            kind,
            beta_1,
            beta_2,
            rho,
            epsilon,
            ..
        } = self.cfg;
        let (time, u_product, m, v) = match state {
            Some(s) => (s.time + 1, s.u_product, s.momentum, s.velocity),
            None => (1, 1.0, None, None),
        };
        let t = time as i32;
        // `x + (y - x) * (1 - beta)`, Keras's own form of the moving average.
        let average = |old: Option<Tensor<D>>, new: Tensor<D>, beta: f64| match old {
            Some(old) => old.clone() + (new - old).mul_scalar(1.0 - beta),
            None => new.mul_scalar(1.0 - beta),
        };
        match kind {
            OptimizerKind::Sgd => (p - g.mul_scalar(lr), None),
            OptimizerKind::Rmsprop => {
                let v = average(v, g.clone().square(), rho);
                let update = g.mul_scalar(lr) / v.clone().add_scalar(epsilon).sqrt();
                let state = KerasState {
                    time,
                    u_product,
                    momentum: None,
                    velocity: Some(v),
                };
                (p - update, Some(state))
            }
            OptimizerKind::Adam => {
                let m = average(m, g.clone(), beta_1);
                let v = average(v, g.square(), beta_2);
                let alpha = lr * (1.0 - beta_2.powi(t)).sqrt() / (1.0 - beta_1.powi(t));
                let update = m.clone().mul_scalar(alpha) / v.clone().sqrt().add_scalar(epsilon);
                let state = KerasState {
                    time,
                    u_product,
                    momentum: Some(m),
                    velocity: Some(v),
                };
                (p - update, Some(state))
            }
            OptimizerKind::Nadam => {
                let u_t = self.cfg.momentum_cache(time);
                let u_next = self.cfg.momentum_cache(time + 1);
                let prod_t = u_product * u_t;
                let prod_next = prod_t * u_next;
                let m = average(m, g.clone(), beta_1);
                let v = average(v, g.clone().square(), beta_2);
                let m_hat = m.clone().mul_scalar(u_next / (1.0 - prod_next))
                    + g.mul_scalar((1.0 - u_t) / (1.0 - prod_t));
                let v_hat = v.clone().div_scalar(1.0 - beta_2.powi(t));
                let update = m_hat.mul_scalar(lr) / v_hat.sqrt().add_scalar(epsilon);
                let state = KerasState {
                    time,
                    u_product: prod_t,
                    momentum: Some(m),
                    velocity: Some(v),
                };
                (p - update, Some(state))
            }
        }
    }

    fn to_device<const D: usize>(mut state: Self::State<D>, device: &Device) -> Self::State<D> {
        state.momentum = state.momentum.map(|t| t.to_device(device));
        state.velocity = state.velocity.map(|t| t.to_device(device));
        state
    }
}

// Written by hand: burn's `#[derive(RecordState)]` only works inside burn-optim.
impl<const D: usize> RecordState for KerasState<D> {
    fn state_flatten(&self, prefix: &str, out: &mut StateSink) {
        out.push_scalar(prefix, "time", Scalar::from(self.time));
        out.push_scalar(prefix, "u_product", Scalar::from(self.u_product));
        if let Some(m) = &self.momentum {
            out.push_tensor(prefix, "momentum", m.clone().into_data());
        }
        if let Some(v) = &self.velocity {
            out.push_tensor(prefix, "velocity", v.clone().into_data());
        }
    }

    fn state_unflatten(prefix: &str, src: &mut StateSource, device: &Device) -> Option<Self> {
        let time = usize::try_from(src.take_scalar(prefix, "time")?).ok()?;
        let u_product = f64::try_from(src.take_scalar(prefix, "u_product")?).ok()?;
        let momentum = src
            .take_tensor(prefix, "momentum")
            .map(|d| Tensor::from_data(d, device));
        let velocity = src
            .take_tensor(prefix, "velocity")
            .map(|d| Tensor::from_data(d, device));
        Some(KerasState {
            time,
            u_product,
            momentum,
            velocity,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use burn::module::{Module, Param};
    use burn::optim::GradientsParams;
    use burn::tensor::TensorData;

    #[derive(Module, Debug)]
    struct One {
        p: Param<Tensor<1>>,
    }

    /// Start at 0 so that the parameter after each step is minus the
    /// summed updates, resolved to f32's relative precision. The small
    /// gradients make epsilon's placement visible (sqrt(v) ~ 1e-6 against
    /// eps 1e-7, or sqrt(1e-7) ~ 3e-4 inside RMSprop's root).
    const G: [[f64; 3]; 2] = [[0.5, 1e-4, -2e-6], [-0.25, 3e-4, 1e-6]];

    fn t1(v: &[f64], dev: &Device) -> Tensor<1> {
        let n = v.len();
        let v: Vec<f32> = v.iter().map(|&x| x as f32).collect();
        Tensor::from_data(TensorData::new(v, [n]), dev)
    }

    /// The parameter after each of two steps with the fixed gradients `G`.
    fn two_steps(cfg: KerasConfig, lr: f64) -> [[f64; 3]; 2] {
        let dev = Device::flex().autodiff();
        let mut optim = cfg.module_optimizer();
        let mut m = One {
            p: Param::from_tensor(t1(&[0.0; 3], &dev)),
        };
        let mut out = [[0.0; 3]; 2];
        for (s, g) in G.iter().enumerate() {
            let mut grads = GradientsParams::new();
            grads.register(m.p.id, t1(g, &Device::flex()));
            m = optim.step(lr, m, grads);
            let v = crate::gpu::net::to_vec(m.p.val().into_data());
            for i in 0..3 {
                out[s][i] = v[i] as f64;
            }
        }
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

    // Expected values: the formulas of [`crate::keras`] evaluated by hand
    // (in f64, digits written out below); p0 = 0.

    #[test]
    fn sgd_two_keras_steps() {
        // p1 = -0.01 g1; p2 = p1 - 0.01 g2.
        // [0]: -0.005, then -0.005 + 0.0025 = -0.0025
        // [1]: -1e-6, then -1e-6 - 3e-6 = -4e-6
        // [2]: 2e-8, then 2e-8 - 1e-8 = 1e-8
        check(
            "sgd",
            two_steps(KerasConfig::new(OptimizerKind::Sgd), 0.01),
            [[-0.005, -1e-6, 2e-8], [-0.0025, -4e-6, 1e-8]],
        );
    }

    #[test]
    fn rmsprop_two_keras_steps() {
        // v1 = 0.1 g1², p1 = -0.001 g1 / sqrt(v1 + 1e-7);
        // v2 = 0.9 v1 + 0.1 g2², p2 = p1 - 0.001 g2 / sqrt(v2 + 1e-7).
        // [0]: v1 = 0.025, p1 = -5e-4 / sqrt(0.0250001) = -3.162271336e-3;
        //      v2 = 0.02875, p2 = p1 + 2.5e-4 / sqrt(0.0287501) = -1.687854338e-3
        // [1]: v1 = 1e-9, p1 = -1e-7 / sqrt(1.01e-7) = -3.146583878e-4;
        //      v2 = 9.9e-9, p2 = p1 - 3e-7 / sqrt(1.099e-7) = -1.219603854e-3
        // [2]: v1 = 4e-13, p1 = 2e-9 / sqrt(1.000004e-7) = 6.324542671e-6;
        //      v2 = 4.6e-13, p2 = p1 - 1e-9 / sqrt(1.0000046e-7) = 3.162272284e-6
        // (burn's `sqrt(v) + eps` gives p1[1] = -3.152e-3, ten times further.)
        check(
            "rmsprop",
            two_steps(KerasConfig::new(OptimizerKind::Rmsprop), 0.001),
            [
                [-3.162_271_336e-3, -3.146_583_878e-4, 6.324_542_671e-6],
                [-1.687_854_338e-3, -1.219_603_854e-3, 3.162_272_284e-6],
            ],
        );
    }

    #[test]
    fn adam_two_keras_steps() {
        // t = 1: m = 0.1 g, v = 0.001 g², alpha1 = 0.001 sqrt(0.001) / 0.1 = 3.16227766e-4,
        //   p1 = -alpha1 m / (sqrt(v) + 1e-7) = -3.16227766e-5 g / (0.0316227766 |g| + 1e-7):
        // [0]: -9.999936755e-4   [1]: -9.693465700e-4   [2]: 3.874258867e-4
        // t = 2: m = m + (g2 - m) 0.1, v = v + (g2² - v) 0.001,
        //   alpha2 = 0.001 sqrt(1 - 0.999²) / (1 - 0.9²) = 2.353444971e-4,
        //   p2 = p1 - alpha2 m / (sqrt(v) + 1e-7):
        // [0]: m = 0.02, v = 3.1225e-4, p2 = -1.266329208e-3
        // [1]: m = 3.9e-5, v = 9.99e-11, p2 = -1.878040297e-3
        // [2]: m = -8e-8, v = 4.996e-15, p2 = 4.977204416e-4
        // (burn's epsilon on the bias-corrected root gives p1[1] = -9.990e-4
        // and p1[2] = 9.524e-4.)
        check(
            "adam",
            two_steps(KerasConfig::new(OptimizerKind::Adam), 0.001),
            [
                [-9.999_936_755e-4, -9.693_465_700e-4, 3.874_258_867e-4],
                [-1.266_329_208e-3, -1.878_040_297e-3, 4.977_204_416e-4],
            ],
        );
    }

    #[test]
    fn nadam_two_keras_steps() {
        // u1 = 0.9 (1 - 0.5 * 0.96) = 0.468, u2 = 0.9 (1 - 0.5 * 0.9216) = 0.48528,
        // u3 = 0.9 (1 - 0.5 * 0.884736) = 0.5018688.
        // t = 1: prod1 = u1 = 0.468, m = 0.1 g, v = 0.001 g², v_hat = g²,
        //   m_hat = u2 m / (1 - prod1 u2) + (1 - u1) g / (1 - prod1)
        //         = g (0.048528 / 0.77288896 + 1) = 1.0627876 g,
        //   p1 = -0.001 m_hat / (|g| + 1e-7):
        // [0]: -1.062787591e-3   [1]: -1.061726077e-3   [2]: 1.012178860e-3
        // t = 2: prod2 = u1 u2 = 0.22711104, m = m + (g2 - m) 0.1, v = v + (g2² - v) 0.001,
        //   m_hat = u3 m / (1 - prod2 u3) + (1 - u2) g2 / (1 - prod2),
        //   v_hat = v / (1 - 0.999²), p2 = p1 - 0.001 m_hat / (sqrt(v_hat) + 1e-7):
        // [0]: -6.701924298e-4   [1]: -2.053368232e-3   [2]: 6.429398321e-4
        check(
            "nadam",
            two_steps(KerasConfig::new(OptimizerKind::Nadam), 0.001),
            [
                [-1.062_787_591e-3, -1.061_726_077e-3, 1.012_178_860e-3],
                [-6.701_924_298e-4, -2.053_368_232e-3, 6.429_398_321e-4],
            ],
        );
    }

    #[test]
    fn state_records_round_trip() {
        let dev = Device::flex();
        for kind in [OptimizerKind::Rmsprop, OptimizerKind::Nadam] {
            let o = KerasConfig::new(kind).build();
            let (_, state) = o.step(0.001, t1(&[0.0; 3], &dev), t1(&G[0], &dev), None);
            let state: KerasState<1> = state.unwrap();
            let mut sink = StateSink::default();
            state.state_flatten("p", &mut sink);
            let mut src = StateSource::new(sink.scalars.into_iter().collect());
            for (name, data) in sink.tensors {
                src.insert_tensor(name, data);
            }
            let back = KerasState::<1>::state_unflatten("p", &mut src, &dev).unwrap();
            assert_eq!((back.time, back.u_product), (state.time, state.u_product));
            assert_eq!(back.momentum.is_some(), state.momentum.is_some());
            let vals = |t: Tensor<1>| crate::gpu::net::to_vec(t.into_data());
            let a = o.step(0.001, t1(&[0.0; 3], &dev), t1(&G[1], &dev), Some(state));
            let b = o.step(0.001, t1(&[0.0; 3], &dev), t1(&G[1], &dev), Some(back));
            assert_eq!(vals(a.0), vals(b.0), "{kind}");
        }
    }
}
