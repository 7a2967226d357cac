//! Nadam (Adam with Nesterov momentum) as a burn [`Optimizer`], following
//! Keras 3 (`keras.optimizers.Nadam`), which burn lacks.
//!
//! Step `t = 1, 2, ...` for a parameter `p` with gradient `g`:
//!
//! ```text
//! u_t       = beta1 * (1 - 0.5 * 0.96^(decay * t))
//! prod_t    = u_1 * ... * u_t
//! m         = beta1 * m + (1 - beta1) * g
//! v         = beta2 * v + (1 - beta2) * g²
//! m_hat     = u_{t+1} * m / (1 - prod_t * u_{t+1}) + (1 - u_t) * g / (1 - prod_t)
//! v_hat     = v / (1 - beta2^t)
//! p        -= lr * m_hat / (sqrt(v_hat) + epsilon)
//! ```
//!
//! Keras 3 (and the TF ≥ 2.11 optimizer) uses `decay = 1`, i.e.
//! `0.96^t`; the older `tf.keras.optimizers.legacy.Nadam` and Dozat's paper
//! use `decay = 0.004` (`0.96^(0.004 t)`). [`NadamConfig::momentum_decay`]
//! selects either; the default is Keras 3's.

use burn::optim::{Optimizer, RecordState, StateSink, StateSource};
use burn::tensor::{Device, Tensor};
use burn_pack::Scalar;

/// Keras 3's `0.96^t` momentum schedule.
pub const KERAS3_MOMENTUM_DECAY: f64 = 1.0;
/// The legacy Keras / Dozat `0.96^(0.004 t)` momentum schedule.
pub const LEGACY_MOMENTUM_DECAY: f64 = 0.004;

/// Nadam hyper-parameters; `Default` is Keras's (beta1 0.9, beta2 0.999,
/// epsilon 1e-7, Keras 3 momentum schedule).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NadamConfig {
    pub beta_1: f64,
    pub beta_2: f64,
    pub epsilon: f64,
    /// Exponent factor of the momentum schedule `0.96^(momentum_decay * t)`.
    pub momentum_decay: f64,
}

impl Default for NadamConfig {
    fn default() -> Self {
        NadamConfig {
            beta_1: 0.9,
            beta_2: 0.999,
            epsilon: 1e-7,
            momentum_decay: KERAS3_MOMENTUM_DECAY,
        }
    }
}

impl NadamConfig {
    /// The optimizer; wrap it in `burn::optim::ModuleOptimizer::from` to
    /// train a whole module.
    pub fn build(&self) -> Nadam {
        Nadam { cfg: *self }
    }
}

/// The Nadam optimizer (see the module docs).
#[derive(Debug, Clone)]
pub struct Nadam {
    cfg: NadamConfig,
}

/// Per-parameter Nadam state.
#[derive(Clone)]
pub struct NadamState<const D: usize> {
    /// Steps taken.
    pub time: usize,
    /// `prod_t = u_1 * ... * u_t` (kept in f64: it is a product of thousands of factors).
    pub u_product: f64,
    pub moment_1: Tensor<D>,
    pub moment_2: Tensor<D>,
}

impl Nadam {
    /// `u_t = beta1 * (1 - 0.5 * 0.96^(decay * t))`.
    pub fn momentum_cache(&self, t: usize) -> f64 {
        self.cfg.beta_1 * (1.0 - 0.5 * 0.96f64.powf(self.cfg.momentum_decay * t as f64))
    }
}

impl Optimizer for Nadam {
    type State<const D: usize> = NadamState<D>;

    fn step<const D: usize>(
        &self,
        lr: f64,
        tensor: Tensor<D>,
        grad: Tensor<D>,
        state: Option<Self::State<D>>,
    ) -> (Tensor<D>, Option<Self::State<D>>) {
        let NadamConfig {
            beta_1,
            beta_2,
            epsilon,
            ..
        } = self.cfg;
        let (time, u_product, m, v) = match state {
            Some(s) => (
                s.time + 1,
                s.u_product,
                s.moment_1.mul_scalar(beta_1) + grad.clone().mul_scalar(1.0 - beta_1),
                s.moment_2.mul_scalar(beta_2) + grad.clone().square().mul_scalar(1.0 - beta_2),
            ),
            None => (
                1,
                1.0,
                grad.clone().mul_scalar(1.0 - beta_1),
                grad.clone().square().mul_scalar(1.0 - beta_2),
            ),
        };
        let u_t = self.momentum_cache(time);
        let u_next = self.momentum_cache(time + 1);
        let prod_t = u_product * u_t;
        let prod_next = prod_t * u_next;
        let m_hat = m.clone().mul_scalar(u_next / (1.0 - prod_next))
            + grad.mul_scalar((1.0 - u_t) / (1.0 - prod_t));
        let v_hat = v.clone().div_scalar(1.0 - beta_2.powi(time as i32));
        let update = m_hat.mul_scalar(lr).div(v_hat.sqrt().add_scalar(epsilon));
        let state = NadamState {
            time,
            u_product: prod_t,
            moment_1: m,
            moment_2: v,
        };
        (tensor - update, Some(state))
    }

    fn to_device<const D: usize>(mut state: Self::State<D>, device: &Device) -> Self::State<D> {
        state.moment_1 = state.moment_1.to_device(device);
        state.moment_2 = state.moment_2.to_device(device);
        state
    }
}

// Written by hand: burn's `#[derive(RecordState)]` only works inside burn-optim.
impl<const D: usize> RecordState for NadamState<D> {
    fn state_flatten(&self, prefix: &str, out: &mut StateSink) {
        out.push_scalar(prefix, "time", Scalar::from(self.time));
        out.push_scalar(prefix, "u_product", Scalar::from(self.u_product));
        out.push_tensor(prefix, "moment_1", self.moment_1.clone().into_data());
        out.push_tensor(prefix, "moment_2", self.moment_2.clone().into_data());
    }

    fn state_unflatten(prefix: &str, src: &mut StateSource, device: &Device) -> Option<Self> {
        let time = usize::try_from(src.take_scalar(prefix, "time")?).ok()?;
        let u_product = f64::try_from(src.take_scalar(prefix, "u_product")?).ok()?;
        let moment_1 = Tensor::from_data(src.take_tensor(prefix, "moment_1")?, device);
        let moment_2 = Tensor::from_data(src.take_tensor(prefix, "moment_2")?, device);
        Some(NadamState {
            time,
            u_product,
            moment_1,
            moment_2,
        })
    }
}
