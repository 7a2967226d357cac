//! The network's own vocabulary: hidden activation and output mode.

use serde::{Deserialize, Serialize};

/// Hidden-layer activation; the last layer is always linear.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Activation {
    Relu,
    Tanh,
    /// `swish(x) = x * sigmoid(x)`.
    Swish,
    Sigmoid,
}

nik_names::named!(Activation, "activation" {
    Relu => "relu",
    Tanh => "tanh",
    Swish => "swish",
    Sigmoid => "sigmoid",
});

impl Activation {
    /// The activation in f64 (the reference for the SIMD versions).
    pub fn apply(self, x: f64) -> f64 {
        match self {
            Activation::Relu => x.max(0.0),
            Activation::Tanh => x.tanh(),
            Activation::Swish => x / (1.0 + (-x).exp()),
            Activation::Sigmoid => 1.0 / (1.0 + (-x).exp()),
        }
    }
}

/// How the network output becomes joints.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum OutputMode {
    /// `joints = de-normalised network output`.
    Absolute,
    /// `joints = q_in + de-normalised network output`.
    Residual,
}

nik_names::named!(OutputMode, "output mode" {
    Absolute => "absolute",
    Residual => "residual",
});
