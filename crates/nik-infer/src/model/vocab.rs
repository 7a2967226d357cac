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
    /// `joints = q_in + s * de-normalised network output`, `s` the size of
    /// the tool's error at `q_in` (the last value of
    /// [`scaled_pose_features`]); pose networks only. The step is then zero
    /// exactly where the error is, and as precise relative to a 10 µm error
    /// as to a 10 mm one, so passes of the network from its own answer
    /// converge instead of stalling at the network's absolute precision.
    Scaled,
}

nik_names::named!(OutputMode, "output mode" {
    Absolute => "absolute",
    Residual => "residual",
    Scaled => "scaled",
});

impl OutputMode {
    /// Whether the output is a step from `q_in` (residual or scaled).
    pub fn is_step(self) -> bool {
        self != OutputMode::Absolute
    }
}

/// What the network is asked to reach, which decides its inputs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Target {
    /// A tool position: inputs `x, y, z, q_in…` (SPEC 2).
    #[default]
    Position,
    /// A full tool pose: the [`POSE_FEATURES`] values of [`pose_features`]
    /// (the target, and how far the current joints' tool is from it; a
    /// scaled network's [`SCALED_POSE_FEATURES`] of
    /// [`scaled_pose_features`]), then `q_in…`.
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

    /// Network inputs that describe the target (before the joints) for a
    /// network whose outputs are `mode`'s.
    pub const fn width(self, mode: OutputMode) -> usize {
        match (self, mode) {
            (Target::Position, _) => 3,
            (Target::Pose, OutputMode::Scaled) => SCALED_POSE_FEATURES,
            (Target::Pose, _) => POSE_FEATURES,
        }
    }

    /// The output modes a network of this target can have (scaled needs
    /// the error size only a pose network's inputs carry).
    pub fn output_modes(self) -> &'static [OutputMode] {
        match self {
            Target::Position => &[OutputMode::Absolute, OutputMode::Residual],
            Target::Pose => &OutputMode::ALL,
        }
    }

    /// The encoding's inputs, in words (for messages).
    pub fn encoding(self, mode: OutputMode) -> &'static str {
        match (self, mode) {
            (Target::Position, _) => "x, y, z, q_in...",
            (Target::Pose, OutputMode::Scaled) => {
                "x, y, z, two rotation columns, the direction and size of the tool's error at q_in, q_in..."
            }
            (Target::Pose, _) => "x, y, z, two rotation columns, the tool's error at q_in, q_in...",
        }
    }
}

/// Values of a pose target's network encoding.
pub const POSE_FEATURES: usize = 15;
/// Values of a pose target's encoding for [`OutputMode::Scaled`].
pub const SCALED_POSE_FEATURES: usize = 16;
/// Lever that makes the tool's orientation error a length in the size of
/// the error, m per rad (0.1 m: 0.5° weighs like 0.9 mm). Training's
/// orientation loss weighs the two errors the same way.
pub const ERROR_LEVER_M: f64 = 0.1;
/// Errors smaller than this, m, are no error: the step is zero.
const SMALLEST_ERROR_M: f64 = 1e-15;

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

/// The encoding of a pose target for an [`OutputMode::Scaled`] network:
/// the target position and two rotation columns (as [`pose_features`]),
/// then the tool's error at the current joints as a unit direction
/// (`(e_p, lever e_R) / s`, 6 values) and its size `s = |(e_p, lever
/// e_R)|` in metres ([`ERROR_LEVER_M`]). Zero error gives a zero direction.
pub fn scaled_pose_features(target: &Pose, reached: &Pose) -> [f64; SCALED_POSE_FEATURES] {
    let f = pose_features(target, reached);
    let mut e = [0.0; 6];
    e[..3].copy_from_slice(&f[9..12]);
    for (dst, &v) in e[3..].iter_mut().zip(&f[12..15]) {
        *dst = ERROR_LEVER_M * v;
    }
    let size = e.iter().map(|v| v * v).sum::<f64>().sqrt();
    let mut out = [0.0; SCALED_POSE_FEATURES];
    out[..9].copy_from_slice(&f[..9]);
    if size > SMALLEST_ERROR_M {
        for (dst, &v) in out[9..15].iter_mut().zip(&e) {
            *dst = v / size;
        }
        out[15] = size;
    }
    out
}

/// A pose target's encoding for a network with `mode` outputs, written
/// into `out` (its first [`Target::width`] values); returns that width.
pub fn encode_pose(target: &Pose, reached: &Pose, mode: OutputMode, out: &mut [f64]) -> usize {
    if mode == OutputMode::Scaled {
        out[..SCALED_POSE_FEATURES].copy_from_slice(&scaled_pose_features(target, reached));
        SCALED_POSE_FEATURES
    } else {
        out[..POSE_FEATURES].copy_from_slice(&pose_features(target, reached));
        POSE_FEATURES
    }
}
