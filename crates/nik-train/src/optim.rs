//! The four optimizers of SPEC 3 with Keras's defaults, as burn
//! `ModuleOptimizer`s.

use burn::optim::{AdamConfig, ModuleOptimizer, RmsPropConfig, SgdConfig};

use crate::config::OptimizerKind;
use crate::nadam::NadamConfig;

/// The optimizer for `kind`. Keras defaults throughout; burn's own
/// defaults differ (epsilon 1e-5; RMSprop alpha 0.99 with momentum 0.9).
///
/// Adam is burn's: `p -= lr * m_hat / (sqrt(v_hat) + eps)` with the
/// bias-corrected moments, as in Kingma & Ba; Keras adds epsilon to the
/// uncorrected `sqrt(v)` instead, which differs by `eps * sqrt(1 - beta2^t)`
/// in the denominator (< 1e-7, negligible).
pub(crate) fn optimizer(kind: OptimizerKind) -> ModuleOptimizer {
    match kind {
        OptimizerKind::Sgd => SgdConfig::new().init(),
        OptimizerKind::Rmsprop => RmsPropConfig::new()
            .with_alpha(0.9)
            .with_momentum(0.0)
            .with_epsilon(1e-7)
            .init(),
        OptimizerKind::Adam => AdamConfig::new()
            .with_beta_1(0.9)
            .with_beta_2(0.999)
            .with_epsilon(1e-7)
            .init(),
        OptimizerKind::Nadam => ModuleOptimizer::from(NadamConfig::default().build()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::nadam::{LEGACY_MOMENTUM_DECAY, NadamState};
    use burn::module::{Module, Param};
    use burn::optim::{GradientsParams, Optimizer, RecordState, StateSink, StateSource};
    use burn::tensor::{Device, Tensor, TensorData};

    #[derive(Module, Debug)]
    struct One {
        p: Param<Tensor<1>>,
    }

    const P0: [f64; 3] = [1.0, -2.0, 0.5];
    const G: [[f64; 3]; 2] = [[0.1, -0.3, 2.0], [-0.2, 0.4, 1.0]];

    fn t1(v: &[f64], dev: &Device) -> Tensor<1> {
        let v: Vec<f32> = v.iter().map(|&x| x as f32).collect();
        Tensor::from_data(TensorData::new(v, [3]), dev)
    }

    fn vals(t: Tensor<1>) -> Vec<f64> {
        crate::net::to_vec(t.into_data())
            .into_iter()
            .map(f64::from)
            .collect()
    }

    /// The parameter after each of two steps with the fixed gradients `G`.
    fn run(mut optim: ModuleOptimizer, lr: f64) -> Vec<Vec<f64>> {
        let dev = Device::flex().autodiff();
        let mut m = One {
            p: Param::from_tensor(t1(&P0, &dev)),
        };
        let mut out = Vec::new();
        for g in G {
            let mut grads = GradientsParams::new();
            grads.register(m.p.id, t1(&g, &Device::flex()));
            m = optim.step(lr, m, grads);
            out.push(vals(m.p.val()));
        }
        out
    }

    /// Independent f64 references of the update rules (Keras's formulas,
    /// burn's epsilon placement for Adam as documented on [`optimizer`]).
    fn reference(kind: OptimizerKind, lr: f64, decay: f64) -> Vec<Vec<f64>> {
        let (b1, b2, eps, rho) = (0.9f64, 0.999f64, 1e-7f64, 0.9f64);
        let mut p = P0.to_vec();
        let (mut m, mut v) = (vec![0.0; 3], vec![0.0; 3]);
        let mut prod = 1.0;
        let mut out = Vec::new();
        for (step, g) in G.iter().enumerate() {
            let t = (step + 1) as f64;
            let u = |t: f64| b1 * (1.0 - 0.5 * 0.96f64.powf(decay * t));
            prod *= u(t);
            for i in 0..3 {
                let gi = g[i];
                p[i] -= match kind {
                    OptimizerKind::Sgd => lr * gi,
                    OptimizerKind::Rmsprop => {
                        v[i] = rho * v[i] + (1.0 - rho) * gi * gi;
                        lr * gi / (v[i].sqrt() + eps)
                    }
                    OptimizerKind::Adam => {
                        m[i] = b1 * m[i] + (1.0 - b1) * gi;
                        v[i] = b2 * v[i] + (1.0 - b2) * gi * gi;
                        let mh = m[i] / (1.0 - b1.powf(t));
                        let vh = v[i] / (1.0 - b2.powf(t));
                        lr * mh / (vh.sqrt() + eps)
                    }
                    OptimizerKind::Nadam => {
                        m[i] = b1 * m[i] + (1.0 - b1) * gi;
                        v[i] = b2 * v[i] + (1.0 - b2) * gi * gi;
                        let mh = u(t + 1.0) * m[i] / (1.0 - prod * u(t + 1.0))
                            + (1.0 - u(t)) * gi / (1.0 - prod);
                        let vh = v[i] / (1.0 - b2.powf(t));
                        lr * mh / (vh.sqrt() + eps)
                    }
                };
            }
            out.push(p.clone());
        }
        out
    }

    fn assert_close(got: &[Vec<f64>], want: &[Vec<f64>], what: &str) {
        for (s, (g, w)) in got.iter().zip(want).enumerate() {
            for (a, b) in g.iter().zip(w) {
                assert!(
                    (a - b).abs() <= 2e-7 * (1.0 + b.abs()),
                    "{what} step {}: {g:?} vs {w:?}",
                    s + 1
                );
            }
        }
    }

    #[test]
    fn first_steps_match_hand_computed_values() {
        // Step 1 by hand. SGD: p - 0.01 g. RMSprop: v = 0.1 g², so
        // p - lr g / (0.3162 |g|) = p - 0.0031623 sign(g). Adam: m_hat = g,
        // v_hat = g², so p - 0.001 sign(g). Nadam (Keras 3): u1 = 0.468,
        // u2 = 0.48528, m_hat = g (0.048528 / (1 - 0.468 * 0.48528) + 1), so
        // p - 0.001 * 1.0627876 sign(g).
        let hand = |kind: OptimizerKind, p: f64, g: f64| match kind {
            OptimizerKind::Sgd => p - 0.01 * g,
            OptimizerKind::Rmsprop => p - 0.001 / 0.1f64.sqrt() * g.signum(),
            OptimizerKind::Adam => p - 0.001 * g.signum(),
            OptimizerKind::Nadam => {
                p - 0.001 * (0.048528 / (1.0 - 0.468 * 0.48528) + 1.0) * g.signum()
            }
        };
        for kind in OptimizerKind::ALL {
            let lr = kind.default_lr();
            let got = run(optimizer(kind), lr);
            for i in 0..3 {
                let want = hand(kind, P0[i], G[0][i]);
                // Epsilon (1e-7 against |g| >= 0.1) moves these by < 1e-6 relative.
                assert!(
                    (got[0][i] - want).abs() < 1e-6,
                    "{kind} step 1 [{i}]: {} vs {want}",
                    got[0][i]
                );
            }
        }
    }

    #[test]
    fn two_steps_match_the_reference_formulas() {
        for kind in OptimizerKind::ALL {
            let lr = kind.default_lr();
            assert_close(
                &run(optimizer(kind), lr),
                &reference(kind, lr, 1.0),
                kind.name(),
            );
        }
        // The legacy (Dozat / Keras 2) momentum schedule, 0.96^(0.004 t).
        let legacy = NadamConfig {
            momentum_decay: LEGACY_MOMENTUM_DECAY,
            ..NadamConfig::default()
        };
        assert_close(
            &run(ModuleOptimizer::from(legacy.build()), 0.002),
            &reference(OptimizerKind::Nadam, 0.002, LEGACY_MOMENTUM_DECAY),
            "nadam legacy",
        );
    }

    #[test]
    fn nadam_state_records_round_trip() {
        let dev = Device::flex();
        let nadam = NadamConfig::default().build();
        let (_, state) = nadam.step(0.001, t1(&P0, &dev), t1(&G[0], &dev), None);
        let state: NadamState<1> = state.unwrap();
        let mut sink = StateSink::default();
        state.state_flatten("p", &mut sink);
        let mut src = StateSource::new(sink.scalars.into_iter().collect());
        for (name, data) in sink.tensors {
            src.insert_tensor(name, data);
        }
        let back = NadamState::<1>::state_unflatten("p", &mut src, &dev).unwrap();
        assert_eq!((back.time, back.u_product), (state.time, state.u_product));
        assert_eq!(vals(back.moment_1.clone()), vals(state.moment_1.clone()));
        assert_eq!(vals(back.moment_2.clone()), vals(state.moment_2.clone()));
        // The next step from the restored state equals the next step from the original.
        let a = nadam
            .step(0.001, t1(&P0, &dev), t1(&G[1], &dev), Some(state))
            .0;
        let b = nadam
            .step(0.001, t1(&P0, &dev), t1(&G[1], &dev), Some(back))
            .0;
        assert_eq!(vals(a), vals(b));
    }
}
