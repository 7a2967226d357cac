//! The network's own vocabulary: hidden activation and output mode.

use nik_kinematics::Pose;
use nik_kinematics::transform::orientation_error;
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

/// What the network is asked to reach, which decides its inputs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Target {
    /// A tool position: inputs `x, y, z, q_in…` (SPEC 2).
    #[default]
    Position,
    /// A full tool pose: the [`POSE_FEATURES`] values of [`pose_features`]
    /// (the target, and how far the current joints' tool is from it), then
    /// `q_in…`.
    Pose,
}

nik_names::named!(Target, "target" {
    Position => "position",
    Pose => "pose",
});

impl Target {
    pub fn is_position(&self) -> bool {
        *self == Target::Position
    }

    /// Network inputs that describe the target (before the joints).
    pub const fn width(self) -> usize {
        match self {
            Target::Position => 3,
            Target::Pose => POSE_FEATURES,
        }
    }
}

/// Values of a pose target's network encoding.
pub const POSE_FEATURES: usize = 15;

/// A pose network's inputs before the joints: the target position `x, y,
/// z`; the first two columns of its rotation (`r00, r10, r20, r01, r11,
/// r21`: continuous, unlike a quaternion's sign or Euler angles); then the
/// error of the tool at the current joints, `reached`: position (target
/// minus reached, 3) and orientation (`log(R_target R_reached^T)`, a
/// world-frame rotation vector, 3). The error makes the network's step a
/// learned Gauss–Newton step, nearly linear in it, instead of asking it to
/// learn the forward kinematics to millimetres first.
pub fn pose_features(target: &Pose, reached: &Pose) -> [f64; POSE_FEATURES] {
    let (p, r) = (target.translation, &target.rotation);
    let e = orientation_error(r, &reached.rotation);
    let d = reached.translation;
    [
        p[0],
        p[1],
        p[2],
        r[0][0],
        r[1][0],
        r[2][0],
        r[0][1],
        r[1][1],
        r[2][1],
        p[0] - d[0],
        p[1] - d[1],
        p[2] - d[2],
        e[0],
        e[1],
        e[2],
    ]
}
