//! The nik model file: the contract between the trainer (writer) and this
//! crate (owner, reader and writer). See `docs/MODEL_FORMAT.md`.
//!
//! On disk a model is one safetensors file (conventional extension
//! `.nikm`): F32 little-endian tensors `layers.{k}.weight` `[outputs, inputs]`
//! and `layers.{k}.bias` `[outputs]`, and a `__metadata__` entry `"nik"`
//! holding the JSON of [`ModelMeta`]. Loading checks everything and every
//! error names the file and the tensor or field at fault.
//!
//! # Format versions
//!
//! The metadata's `format_version` says which fields a file may hold; this
//! nik reads formats [`OLDEST_FORMAT_VERSION`] to [`FORMAT_VERSION`] and
//! writes [`FORMAT_VERSION`]. A file of a newer format is refused before
//! any other field is read ([`ModelError::NewerFormat`]), since a newer
//! format may have changed anything.
//!
//! * **1**: a position network (`x, y, z, q_in` in, `absolute` or
//!   `residual` outputs) with its robot, normalisation, seed, training
//!   record and metrics.
//! * **2** adds pose networks and what came with them: the `target` field,
//!   the `scaled` output mode, the cold-start table (`cold_start` field and
//!   `cold_start.joints` tensor), `urdf_sha256` and the validation
//!   orientation error in `metrics` (`validate::format_2_field` names them).
//!
//! nik wrote format-2 fields under `format_version` 1 before the number
//! was raised; such a file is read as format 2 (its `format_version`
//! becomes 2 in memory, and so in any file written from it), while a model
//! that says format 1 and holds a format-2 field is refused when written.
//!
//! One job per module: `vocab` (activation, output mode), `meta` (the
//! metadata), `training` (the training record and its vocabulary),
//! `validate` (the checks), `json` (reading the metadata field by field),
//! `codec` (safetensors bytes and files), `provenance` (the URDF file a
//! model's arm came from), `error`; this module holds the
//! model itself and its reference forward pass.

mod codec;
mod error;
mod json;
mod meta;
mod provenance;
mod training;
mod validate;
mod vocab;

pub use error::ModelError;
pub use meta::{ColdStartMeta, ModelMeta, Normalisation};
pub use provenance::{UrdfProvenance, urdf_sha256};
pub use training::{
    LossKind, OptimizerKind, Protocol, Schedule, TrainDevice, TrainRows, TrainingMetrics,
    TrainingRecord,
};
pub use vocab::{
    Activation, ERROR_LEVER_M, OutputMode, POSE_FEATURES, SCALED_POSE_FEATURES, Target,
    encode_pose, pose_features, scaled_pose_features,
};

use nik_kinematics::Robot;

/// The model-file format version this nik writes, and the newest it reads
/// (see the module doc for what each version holds).
pub const FORMAT_VERSION: u32 = 2;
/// The oldest model-file format version this nik reads.
pub const OLDEST_FORMAT_VERSION: u32 = 1;
/// Conventional file extension of model files (any name is accepted).
pub const MODEL_EXTENSION: &str = "nikm";
/// The safetensors `__metadata__` key holding the JSON of [`ModelMeta`].
pub const METADATA_KEY: &str = "nik";

/// The source name used in errors of models that are not (yet) files.
pub(crate) const IN_MEMORY: &str = "<in-memory model>";

/// One dense layer: `y = W x + b`, `W` row-major outputs × inputs:
/// `weight[o * inputs + i]`.
#[derive(Debug, Clone, PartialEq)]
pub struct Dense {
    pub inputs: usize,
    pub outputs: usize,
    pub weight: Vec<f32>,
    pub bias: Vec<f32>,
}

/// Glorot-uniform's bound (Keras's `Dense` default): weights are drawn from
/// `U(-l, l)` with `l = sqrt(6 / (fan_in + fan_out))`.
pub fn glorot_limit(fan_in: usize, fan_out: usize) -> f64 {
    (6.0 / (fan_in + fan_out) as f64).sqrt()
}

/// A trained (or randomly initialised) network with its metadata.
#[derive(Debug, Clone, PartialEq)]
pub struct Model {
    pub meta: ModelMeta,
    pub layers: Vec<Dense>,
    /// The cold-start table's joints, `[meta.cold_start.rows, dof]`
    /// row-major; `Some` exactly when `meta.cold_start` is.
    pub cold_start_joints: Option<Vec<f32>>,
}

/// Name of the cold-start table's tensor.
pub const COLD_START_TENSOR: &str = "cold_start.joints";

/// Names of the tensors of layer `k`.
pub fn weight_name(k: usize) -> String {
    format!("layers.{k}.weight")
}
pub fn bias_name(k: usize) -> String {
    format!("layers.{k}.bias")
}

impl Model {
    /// The robot the model was trained for.
    pub fn robot(&self) -> &Robot {
        &self.meta.robot
    }

    /// What the network reaches (its input encoding).
    pub fn target(&self) -> Target {
        self.meta.target
    }

    /// Number of network inputs (`target().width(mode) + dof`).
    pub fn inputs(&self) -> usize {
        self.meta.layer_sizes.first().copied().unwrap_or(0)
    }

    /// Number of network outputs (`dof`).
    pub fn outputs(&self) -> usize {
        self.meta.layer_sizes.last().copied().unwrap_or(0)
    }

    /// Naive f64 forward pass, the oracle for tests: the target's encoding
    /// and `q_in` (`inputs()` values) to `dof` joints.
    ///
    /// # Panics
    /// If `input.len()` is not the model's input count.
    pub fn forward_reference(&self, input: &[f64]) -> Vec<f64> {
        assert_eq!(input.len(), self.inputs(), "forward_reference input length");
        let norm = &self.meta.normalisation;
        let mut x: Vec<f64> = input
            .iter()
            .zip(norm.input_mean.iter().zip(&norm.input_std))
            .map(|(&v, (&m, &s))| (v - m as f64) / s as f64)
            .collect();
        let last = self.layers.len() - 1;
        for (k, layer) in self.layers.iter().enumerate() {
            let mut y = Vec::with_capacity(layer.outputs);
            for o in 0..layer.outputs {
                let row = &layer.weight[o * layer.inputs..(o + 1) * layer.inputs];
                let s: f64 = row.iter().zip(&x).map(|(&w, &v)| w as f64 * v).sum();
                let s = s + layer.bias[o] as f64;
                y.push(if k == last {
                    s
                } else {
                    self.meta.activation.apply(s)
                });
            }
            x = y;
        }
        let dof = self.outputs();
        for (j, v) in x.iter_mut().enumerate() {
            *v = *v * norm.output_std[j] as f64 + norm.output_mean[j] as f64;
            let width = self.meta.target.width(self.meta.output_mode);
            match self.meta.output_mode {
                OutputMode::Absolute => {}
                OutputMode::Residual => *v += input[width + j],
                OutputMode::Scaled => *v = *v * input[width - 1] + input[width + j],
            }
        }
        debug_assert_eq!(x.len(), dof);
        x
    }
}
