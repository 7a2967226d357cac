//! The metadata of a model file (its `"nik"` JSON): everything but the weights.

use nik_kinematics::Robot;
use serde::{Deserialize, Serialize};

use super::training::{TrainingMetrics, TrainingRecord};
use super::vocab::{Activation, OutputMode, Target};

/// `x_norm = (x - input_mean) / input_std` (length `w + dof`: the `w`
/// values of the target's encoding, [`Target::width`], then q1_in..qn_in);
/// `joints = y * output_std + output_mean (+ q_in when Residual)` (length
/// `dof`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Normalisation {
    pub input_mean: Vec<f32>,
    pub input_std: Vec<f32>,
    pub output_mean: Vec<f32>,
    pub output_std: Vec<f32>,
}

/// Everything about a model except its weights (the `"nik"` JSON).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelMeta {
    /// [`FORMAT_VERSION`](super::FORMAT_VERSION) of the writer.
    pub format_version: u32,
    /// `CARGO_PKG_VERSION` of the writer.
    pub nik_version: String,
    /// The full robot definition (serialises as its `RobotSpec`).
    pub robot: Robot,
    /// SHA-256 (hex) of the URDF file the robot's chain was read from,
    /// when it was read from one (the chain itself is `robot`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub urdf_sha256: Option<String>,
    /// What the network reaches: a position (absent from the file, the
    /// only kind before pose networks) or a full pose.
    #[serde(default, skip_serializing_if = "Target::is_position")]
    pub target: Target,
    /// `[inputs, hidden..., dof]`, e.g. `[6, 128, 128, 64, 3]`.
    pub layer_sizes: Vec<usize>,
    /// Activation of the hidden layers; the last layer is linear.
    pub activation: Activation,
    pub output_mode: OutputMode,
    pub normalisation: Normalisation,
    pub seed: u64,
    /// The settings it was trained with; `None` (no `training` field) for
    /// a model that was never trained (a random initialisation).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub training: Option<TrainingRecord>,
    /// What its training measured; `None` (no `metrics` field) when untrained.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub metrics: Option<TrainingMetrics>,
    /// The learned cold start's table, when the model has one (its joints
    /// are the `cold_start.joints` tensor).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cold_start: Option<ColdStartMeta>,
}

/// What the file says of its cold-start table (docs/MODEL_FORMAT.md).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ColdStartMeta {
    /// Rows of the `cold_start.joints` tensor (`[rows, dof]`).
    pub rows: usize,
    /// Seed of the poses the table was grown on.
    pub seed: u64,
    /// Share of held-out random poses the table's first candidates solved
    /// when it was built (informational).
    pub held_out_success: f64,
}
