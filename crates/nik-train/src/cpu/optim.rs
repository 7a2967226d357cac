//! The Keras 3 optimizers of [`crate::keras`] on a flat parameter vector.

use super::kernels::multiversion;
use crate::config::OptimizerKind;
use crate::keras::KerasConfig;

/// SGD, RMSprop, Adam or Nadam with Keras 3's formulas (see
/// [`crate::keras`]), step for step the same f32 operations as the burn
/// optimizer `KerasOptimizer` of the `gpu` feature (scalars computed in f64
/// and rounded to f32 as burn's `mul_scalar` does), so both give the same
/// bits.
#[derive(Debug, Clone)]
pub struct CpuOptimizer {
    cfg: KerasConfig,
    /// Steps taken.
    time: usize,
    /// Nadam's `prod_t`.
    u_product: f64,
    /// First moments (Adam, Nadam; empty otherwise).
    momentum: Vec<f32>,
    /// Second moments (RMSprop, Adam, Nadam; empty for SGD).
    velocity: Vec<f32>,
}

impl CpuOptimizer {
    /// A fresh optimizer for `params` parameters.
    pub fn new(cfg: KerasConfig, params: usize) -> CpuOptimizer {
        let (m, v) = match cfg.kind {
            OptimizerKind::Sgd => (0, 0),
            OptimizerKind::Rmsprop => (0, params),
            OptimizerKind::Adam | OptimizerKind::Nadam => (params, params),
        };
        CpuOptimizer {
            cfg,
            time: 0,
            u_product: 1.0,
            momentum: vec![0.0; m],
            velocity: vec![0.0; v],
        }
    }

    pub fn config(&self) -> &KerasConfig {
        &self.cfg
    }

    /// Steps taken so far.
    pub fn time(&self) -> usize {
        self.time
    }

    /// Nadam's product of the momentum schedule so far (1 before any step).
    pub fn u_product(&self) -> f64 {
        self.u_product
    }

    /// The first and second moment vectors (empty where the optimizer keeps none).
    pub fn moments(&self) -> (&[f32], &[f32]) {
        (&self.momentum, &self.velocity)
    }

    /// One step with learning rate `lr`: `params -= update(grads)`.
    ///
    /// # Panics
    ///
    /// When `params` or `grads` do not have the optimizer's length.
    pub fn step(&mut self, lr: f64, params: &mut [f32], grads: &[f32]) {
        assert_eq!(
            params.len(),
            grads.len(),
            "params and grads differ in length"
        );
        let KerasConfig {
            kind,
            beta_1,
            beta_2,
            rho,
            epsilon,
            ..
        } = self.cfg;
        if kind != OptimizerKind::Sgd {
            assert_eq!(
                self.velocity.len(),
                params.len(),
                "optimizer built for another size"
            );
        }
        self.time += 1;
        let t = self.time as i32;
        let eps = epsilon as f32;
        match kind {
            OptimizerKind::Sgd => sgd(params, grads, lr as f32),
            OptimizerKind::Rmsprop => rmsprop(
                params,
                grads,
                &mut self.velocity,
                lr as f32,
                (1.0 - rho) as f32,
                eps,
            ),
            OptimizerKind::Adam => {
                let alpha = lr * (1.0 - beta_2.powi(t)).sqrt() / (1.0 - beta_1.powi(t));
                adam(
                    params,
                    grads,
                    &mut self.momentum,
                    &mut self.velocity,
                    [
                        (1.0 - beta_1) as f32,
                        (1.0 - beta_2) as f32,
                        alpha as f32,
                        eps,
                    ],
                );
            }
            OptimizerKind::Nadam => {
                let u_t = self.cfg.momentum_cache(self.time);
                let u_next = self.cfg.momentum_cache(self.time + 1);
                let prod_t = self.u_product * u_t;
                let prod_next = prod_t * u_next;
                self.u_product = prod_t;
                nadam(
                    params,
                    grads,
                    &mut self.momentum,
                    &mut self.velocity,
                    [
                        (1.0 - beta_1) as f32,
                        (1.0 - beta_2) as f32,
                        (u_next / (1.0 - prod_next)) as f32,
                        ((1.0 - u_t) / (1.0 - prod_t)) as f32,
                        (1.0 - beta_2.powi(t)) as f32,
                        lr as f32,
                        eps,
                    ],
                );
            }
        }
    }
}

#[inline(always)]
fn sgd_impl(p: &mut [f32], g: &[f32], lr: f32) {
    for (p, &g) in p.iter_mut().zip(g) {
        *p -= g * lr;
    }
}

multiversion!(fn sgd(p: &mut [f32], g: &[f32], lr: f32) => sgd_impl);

#[inline(always)]
fn rmsprop_impl(p: &mut [f32], g: &[f32], v: &mut [f32], lr: f32, c: f32, eps: f32) {
    for ((p, &g), v) in p.iter_mut().zip(g).zip(v.iter_mut()) {
        *v += (g * g - *v) * c;
        *p -= (g * lr) / (*v + eps).sqrt();
    }
}

multiversion!(
    fn rmsprop(p: &mut [f32], g: &[f32], v: &mut [f32], lr: f32, c: f32, eps: f32) => rmsprop_impl
);

/// `s = [1 - beta1, 1 - beta2, alpha, eps]`.
#[inline(always)]
fn adam_impl(p: &mut [f32], g: &[f32], m: &mut [f32], v: &mut [f32], s: [f32; 4]) {
    let [c1, c2, alpha, eps] = s;
    for (((p, &g), m), v) in p.iter_mut().zip(g).zip(m.iter_mut()).zip(v.iter_mut()) {
        *m += (g - *m) * c1;
        *v += (g * g - *v) * c2;
        *p -= (*m * alpha) / (v.sqrt() + eps);
    }
}

multiversion!(
    fn adam(p: &mut [f32], g: &[f32], m: &mut [f32], v: &mut [f32], s: [f32; 4]) => adam_impl
);

/// `s = [1 - beta1, 1 - beta2, u_{t+1} / (1 - prod_{t+1}), (1 - u_t) / (1 - prod_t),
/// 1 - beta2^t, lr, eps]`.
#[inline(always)]
fn nadam_impl(p: &mut [f32], g: &[f32], m: &mut [f32], v: &mut [f32], s: [f32; 7]) {
    let [c1, c2, cm, cg, bias2, lr, eps] = s;
    for (((p, &g), m), v) in p.iter_mut().zip(g).zip(m.iter_mut()).zip(v.iter_mut()) {
        *m += (g - *m) * c1;
        *v += (g * g - *v) * c2;
        let m_hat = *m * cm + g * cg;
        let v_hat = *v / bias2;
        *p -= (m_hat * lr) / (v_hat.sqrt() + eps);
    }
}

multiversion!(
    fn nadam(p: &mut [f32], g: &[f32], m: &mut [f32], v: &mut [f32], s: [f32; 7]) => nadam_impl
);
