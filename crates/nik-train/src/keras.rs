//! The four optimizers of SPEC 3 in Keras 3's own formulation: their
//! hyper-parameters ([`KerasConfig`]), which the CPU engine's
//! [`crate::cpu::CpuOptimizer`] and, with the `gpu` feature, the burn
//! optimizer `KerasOptimizer` step by.
//!
//! Step `t = 1, 2, ...` for a parameter `p` with gradient `g`, learning
//! rate `lr`, `beta1 = 0.9`, `beta2 = 0.999`, `rho = 0.9`, `eps = 1e-7`
//! (read from `keras/src/optimizers/{sgd,rmsprop,adam,nadam}.py`):
//!
//! ```text
//! SGD      p -= lr * g                                    (momentum 0)
//! RMSprop  v  = rho * v + (1 - rho) * g²
//!          p -= lr * g / sqrt(v + eps)                    (eps inside the root)
//! Adam     m  = m + (g - m) * (1 - beta1);  v = v + (g² - v) * (1 - beta2)
//!          alpha = lr * sqrt(1 - beta2^t) / (1 - beta1^t)
//!          p -= alpha * m / (sqrt(v) + eps)               (eps on the raw sqrt(v))
//! Nadam    u_t    = beta1 * (1 - 0.5 * 0.96^(decay * t)),  prod_t = u_1 * ... * u_t
//!          m, v as Adam
//!          m_hat  = u_{t+1} * m / (1 - prod_t * u_{t+1}) + (1 - u_t) * g / (1 - prod_t)
//!          v_hat  = v / (1 - beta2^t)
//!          p -= lr * m_hat / (sqrt(v_hat) + eps)
//! ```
//!
//! Keras 3 (and the TF ≥ 2.11 optimizer) uses `decay = 1`, i.e. `0.96^t`;
//! the older `tf.keras.optimizers.legacy.Nadam` and Dozat's paper use
//! `decay = 0.004`. [`KerasConfig::momentum_decay`] selects either.

use crate::config::OptimizerKind;

/// Keras 3's `0.96^t` momentum schedule.
pub const KERAS3_MOMENTUM_DECAY: f64 = 1.0;
/// The legacy Keras / Dozat `0.96^(0.004 t)` momentum schedule.
pub const LEGACY_MOMENTUM_DECAY: f64 = 0.004;

/// Hyper-parameters; `Default` is Keras's.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KerasConfig {
    pub kind: OptimizerKind,
    pub beta_1: f64,
    pub beta_2: f64,
    /// RMSprop's decay of the squared-gradient average.
    pub rho: f64,
    pub epsilon: f64,
    /// Nadam: exponent factor of the momentum schedule `0.96^(momentum_decay * t)`.
    pub momentum_decay: f64,
}

impl KerasConfig {
    /// Keras's defaults for `kind`.
    pub fn new(kind: OptimizerKind) -> KerasConfig {
        KerasConfig {
            kind,
            beta_1: 0.9,
            beta_2: 0.999,
            rho: 0.9,
            epsilon: 1e-7,
            momentum_decay: KERAS3_MOMENTUM_DECAY,
        }
    }

    /// Nadam's `u_t = beta1 * (1 - 0.5 * 0.96^(decay * t))`.
    pub fn momentum_cache(&self, t: usize) -> f64 {
        self.beta_1 * (1.0 - 0.5 * 0.96f64.powf(self.momentum_decay * t as f64))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nadam_legacy_schedule_differs() {
        let legacy = KerasConfig {
            momentum_decay: LEGACY_MOMENTUM_DECAY,
            ..KerasConfig::new(OptimizerKind::Nadam)
        };
        // 0.96^0.004 = 0.99983672: u1 = 0.9 (1 - 0.49991836) = 0.450073474.
        assert!((legacy.momentum_cache(1) - 0.450_073_474).abs() < 1e-9);
        let keras3 = KerasConfig::new(OptimizerKind::Nadam);
        assert!((keras3.momentum_cache(1) - 0.468).abs() < 1e-15);
    }
}
